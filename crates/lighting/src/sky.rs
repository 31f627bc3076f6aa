//! Sky light as order-2 spherical harmonics: an analytic sky (sun-position dependent) is
//! projected once per sun change; the renderer evaluates the irradiance with the aligned
//! normal, so crown tops facing the sky are lighter than undersides. The WGSL twin of
//! [`Sh9::irradiance`] is `sh_irradiance` in `shaders/model.wgsl`.

use glam::{DVec3, Vec3};

/// Nine RGB coefficients of real spherical harmonics up to l = 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sh9 {
    /// Coefficients in the order (0,0), (1,−1), (1,0), (1,1), (2,−2), (2,−1), (2,0), (2,1), (2,2).
    pub c: [Vec3; 9],
}

/// The real SH basis at a unit direction (x, y, z) with +Y up, in [`Sh9`] order.
pub fn sh_basis(d: DVec3) -> [f64; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282_094_791_773_878_1,
        0.488_602_511_902_919_9 * y,
        0.488_602_511_902_919_9 * z,
        0.488_602_511_902_919_9 * x,
        1.092_548_430_592_079_2 * x * y,
        1.092_548_430_592_079_2 * y * z,
        0.315_391_565_252_520_05 * (3.0 * z * z - 1.0),
        1.092_548_430_592_079_2 * x * z,
        0.546_274_215_296_039_6 * (x * x - y * y),
    ]
}

/// Cosine-lobe convolution factors per band (Ramamoorthi & Hanrahan 2001).
const A: [f64; 3] = [std::f64::consts::PI, 2.0 * std::f64::consts::PI / 3.0, std::f64::consts::PI / 4.0];
const BAND: [usize; 9] = [0, 1, 1, 1, 2, 2, 2, 2, 2];

impl Sh9 {
    /// Projects a radiance function by quadrature over `n_theta` × 2·`n_theta` cells.
    pub fn project(f: impl Fn(DVec3) -> DVec3, n_theta: usize) -> Sh9 {
        let n_theta = n_theta.max(4);
        let n_phi = 2 * n_theta;
        let mut acc = [DVec3::ZERO; 9];
        for i in 0..n_theta {
            let theta = (i as f64 + 0.5) / n_theta as f64 * std::f64::consts::PI;
            let w = theta.sin() * (std::f64::consts::PI / n_theta as f64) * (2.0 * std::f64::consts::PI / n_phi as f64);
            for j in 0..n_phi {
                let phi = (j as f64 + 0.5) / n_phi as f64 * 2.0 * std::f64::consts::PI;
                let d = DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                let v = f(d);
                if !v.is_finite() {
                    continue;
                }
                for (k, b) in sh_basis(d).iter().enumerate() {
                    acc[k] += v * (b * w);
                }
            }
        }
        Sh9 { c: acc.map(|a| a.as_vec3()) }
    }

    /// Irradiance E(n) = ∫ L(ω) max(0, n·ω) dω from the coefficients. A zero normal gives +Y.
    pub fn irradiance(&self, n: Vec3) -> Vec3 {
        let n = n.as_dvec3();
        let n = if n.is_finite() && n.length_squared() > 1e-30 { n.normalize() } else { DVec3::Y };
        let b = sh_basis(n);
        let mut e = DVec3::ZERO;
        for k in 0..9 {
            e += self.c[k].as_dvec3() * (A[BAND[k]] * b[k]);
        }
        e.max(DVec3::ZERO).as_vec3()
    }
}

/// An analytic sky: a gradient from horizon to zenith, a sun glow, and ground light below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkyModel {
    /// Radiance overhead.
    pub zenith: Vec3,
    /// Radiance at the horizon.
    pub horizon: Vec3,
    /// Radiance from below (light bounced off the ground).
    pub ground: Vec3,
    /// Unit vector toward the sun.
    pub to_sun: Vec3,
    /// Strength of the glow around the sun.
    pub glow: Vec3,
}

impl SkyModel {
    /// Radiance arriving from direction `d` (unit, +Y up).
    pub fn radiance(&self, d: DVec3) -> DVec3 {
        let up = d.y.max(0.0);
        let sky = self.horizon.as_dvec3().lerp(self.zenith.as_dvec3(), up.powf(0.6));
        if d.y < 0.0 {
            return self.ground.as_dvec3();
        }
        // The sky brightens toward a sun above the horizon.
        let s = self.to_sun.as_dvec3().normalize_or(DVec3::Y);
        let glow = if s.y > -0.1 { d.dot(s).max(0.0).powi(8) } else { 0.0 };
        sky + self.glow.as_dvec3() * glow
    }

    /// Its SH projection.
    pub fn sh(&self) -> Sh9 {
        Sh9::project(|d| self.radiance(d), 48)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_and_cosine_lobe_match_closed_forms() {
        // Constant radiance 1: c00 = √(4π)·Y00·… = 2√π, irradiance π everywhere.
        let sh = Sh9::project(|_| DVec3::ONE, 64);
        assert!((sh.c[0].x as f64 - 2.0 * std::f64::consts::PI.sqrt()).abs() < 1e-3);
        for k in 1..9 {
            assert!(sh.c[k].abs().max_element() < 1e-3, "band {k}: {:?}", sh.c[k]);
        }
        for n in [Vec3::Y, Vec3::X, Vec3::new(0.3, -0.8, 0.1)] {
            assert!((sh.irradiance(n).x - std::f32::consts::PI).abs() < 2e-3);
        }
        // Clamped cosine about +Z: f00 = √π/2, f10 = √(π/3), f20 = √(5π)/8.
        let lobe = Sh9::project(|d| DVec3::splat(d.z.max(0.0)), 128);
        let pi = std::f64::consts::PI;
        assert!((lobe.c[0].x as f64 - pi.sqrt() / 2.0).abs() < 2e-3);
        assert!((lobe.c[2].x as f64 - (pi / 3.0).sqrt()).abs() < 2e-3);
        assert!((lobe.c[6].x as f64 - (5.0 * pi).sqrt() / 8.0).abs() < 2e-3);
        // Irradiance of a cosine-lobe sky seen by a normal along +Z: 2π/3 exactly (order 2 is
        // exact for it up to the truncated bands, within a few %).
        let e = lobe.irradiance(Vec3::Z).x as f64;
        assert!((e - 2.0 * pi / 3.0).abs() < 0.08 * e, "{e}");
    }

    #[test]
    fn sky_tops_are_lighter_than_undersides_and_finite() {
        for el in [-10.0f32, 0.0, 5.0, 45.0, 90.0] {
            let s = crate::FrameSettings::sun_direction(30.0, el);
            let sky = SkyModel {
                zenith: Vec3::new(0.3, 0.5, 1.0),
                horizon: Vec3::new(0.7, 0.8, 0.9),
                ground: Vec3::new(0.1, 0.12, 0.06),
                to_sun: s,
                glow: Vec3::splat(0.8),
            };
            let sh = sky.sh();
            let (up, down) = (sh.irradiance(Vec3::Y), sh.irradiance(Vec3::NEG_Y));
            assert!(up.is_finite() && down.is_finite() && sh.irradiance(Vec3::ZERO).is_finite());
            assert!(up.y > 2.0 * down.y, "{el}: {up} vs {down}");
        }
    }
}
