//! Sides of a cached shadow map in texels: a crowded cascade's map (one whose casters, as
//! the frame engine judges them, crowd its layer: a forest) takes texels no finer than the
//! view's pixels where the view sees the slice, since finer texels of thinned, grown caster
//! points add no detail but cost fill. Tight maps round their sides to whole steps.

/// Texels a tight or view-resolved map's side is rounded up to (and its least side): whole
/// steps keep a cascade's maps on few sizes as its slice moves.
pub(crate) const TIGHT_STEP: u32 = 16;

/// The view depth `share` of the way through a slice from `near` to `far` in log depth (0:
/// its near bound, 1: its far bound), never outside the slice.
pub(super) fn seen_depth(share: f32, near: f32, far: f32) -> f32 {
    let (near, far) = (near.max(1e-3), far.max(near.max(1e-3)));
    let share = share.clamp(0.0, 1.0);
    near.powf(1.0 - share) * far.powf(share)
}

/// Texels a side of a cached map `extent` metres across, at most `layer`: no finer than
/// `footprint`, the metres a pixel of the view spans, rounded up to [`TIGHT_STEP`]. A frame
/// whose pixels are finer than the layer's texels keeps the whole layer.
pub(super) fn view_resolved_side(layer: u32, extent: f32, footprint: f32) -> u32 {
    if !(footprint > 0.0 && extent.is_finite() && extent > 0.0) {
        return layer;
    }
    let resolved = (extent / footprint).ceil().min(layer as f32) as u32;
    (resolved.div_ceil(TIGHT_STEP) * TIGHT_STEP).min(layer)
}

#[cfg(test)]
mod tests {
    use super::{TIGHT_STEP, seen_depth, view_resolved_side};

    /// A map keeps its layer while the view's pixels are finer than its texels, and shrinks
    /// to one texel a pixel (rounded up to whole steps) where they are coarser; a missing or
    /// unusable footprint keeps the layer.
    #[test]
    fn maps_are_no_finer_than_the_pixels_that_see_them() {
        // 100 m across, pixels of 1 cm: finer than 2304 texels (4.3 cm).
        assert_eq!(view_resolved_side(2304, 100.0, 0.01), 2304);
        // Pixels of 10 cm: 1000 texels, rounded up to 1008.
        assert_eq!(view_resolved_side(2304, 100.0, 0.1), 1008);
        assert_eq!(1008 % TIGHT_STEP, 0);
        // Pixels wider than the map: the least side.
        assert_eq!(view_resolved_side(2304, 1.0, 10.0), TIGHT_STEP);
        for bad in [0.0, -1.0, f32::NAN] {
            assert_eq!(view_resolved_side(2304, 100.0, bad), 2304);
            assert_eq!(view_resolved_side(2304, bad, 0.1), 2304);
        }
        assert_eq!(view_resolved_side(2304, f32::INFINITY, 0.1), 2304);
    }

    /// The depth runs in log depth from the near bound to the far bound and stays inside
    /// the slice whatever the inputs.
    #[test]
    fn seen_depth_runs_through_the_slice_in_log_depth() {
        assert_eq!(seen_depth(1.0, 8.0, 39.0), 39.0);
        assert!((seen_depth(0.0, 8.0, 39.0) - 8.0).abs() < 1e-4);
        let d = seen_depth(0.85, 0.1, 10.0);
        assert!((d - 10f32.powf(0.7)).abs() < 1e-3, "{d}");
        for (share, near, far) in
            [(0.85, 0.1, 10.0), (0.5, 0.0, 5.0), (2.0, 2.0, 2.0), (-1.0, 3.0, 1.0), (f32::NAN, 1.0, 2.0)]
        {
            let d = seen_depth(share, near, far);
            assert!(d.is_nan() == share.is_nan(), "{share}: {d}");
            if !share.is_nan() {
                assert!(d >= near.max(1e-3) - 1e-6 && d <= far.max(near) + 1e-6, "{near}..{far}: {d}");
            }
        }
    }
}
