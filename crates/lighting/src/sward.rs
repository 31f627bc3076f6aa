//! The pre-integrated sward: what a pixel covering many blades of a cover shows, the CPU
//! reference of `sward_mean` in `sward.wgsl`. The terrain shows it where blades are not drawn
//! (beyond the lines, and fading in over their last quarter), so that the ground's mean
//! colour runs on across the band edge, and bare ground looks like the meadow it stands for.
//!
//! A view ray descending through the sward at zenith angle θ crosses blades with optical
//! depth τ = side·tan θ + top per sward height (`side`: blades' area seen side-on per ground
//! area, `top`: seen from above, their lean), spread over the depth as the blades' area is:
//! they taper toward their tips, so the area above normalised depth z is z^1.7 of it. The ray
//! ends on a blade at depth z with density 1.7·τ·z^0.7·e^(−τz^1.7), on the soil with the gap
//! fraction e^(−τ). The blade there has the
//! colour between base and tip of its height, darkened by the Beer–Lambert light of the
//! blades above, and is lit as blades are (two-sided, translucent, aligned toward the viewer),
//! averaged over its yaw.

use glam::Vec3;
use sylva_population::ground::CoverParams;

use crate::model::{Effects, Falloff, FrameLight, ShadeInput, ShadeParams, align_normal, shade, sward_light};

/// Interval shift of grass (`GRASS_SHIFT` in `sward.wgsl`).
pub const GRASS_SHIFT: f32 = 0.35;
/// Specular strength of grass (`GRASS_SPECULAR`).
pub const GRASS_SPECULAR: f32 = 0.12;
/// Phong exponent of grass (`GRASS_SHININESS`).
pub const GRASS_SHININESS: f32 = 14.0;
/// Translucency of grass (`GRASS_TRANSMISSION`).
pub const GRASS_TRANSMISSION: f32 = 0.35;

/// The model's parameters for grass facing `n` (aligned toward the viewer) under `light`
/// with `effects`: two-sided and translucent, no crown, the SH ambient where the sky light
/// is on. Twin of `grass_params` in `sward.wgsl`.
pub fn grass_params(light: &FrameLight, effects: Effects, n: Vec3) -> ShadeParams {
    let effects = Effects { align: false, luminance: false, ..effects };
    let ambient =
        if effects.sky_sh { light.sky.irradiance(n) * (light.sh_scale / std::f32::consts::PI) } else { light.ambient };
    ShadeParams {
        effects,
        ambient,
        sun: light.sun,
        shift: GRASS_SHIFT,
        specular: GRASS_SPECULAR,
        shininess: GRASS_SHININESS,
        transmission: GRASS_TRANSMISSION,
        falloff: Falloff::Linear,
        fit: None,
        two_sided: true,
    }
}

/// Mean of a blade's taper (1 − t)^0.7 over its height (`grass.wgsl`'s strips).
pub const TAPER_MEAN: f32 = 1.0 / 1.7;
/// Mean horizontal reach of a leaning blade's area, over height · bend · width:
/// 2·∫t(1 − t)^0.7 dt (the curve's lean grows as t²).
pub const LEAN_AREA: f32 = 2.0 / (1.7 * 2.7);
/// Depth samples (quantiles of the hit distribution) of [`sward_mean`].
pub const SWARD_DEPTHS: usize = 3;
/// Blade yaws averaged by [`sward_mean`].
pub const SWARD_YAWS: usize = 4;

/// A cover's optical depths per sward height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwardOptics {
    /// Seen side-on, per unit of tan(view zenith): density × mean width × taper × 2/π ×
    /// mean height (random yaws project 2/π of a blade's width).
    pub side: f32,
    /// Seen from straight above: density × mean width × mean height × bend × lean area.
    pub top: f32,
}

/// The optical depths of cover `c`.
pub fn sward_optics(c: &CoverParams) -> SwardOptics {
    let h = 0.5 * (c.height.0 + c.height.1);
    let area = c.density * c.width * h;
    SwardOptics { side: area * TAPER_MEAN * std::f32::consts::FRAC_2_PI, top: area * c.bend * LEAN_AREA }
}

/// A cover as the sward needs it: colours, optics, leaf area index and bend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sward {
    /// Linear base colour.
    pub base: Vec3,
    /// Linear tip colour.
    pub tip: Vec3,
    /// Optical depths.
    pub optics: SwardOptics,
    /// Leaf area index (for [`sward_light`]).
    pub lai: f32,
    /// Mean bend (tip reach over height).
    pub bend: f32,
    /// The wind's lean of the blades, (x, z) of the tip's added reach over the height
    /// ([`crate::wind::blade_lean`]; zero in calm air).
    pub lean: glam::Vec2,
}

impl Sward {
    /// The sward of cover `c`.
    pub fn of(c: &CoverParams) -> Self {
        Self {
            base: Vec3::from(c.base_color),
            tip: Vec3::from(c.tip_color),
            optics: sward_optics(c),
            lai: c.leaf_area_index(),
            bend: c.bend,
            lean: glam::Vec2::ZERO,
        }
    }

    /// The gap fraction seen from `to_eye` over ground of normal `up`: the share of view rays
    /// that reach the soil.
    pub fn gap(&self, up: Vec3, to_eye: Vec3) -> f32 {
        (-self.tau(up, to_eye)).exp()
    }

    fn tau(&self, up: Vec3, to_eye: Vec3) -> f32 {
        let cos_t = to_eye.dot(up).clamp(0.02, 1.0);
        let tan_t = (1.0 - cos_t * cos_t).max(0.0).sqrt() / cos_t;
        (self.optics.side * tan_t + self.optics.top).max(1e-4)
    }
}

/// The depth z (0 at the sward's top, 1 at the ground) above which a share `d` of its blade
/// area lies: blades taper as (1 − t)^0.7 up their height, so the area above z grows as
/// z^1.7 and a ray meets most of it deep down. Twin of `taper_depth` in `sward.wgsl`.
pub fn taper_depth(d: f32) -> f32 {
    if d <= 0.0 { 0.0 } else { (d.log2() / 1.7).exp2() }
}

/// The sward's mean radiance over ground of normal `up`, seen from `to_eye` (unit), with
/// sun visibility `shadow`, over `soil` (the lit ground between the blades); `params(n)`
/// gives the grass's shading parameters for a blade facing `n`. Twin of `sward_mean`.
pub fn sward_mean(
    s: &Sward,
    (up, to_eye, to_sun): (Vec3, Vec3, Vec3),
    shadow: f32,
    soil: Vec3,
    params: impl Fn(Vec3) -> ShadeParams,
) -> Vec3 {
    let tau = s.tau(up, to_eye);
    let gap = (-tau).exp();
    let mut albedo = Vec3::ZERO;
    for i in 0..SWARD_DEPTHS {
        let u = (i as f32 + 0.5) / SWARD_DEPTHS as f32;
        let z = taper_depth((-(1.0 - u * (1.0 - gap)).ln() / tau).clamp(0.0, 1.0));
        albedo += s.base.lerp(s.tip, 1.0 - z) * sward_light(z, s.lai);
    }
    albedo /= SWARD_DEPTHS as f32;
    let mut lit = Vec3::ZERO;
    for k in 0..SWARD_YAWS {
        let a = (k as f32 + 0.5) / SWARD_YAWS as f32 * std::f32::consts::TAU;
        let facing = Vec3::new(a.cos(), 0.0, a.sin());
        let side = Vec3::new(-a.sin(), 0.0, a.cos());
        // Each yaw's blade leans by its own bend and the wind's (grass_shape.wgsl's curve).
        let lean = facing * s.bend + Vec3::new(s.lean.x, 0.0, s.lean.y);
        let reach = if s.lean == glam::Vec2::ZERO { s.bend } else { Vec3::new(lean.x, 0.0, lean.z).length() };
        let tangent = lean + Vec3::new(0.0, 1.0 - 0.35 * reach, 0.0);
        let n = align_normal(side.cross(tangent), to_eye);
        lit += shade(&params(n), &ShadeInput { albedo, normal: n, to_sun, to_eye, shadow, lum: 1.0 });
    }
    lit / SWARD_YAWS as f32 * (1.0 - gap) + soil * gap
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) fn meadow() -> CoverParams {
        CoverParams {
            name: "meadow".into(),
            density: 3000.0,
            height: (0.2, 0.55),
            width: 0.006,
            bend: 0.35,
            base_color: [0.02, 0.05, 0.01],
            tip_color: [0.1, 0.2, 0.03],
            color_variation: 0.5,
            clumping: 0.0,
            row_spacing: 0.0,
            accept: 1.0,
        }
    }

    /// The gap fraction is a Monte Carlo count of rays through random vertical blades: rays
    /// at 45° through a sward of random thin vertical strips reach the soil as often as
    /// e^(−side·tan θ) says (the lean left out on both sides).
    #[test]
    fn the_gap_fraction_matches_rays_cast_through_random_blades() {
        let mut c = meadow();
        c.bend = 0.0;
        let s = Sward::of(&c);
        let (h, w, n) = (0.375f32, 0.006 * TAPER_MEAN, 3000.0f32);
        // A ray at 45° crosses horizontal length h; a blade of random yaw φ and width w
        // is hit when the ray passes within w/2·|sin(φ − ray)| of its axis: count over a
        // strip of ground of width 1 m around the ray.
        let mut rng = 0x1234_5678u32;
        let mut next = || {
            rng = sylva_population::ground::pcg(rng);
            sylva_population::ground::unit(rng)
        };
        let (trials, mut reached) = (400, 0);
        for _ in 0..trials {
            let blades = (n * h * 1.0) as usize;
            let mut hit = false;
            for _ in 0..blades {
                let (x, y, phi) = (next() * h, next() - 0.5, next() * std::f32::consts::PI);
                let z = x / h; // the ray's depth at the blade: it must be below the blade's top
                let half = 0.5 * w * phi.sin().abs();
                if y.abs() < half && z <= 1.0 {
                    hit = true;
                    break;
                }
            }
            reached += (!hit) as u32;
        }
        let measured = reached as f32 / trials as f32;
        let up = Vec3::Y;
        let to_eye = Vec3::new(1.0, 1.0, 0.0).normalize();
        let predicted = s.gap(up, to_eye);
        assert!((measured - predicted).abs() < 0.05, "measured {measured}, predicted {predicted}");
    }

    /// Straight down the soil shows through the gaps; at a grazing view it is hidden, and the
    /// sward's colour leans to the tips.
    #[test]
    fn the_soil_shows_from_above_and_hides_at_grazing_views() {
        let s = Sward::of(&meadow());
        let params = |_n: Vec3| ShadeParams {
            effects: crate::model::Effects { shadows: false, ..crate::model::Effects::ALL },
            ambient: Vec3::splat(0.3),
            sun: Vec3::ONE,
            shift: 0.35,
            specular: 0.0,
            shininess: 14.0,
            transmission: 0.35,
            falloff: crate::model::Falloff::Linear,
            fit: None,
            two_sided: true,
        };
        let sun = Vec3::new(0.3, 0.8, 0.2).normalize();
        let soil = Vec3::new(0.5, 0.0, 0.0);
        let down = sward_mean(&s, (Vec3::Y, Vec3::Y, sun), 1.0, soil, params);
        let grazing = sward_mean(&s, (Vec3::Y, Vec3::new(1.0, 0.05, 0.0).normalize(), sun), 1.0, soil, params);
        assert!(down.x > grazing.x, "red soil shows from above: {down} vs {grazing}");
        assert!(s.gap(Vec3::Y, Vec3::Y) > 0.2 && s.gap(Vec3::Y, Vec3::new(1.0, 0.05, 0.0).normalize()) < 1e-3);
        for v in [down, grazing] {
            assert!(v.is_finite() && v.min_element() >= 0.0, "{v}");
        }
    }
}

#[cfg(test)]
mod monte_carlo {
    use super::*;
    use sylva_population::ground::{pcg, unit};

    fn tri(o: Vec3, d: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Option<f32> {
        let e1 = b - a;
        let e2 = c - a;
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-12 {
            return None;
        }
        let inv = 1.0 / det;
        let s = o - a;
        let u = s.dot(p) * inv;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let q = s.cross(e1);
        let v = d.dot(q) * inv;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let t = e2.dot(q) * inv;
        (t > 0.0).then_some(t)
    }

    /// One of a blade's four segments: its corners, the stretch of the blade it spans, and
    /// the blade's height, facing, width axis and bend (for its normal at a hit).
    struct Segment {
        corners: [Vec3; 4],
        t: (f32, f32),
        height: f32,
        facing: Vec3,
        side: Vec3,
        bend: f32,
    }

    /// `sward_mean` against rays cast through an explicit sward of the same cover (blades of
    /// random yaw, height, width and bend, tapered, curved as `grass_shape.wgsl` draws them,
    /// four segments each, a 1 m patch repeated), each hit shaded as a blade is: within 15 %
    /// a channel at 45° and 70° from the zenith (before the hit depth followed the taper the
    /// model read 21–27 % brighter in green).
    #[test]
    fn the_sward_mean_matches_rays_through_explicit_blades() {
        // The unit tests' meadow, every blade of one colour.
        let c = CoverParams { color_variation: 0.0, ..super::tests::meadow() };
        let patch = 1.0f32;
        let mut rng = 99u32;
        let mut next = || {
            rng = pcg(rng);
            unit(rng)
        };
        let mut quads: Vec<Segment> = Vec::new();
        let n = (c.density * patch * patch) as usize;
        let mean_h = 0.5 * (c.height.0 + c.height.1);
        for _ in 0..n {
            let (x, z) = (next() * patch, next() * patch);
            let a = next() * std::f32::consts::TAU;
            let h = c.height.0 + (c.height.1 - c.height.0) * next();
            let w = c.width * (0.7 + 0.6 * next());
            let bend = c.bend * (0.5 + next());
            let facing = Vec3::new(a.cos(), 0.0, a.sin());
            let side = Vec3::new(-a.sin(), 0.0, a.cos());
            let base = Vec3::new(x, 0.0, z);
            let curve =
                |t: f32| base + facing * (bend * h * t * t) + Vec3::new(0.0, h * t * (1.0 - 0.35 * bend * t), 0.0);
            let half = |t: f32| 0.5 * w * (1.0f32 - t).max(0.0).powf(0.7);
            for s in 0..4 {
                let (t0, t1) = (s as f32 / 4.0, (s + 1) as f32 / 4.0);
                let (c0, c1) = (curve(t0), curve(t1));
                quads.push(Segment {
                    corners: [c0 - side * half(t0), c0 + side * half(t0), c1 + side * half(t1), c1 - side * half(t1)],
                    t: (t0, t1),
                    height: h,
                    facing,
                    side,
                    bend,
                });
            }
        }
        let s = Sward::of(&c);
        let sun = Vec3::new(-0.5, 0.37, -0.78).normalize();
        let light = FrameLight {
            ambient: Vec3::new(0.28, 0.32, 0.38),
            sun: Vec3::new(1.0, 0.93, 0.82),
            sky: crate::sky::Sh9 { c: [Vec3::ZERO; 9] },
            sh_scale: 0.0,
        };
        let eff = Effects { sky_sh: false, shadows: false, ..Effects::ALL };
        let params = |n: Vec3| grass_params(&light, eff, n);
        // Past 75° a ray crosses more patches than are tested here.
        for zen in [45.0f32, 70.0] {
            let th = zen.to_radians();
            let to_eye = Vec3::new(th.sin(), th.cos(), 0.0);
            let d = -to_eye;
            let rays = 240;
            let (mut soil, mut hits) = (0, 0);
            let mut lit_sum = Vec3::ZERO;
            for _ in 0..rays {
                let o = Vec3::new(next() * patch, c.height.1 + 0.01, next() * patch);
                let reach = (o.y / th.cos()) * th.sin();
                let cells = (reach / patch).ceil() as i32 + 1;
                let mut best: Option<(f32, f32, f32, Vec3)> = None;
                for ix in -1..=cells {
                    for iz in -1..=1 {
                        let off = Vec3::new(ix as f32 * patch, 0.0, iz as f32 * patch);
                        for q in &quads {
                            let [a, b, cc, dd] = q.corners.map(|p| p + off);
                            let ((t0, t1), h, bend) = (q.t, q.height, q.bend);
                            for tt in [tri(o, d, a, b, cc), tri(o, d, a, cc, dd)] {
                                if let Some(t) = tt
                                    && best.is_none_or(|b| t < b.0)
                                {
                                    let p = o + d * t;
                                    let along = t0 + (t1 - t0) * ((p.y - a.y) / (cc.y - a.y).max(1e-6)).clamp(0.0, 1.0);
                                    let tangent = q.facing * (2.0 * bend * h * along)
                                        + Vec3::new(0.0, h * (1.0 - 0.7 * bend * along), 0.0);
                                    best = Some((t, along, p.y, q.side.cross(tangent).normalize()));
                                }
                            }
                        }
                    }
                }
                match best {
                    Some((_, along, y, n)) => {
                        let col = s.base.lerp(s.tip, along) * sward_light(1.0 - y / mean_h, s.lai);
                        let n = align_normal(n, to_eye);
                        lit_sum += shade(
                            &params(n),
                            &ShadeInput { albedo: col, normal: n, to_sun: sun, to_eye, shadow: 1.0, lum: 1.0 },
                        );
                        hits += 1;
                    }
                    None => soil += 1,
                }
            }
            let model_lit = sward_mean(&s, (Vec3::Y, to_eye, sun), 1.0, Vec3::ZERO, params);
            let mc = lit_sum / hits.max(1) as f32;
            let err = ((model_lit - mc).abs() / mc.max(Vec3::splat(0.02))).max_element();
            eprintln!("zenith {zen}: rays {mc}, sward_mean {model_lit}: {:.1} %", err * 100.0);
            assert!(err < 0.15, "zenith {zen}: rays {mc}, sward_mean {model_lit}");
            assert!((soil as f32 / rays as f32 - s.gap(Vec3::Y, to_eye)).abs() < 0.08, "gap at {zen}");
        }
    }
}
