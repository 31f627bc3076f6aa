//! Cascaded shadow maps for the sun: the view split by distance into up to four slices, each
//! with a map of its own fitted around it (texel-snapped, as [`crate::shadow_fit`] fits one),
//! so that texels near the eye are centimetres and the last cascade still reaches the
//! horizon. Neighbouring cascades overlap and are blended there; beyond the last one shadows
//! fade out over the same band, leaving the luminance term. A point takes the finest map
//! that holds it well inside (cached maps reach past their slices), else the cascade of its
//! depth. [`depth_weight`], [`map_weight`] and [`cascade_shares`] are the CPU twins of the
//! functions of the same names (prefixed `cascade_`) in `frame.wgsl`.

use glam::Vec3;

use crate::error::LightingError;

/// Most cascades (the frame uniform holds this many).
pub const MAX_CASCADES: usize = 4;

/// How the sun's shadow maps cover the view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CascadeConfig {
    /// Number of cascades, 1 to [`MAX_CASCADES`].
    pub count: u32,
    /// Far bound of the first cascade, metres of view depth.
    pub first_far: f32,
    /// Far bound of the last cascade: shadows fade out over its overlap band before it.
    pub max_distance: f32,
    /// Share of each cascade's far bound over which the next one is blended in.
    pub overlap: f32,
}

impl Default for CascadeConfig {
    /// Four cascades from 10 m to 600 m (the built-in scene's far plane), 20 % overlap:
    /// see docs/PERFORMANCE.md for the measurement behind them.
    fn default() -> Self {
        Self { count: 4, first_far: 10.0, max_distance: 600.0, overlap: 0.2 }
    }
}

impl CascadeConfig {
    /// One map over the view up to `distance` metres (no cascades), faded out over its
    /// last tenth.
    pub fn single(distance: f32) -> Self {
        Self { count: 1, first_far: distance, max_distance: distance, overlap: 0.1 }
    }

    /// Checks the settings: counts and bounds in range, and every blend band inside its own
    /// cascade pair (the next band starts beyond this cascade's far bound), so that the
    /// shadow term is continuous across every split.
    pub fn validate(&self) -> Result<(), LightingError> {
        let bad = |m: String| Err(LightingError::Invalid(m));
        if !(1..=MAX_CASCADES as u32).contains(&self.count) {
            return bad(format!("shadow cascades: {} (1 to {MAX_CASCADES})", self.count));
        }
        if !(self.first_far.is_finite() && self.first_far > 0.1 && self.first_far <= 1e5) {
            return bad(format!("shadow first_far {} m: must lie in 0.1..100000", self.first_far));
        }
        if !(self.max_distance.is_finite() && self.max_distance >= self.first_far && self.max_distance <= 1e5) {
            return bad(format!(
                "shadow max_distance {} m: must lie in first_far ({})..100000",
                self.max_distance, self.first_far
            ));
        }
        if self.count > 1 && self.max_distance <= self.first_far {
            return bad(format!("{} shadow cascades need max_distance beyond first_far", self.count));
        }
        if !(0.0..=0.5).contains(&self.overlap) {
            return bad(format!("shadow overlap {}: must lie in 0..0.5", self.overlap));
        }
        let far = self.fars();
        for k in 1..self.count as usize {
            if far[k] * (1.0 - self.overlap) < far[k - 1] {
                return bad(format!(
                    "shadow cascades {k} and {} overlap past a split (far bounds {:.1} and {:.1} m with overlap {}): use fewer cascades, a smaller overlap or a wider range",
                    k + 1,
                    far[k - 1],
                    far[k],
                    self.overlap
                ));
            }
        }
        Ok(())
    }

    /// Far bound of each cascade (unused ones repeat the last): geometric from `first_far`
    /// to `max_distance`, so each cascade's texels grow with the distance they are seen at.
    pub fn fars(&self) -> [f32; MAX_CASCADES] {
        let n = self.count.clamp(1, MAX_CASCADES as u32) as usize;
        let mut out = [self.max_distance; MAX_CASCADES];
        for (k, f) in out.iter_mut().enumerate().take(n) {
            *f = if n == 1 {
                self.max_distance
            } else {
                self.first_far * (self.max_distance / self.first_far).powf(k as f32 / (n - 1) as f32)
            };
        }
        out
    }

    /// Near bound of each cascade: the camera's near plane for the first, else where the
    /// blend band toward it begins (`far[k − 1] · (1 − overlap)`).
    pub fn nears(&self, camera_near: f32) -> [f32; MAX_CASCADES] {
        let far = self.fars();
        std::array::from_fn(|k| if k == 0 { camera_near } else { far[k - 1] * (1.0 - self.overlap) })
    }
}

/// Weight of cascade `k` (not the last) by view depth: 1 up to where its blend band begins
/// (`far[k] · (1 − overlap)`), falling to 0 at its far bound and 0 beyond; the last
/// cascade's is the fade of all shadows into the luminance term. Every point within a
/// cascade's slice is inside its map, so this weight alone always finds a map. CPU twin of
/// `cascade_depth_weight` in `frame.wgsl`.
pub fn depth_weight(depth: f32, far: f32, overlap: f32) -> f32 {
    // Beyond the far bound, and NaN: no weight.
    if depth.is_nan() || depth > far {
        return 0.0;
    }
    let start = far * (1.0 - overlap);
    ((far - depth) / (far - start).max(1e-6)).min(1.0)
}

/// Weight of a cascade's map for a lookup at `clip` (in the map's clip space: x and y −1..1
/// across it, z 0..1 over its depth): 1 inside, falling to 0 over the outer `band` of its
/// half-width, 0 outside. Cached maps cover more than their slice: a point nearer a map's
/// centre than its own cascade's gets the finer map's texels. CPU twin of
/// `cascade_map_weight` in `frame.wgsl`.
pub fn map_weight(clip: Vec3, band: f32) -> f32 {
    let (x, y) = (clip.x.abs(), clip.y.abs());
    if !(x < 1.0 && y < 1.0 && clip.z >= 0.0 && clip.z < 1.0) {
        return 0.0;
    }
    ((1.0 - x.max(y)) / band.max(1e-6)).min(1.0)
}

/// What each cascade contributes where their weights are `w` (nearest first): the nearest
/// takes its weight, each farther one its weight of what is left. With the last weight 1
/// the shares sum to 1. CPU twin of `cascade_shares` in `frame.wgsl`.
pub fn cascade_shares(w: [f32; MAX_CASCADES]) -> [f32; MAX_CASCADES] {
    let mut rest = 1.0;
    w.map(|w| {
        let share = rest * w;
        rest *= 1.0 - w;
        share
    })
}

/// The weights [`cascade_shares`] takes for a point at view depth `depth` whose lookup lies
/// at `clips[k]` in cascade `k`'s map: each cascade but the last the larger of its depth
/// and map weights, the last 1 (it takes whatever the nearer ones leave).
pub fn cascade_weights(cfg: &CascadeConfig, depth: f32, clips: &[Vec3]) -> [f32; MAX_CASCADES] {
    let n = (cfg.count as usize).clamp(1, MAX_CASCADES);
    let far = cfg.fars();
    std::array::from_fn(|k| match k {
        _ if k + 1 == n => 1.0,
        _ if k >= n => 0.0,
        _ => depth_weight(depth, far[k], cfg.overlap).max(map_weight(clips[k], cfg.overlap)),
    })
}

/// The shadow term of a point from each cascade's term (`terms[k]`), blended as the shader
/// blends (`sun_shadow` in `shadow_lookup.wgsl`): the cascades' shares of their terms, faded
/// toward 1 (no shadow) over the last cascade's band.
pub fn blended_shadow(cfg: &CascadeConfig, depth: f32, clips: &[Vec3], terms: &[f32]) -> f32 {
    let n = (cfg.count as usize).clamp(1, MAX_CASCADES);
    let fade = depth_weight(depth, cfg.fars()[n - 1], cfg.overlap);
    if fade <= 0.0 {
        return 1.0;
    }
    let shares = cascade_shares(cascade_weights(cfg, depth, clips));
    let s: f32 = shares.iter().zip(terms).map(|(a, t)| a * t).sum();
    1.0 + (s - 1.0) * fade
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_geometric_and_checked() {
        let c = CascadeConfig::default();
        c.validate().unwrap();
        let f = c.fars();
        assert!((f[0] - 10.0).abs() < 1e-4 && (f[3] - 600.0).abs() < 1e-2, "{f:?}");
        let ratio = f[1] / f[0];
        assert!((f[2] / f[1] - ratio).abs() < 1e-4 && (f[3] / f[2] - ratio).abs() < 1e-3);
        let n = c.nears(0.1);
        assert_eq!(n[0], 0.1);
        assert!((n[1] - 10.0 * 0.8).abs() < 1e-4);
        assert_eq!(CascadeConfig::single(120.0).fars(), [120.0; 4]);
        CascadeConfig::single(120.0).validate().unwrap();
        for bad in [
            CascadeConfig { count: 0, ..c },
            CascadeConfig { count: 5, ..c },
            CascadeConfig { first_far: f32::NAN, ..c },
            CascadeConfig { max_distance: 5.0, ..c },
            CascadeConfig { overlap: 0.9, ..c },
            // Bands that reach past a split: 4 cascades over 10..15 m.
            CascadeConfig { max_distance: 15.0, ..c },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }

    /// Along a line through every split the blended term has no step: each band ends where
    /// the next cascade takes over alone, whether the maps reach past their slices or not.
    #[test]
    fn the_blend_is_continuous_across_splits_and_map_edges() {
        let c = CascadeConfig::default();
        let far = c.fars();
        // Each cascade shades a different constant: any step would show.
        let terms = [0.1, 0.4, 0.7, 0.9];
        // Maps in no reach of the line (depth weights alone), and maps centred ahead of the
        // eye reaching 1.6 times past their slices, the walk crossing their edges.
        let outside = |_d: f32| [Vec3::new(5.0, 0.0, 0.5); 4];
        let reaching = |d: f32| std::array::from_fn(|k| Vec3::new((d - far[k] * 0.5) / (far[k] * 0.8), 0.2, 0.5));
        for (name, clips) in [("depth", &outside as &dyn Fn(f32) -> [Vec3; 4]), ("maps", &reaching)] {
            let mut prev = blended_shadow(&c, 0.0, &clips(0.0), &terms);
            assert!((prev - 0.1).abs() < 1e-6, "{prev}");
            let steps = 200_000;
            let mut worst = 0.0f32;
            for i in 1..=steps {
                let d = 700.0 * i as f32 / steps as f32;
                let s = blended_shadow(&c, d, &clips(d), &terms);
                worst = worst.max((s - prev).abs());
                prev = s;
            }
            // The steepest band (the first: 2 m) changes 0.3 over 2 m; a step of 3.5 mm
            // changes it by at most 0.3 × 3.5e-3 / 2.
            assert!(worst < 1e-3, "{name}: largest change between neighbours {worst}");
            assert_eq!(prev, 1.0, "{name}: no shadow past the last cascade");
        }
        // A point at 20 m deep inside the first map takes it alone, though its depth is the
        // second cascade's; outside every map, the cascade of its depth.
        assert!((blended_shadow(&c, 20.0, &[Vec3::new(0.1, 0.1, 0.5); 4], &terms) - 0.1).abs() < 1e-6);
        assert!((blended_shadow(&c, 20.0, &outside(20.0), &terms) - 0.4).abs() < 1e-6);
        // Past the last cascade's far bound, and for NaN: no shadow.
        assert_eq!(blended_shadow(&c, 600.5, &outside(600.5), &terms), 1.0);
        assert_eq!(blended_shadow(&c, f32::NAN, &outside(0.0), &terms), 1.0);
        assert_eq!(depth_weight(-3.0, far[0], 0.2), 1.0);
        assert_eq!(depth_weight(far[1], far[1], 0.2), 0.0);
        assert_eq!(map_weight(Vec3::new(f32::NAN, 0.0, 0.5), 0.2), 0.0);
        assert_eq!(map_weight(Vec3::new(0.0, 0.0, 1.0), 0.2), 0.0);
        assert!((map_weight(Vec3::new(0.9, -0.5, 0.5), 0.2) - 0.5).abs() < 1e-6);
        // The shares of any weights with the last at 1 sum to 1.
        let sh = cascade_shares([0.3, 0.5, 0.25, 1.0]);
        assert!((sh.iter().sum::<f32>() - 1.0).abs() < 1e-6, "{sh:?}");
        assert_eq!(sh[0], 0.3);
    }
}
