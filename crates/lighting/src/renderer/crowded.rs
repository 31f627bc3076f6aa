//! Texels of a crowded cascade's map: one whose casters, before thinning, hold more points
//! than a point budget for the whole layer (a forest; see `Renderer::set_crowded_casters`).
//! Its casters are thinned and their points grown past their own size, so texels finer than
//! the view's pixels add no detail but cost fill (a forest's casters cover each texel ten
//! to twenty times over): its map takes texels no finer than a pixel spans where the view
//! sees the slice, in the first part of its layer.

use super::shadow_plan::TIGHT_STEP;

/// Share of the nearest cascade's depth range, in log depth from its near bound, where its
/// texels match the view's pixels. The nearest cascade holds the walker's feet, where a
/// shadow is seen closest, and begins at the camera's near plane (0.1 m), which no receiver
/// reaches: 0.85 of the way is 5.0 m of the default 0.1–10 m (texels of 2.9 cm at 320 × 180),
/// beyond where a walker's view first meets the ground (3 m). Measured on the 1 M forest's
/// fly (`sylva fly --scene target/stream/1000000/scene.toml --stream on --frames 8 --width
/// 320 --height 180`), mean FLIP against 4096² maps drawn every frame with every caster
/// (`--shadow-cache off --occlusion view`), 30° and 8° sun: 0.75 0.0223 and 0.0146, 0.85
/// 0.0232 and 0.0084, 0.9 0.0245 and 0.0081; the 100 M forest's 40-frame fly 400 → 330 ms
/// from 0.75 to 0.85 (half the nearest map's texels: its alpha-tested leaves' fragments and
/// its point budget; docs/PERFORMANCE.md).
const NEAREST_SEEN_AT: f32 = 0.85;

/// View depth (metres) whose pixels set a crowded cascade `k`'s texels, for a slice from
/// `near` to `far`: its far bound, where the slice's pixels are coarsest, for every cascade
/// but the nearest (its nearer pixels see texels up to `far / near` of their footprint,
/// under five in the default cascades, filtered over about four texels), and
/// [`NEAREST_SEEN_AT`] of the way through the nearest's.
pub(super) fn crowded_seen_at(k: usize, near: f32, far: f32) -> f32 {
    let (near, far) = (near.max(1e-3), far.max(near.max(1e-3)));
    if k == 0 { near.powf(1.0 - NEAREST_SEEN_AT) * far.powf(NEAREST_SEEN_AT) } else { far }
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
    use super::{TIGHT_STEP, crowded_seen_at, view_resolved_side};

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

    /// Cascades past the first are matched at their far bound; the first 0.85 of the way
    /// through its log depth (5.0 m of 0.1–10 m), never outside its slice.
    #[test]
    fn crowded_maps_match_pixels_at_the_far_bound_but_the_nearest() {
        assert_eq!(crowded_seen_at(1, 8.0, 39.0), 39.0);
        assert_eq!(crowded_seen_at(3, 123.0, 600.0), 600.0);
        let first = crowded_seen_at(0, 0.1, 10.0);
        assert!((first - 10f32.powf(0.7)).abs() < 1e-3, "{first}");
        for (near, far) in [(0.1, 10.0), (0.0, 5.0), (2.0, 2.0), (3.0, 1.0)] {
            let d = crowded_seen_at(0, near, far);
            assert!(d.is_finite() && d >= near.max(1e-3) - 1e-6 && d <= far.max(near) + 1e-6, "{near}..{far}: {d}");
        }
    }
}
