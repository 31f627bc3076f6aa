//! The sky's radiance by Monte Carlo, an independent check of [`super::truth`]: single
//! scattering by a fine adaptive ray march (the sun's transmittance marched at every step);
//! every further order, and the ground's bounces, by paths (forced collisions, the exact
//! phase functions sampled, next-event estimation toward the sun, up to [`MAX_ORDERS`]
//! orders, Russian roulette on spent paths), one scalar path a channel. Unbiased but noisy
//! (a few per cent of the sky's radiance at 4,096 paths): it checks the truth at a few
//! directions, where the iterated orders judge every direction.

use glam::DVec3;
use rayon::prelude::*;

use super::{BOTTOM_RADIUS, Coefficients, TOP_RADIUS, mie_phase, rayleigh_phase};

const PI: f64 = std::f64::consts::PI;
/// Scattering orders a path follows at most (the share left after 40 is below 1e-9).
pub const MAX_ORDERS: u32 = 40;

/// The Monte Carlo sky.
pub struct MonteCarlo {
    c: Coefficients,
    /// Monte Carlo paths a channel for orders two and up.
    pub paths: u32,
}

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Where a ray from `p` along unit `d` leaves the air: its length and whether it ends on
/// the ground.
pub fn segment(p: DVec3, d: DVec3) -> (f64, bool) {
    let b = p.dot(d);
    let c_ground = p.length_squared() - BOTTOM_RADIUS * BOTTOM_RADIUS;
    let disc_g = b * b - c_ground;
    if b < 0.0 && disc_g >= 0.0 {
        let t = -b - disc_g.sqrt();
        if t > 0.0 {
            return (t, true);
        }
    }
    let disc_t = b * b - (p.length_squared() - TOP_RADIUS * TOP_RADIUS);
    ((-b + disc_t.max(0.0).sqrt()).max(0.0), false)
}

/// Steps of the adaptive march from `p` along `d` over `len`: (midpoint, length) pairs no
/// longer than a tenth of the local density's scale along the ray.
fn steps(p: DVec3, d: DVec3, len: f64, mut f: impl FnMut(DVec3, f64) -> bool) {
    let mut t = 0.0;
    while t < len {
        let x = p + d * t;
        let r = x.length();
        let h = r - BOTTOM_RADIUS;
        let scale = if h < 15.0 { 1.2 } else { 8.0 };
        let mu = (x.dot(d) / r).abs();
        let dt = (0.1 * scale / mu.max(1e-3)).clamp(0.01, 2.0).min(len - t);
        if !f(p + d * (t + 0.5 * dt), dt) {
            return;
        }
        t += dt;
    }
}

impl MonteCarlo {
    /// The Monte Carlo sky of the air `c` with `paths` paths a channel and direction.
    pub fn new(c: Coefficients, paths: u32) -> MonteCarlo {
        MonteCarlo { c, paths }
    }

    /// Optical depth from `p` along unit `d` over `len` km (the adaptive march).
    pub fn optical_depth(&self, p: DVec3, d: DVec3, len: f64) -> DVec3 {
        let mut tau = DVec3::ZERO;
        steps(p, d, len, |x, dt| {
            tau += self.c.medium(x.length() - BOTTOM_RADIUS).extinction * dt;
            true
        });
        tau
    }

    /// The sun's transmittance at `p` (zero behind the planet).
    pub fn sun_transmittance(&self, p: DVec3, sun: DVec3) -> DVec3 {
        let (len, ground) = segment(p, sun);
        if ground {
            return DVec3::ZERO;
        }
        let tau = self.optical_depth(p, sun, len);
        exp3(-tau)
    }

    /// Single scattering toward `p` from along `d`, and the view's transmittance.
    pub fn single(&self, p: DVec3, d: DVec3, sun: DVec3) -> (DVec3, DVec3) {
        let (len, _) = segment(p, d);
        let nu = d.dot(sun);
        let (pr, pm) = (rayleigh_phase(nu), mie_phase(self.c.mie_g, nu));
        let mut tau = DVec3::ZERO;
        let mut l = DVec3::ZERO;
        steps(p, d, len, |x, dt| {
            let m = self.c.medium(x.length() - BOTTOM_RADIUS);
            // The step's own transmittance up to its midpoint, then the sun there.
            let t_mid = exp3(-(tau + m.extinction * (0.5 * dt)));
            l += (m.rayleigh * pr + m.mie * pm) * self.sun_transmittance(x, sun) * t_mid * dt;
            tau += m.extinction * dt;
            true
        });
        (l, exp3(-tau))
    }

    /// Sky radiance at a camera `altitude` km up, the sun at cos zenith `mu_s`, looking at
    /// `elevation` (radians) and `azimuth` from the sun (radians).
    pub fn radiance(&self, altitude: f64, mu_s: f64, elevation: f64, azimuth: f64, seed: u64) -> DVec3 {
        let p = DVec3::new(0.0, BOTTOM_RADIUS + altitude.max(1e-4), 0.0);
        let sun = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), mu_s, 0.0);
        let d = DVec3::new(elevation.cos() * azimuth.cos(), elevation.sin(), elevation.cos() * azimuth.sin());
        let (single, _) = self.single(p, d, sun);
        let multiple: Vec<f64> = (0..3usize)
            .into_par_iter()
            .map(|k| {
                let mut rng = Rng(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ ((k as u64 + 1) * 0x9E37_79B9));
                let sum: f64 = (0..self.paths).map(|_| self.path(&mut rng, p, d, sun, k)).sum();
                sum / self.paths.max(1) as f64
            })
            .collect();
        single + DVec3::new(multiple[0], multiple[1], multiple[2])
    }

    /// One path's estimate of channel `k`'s radiance beyond single scattering.
    fn path(&self, rng: &mut Rng, p0: DVec3, d0: DVec3, sun: DVec3, k: usize) -> f64 {
        let (mut p, mut d) = (p0, d0);
        let mut beta = 1.0;
        let mut total = 0.0;
        for order in 1..=MAX_ORDERS {
            let (len, ground) = segment(p, d);
            let tau = self.optical_depth(p, d, len)[k];
            let escape = (-tau).exp();
            let hit_ground = ground && rng.next() < escape;
            if !ground {
                // Forced: every path scatters; its weight is the chance it would have.
                beta *= 1.0 - escape;
            }
            if hit_ground {
                let g = p + d * len;
                let n = g.normalize();
                let cos_s = n.dot(sun).max(0.0);
                if cos_s > 0.0 {
                    total += beta * self.c.ground_albedo / PI * cos_s * self.sun_transmittance(g, sun)[k];
                }
                beta *= self.c.ground_albedo;
                d = cosine_sample(rng, n);
                p = g + n * 1e-6;
            } else {
                let target = -(1.0 - rng.next() * (1.0 - escape)).ln();
                let x = self.march_to(p, d, len, k, target);
                let m = self.c.medium(x.length() - BOTTOM_RADIUS);
                beta *= m.scattering()[k] / m.extinction[k].max(1e-300);
                let (sr, sm) = (m.rayleigh[k], m.mie[k]);
                if order >= 2 {
                    let nu = d.dot(sun);
                    let phase = (sr * rayleigh_phase(nu) + sm * mie_phase(self.c.mie_g, nu)) / (sr + sm).max(1e-300);
                    total += beta * phase * self.sun_transmittance(x, sun)[k];
                }
                let cos =
                    if rng.next() * (sr + sm) < sr { sample_rayleigh(rng) } else { sample_mie(rng, self.c.mie_g) };
                d = rotate(rng, d, cos);
                p = x;
            }
            if order >= 3 && beta < 0.05 {
                let survive = beta / 0.05;
                if rng.next() >= survive {
                    break;
                }
                beta /= survive;
            }
        }
        total
    }

    /// The point along `d` from `p` (within `len`) where channel `k`'s optical depth reaches `target`.
    fn march_to(&self, p: DVec3, d: DVec3, len: f64, k: usize, target: f64) -> DVec3 {
        let mut tau = 0.0;
        let mut t_end = 0.0;
        let mut hit = None;
        steps(p, d, len, |x, dt| {
            let e = self.c.medium(x.length() - BOTTOM_RADIUS).extinction[k];
            let t0 = (x - p).dot(d) - 0.5 * dt;
            if tau + e * dt >= target {
                hit = Some(t0 + (target - tau) / e.max(1e-300));
                return false;
            }
            tau += e * dt;
            t_end = t0 + dt;
            true
        });
        p + d * hit.unwrap_or(t_end).clamp(0.0, len)
    }
}

fn exp3(v: DVec3) -> DVec3 {
    DVec3::new(v.x.exp(), v.y.exp(), v.z.exp())
}

/// cos θ from Rayleigh's phase function (rejection from uniform).
fn sample_rayleigh(rng: &mut Rng) -> f64 {
    loop {
        let mu = 2.0 * rng.next() - 1.0;
        if rng.next() * 2.0 <= 1.0 + mu * mu {
            return mu;
        }
    }
}

/// cos θ from Cornette–Shanks (Henyey–Greenstein proposals kept with (1 + cos²θ) / 2).
fn sample_mie(rng: &mut Rng, g: f64) -> f64 {
    loop {
        let u = rng.next();
        let mu = if g.abs() < 1e-6 {
            2.0 * u - 1.0
        } else {
            let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
            ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
        };
        if rng.next() * 2.0 <= 1.0 + mu * mu {
            return mu;
        }
    }
}

/// A unit vector at cos θ = `cos` from `d`, at a random azimuth.
fn rotate(rng: &mut Rng, d: DVec3, cos: f64) -> DVec3 {
    let (t, b) = d.any_orthonormal_pair();
    let phi = 2.0 * PI * rng.next();
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    (d * cos + t * (sin * phi.cos()) + b * (sin * phi.sin())).normalize()
}

/// A cosine-distributed unit vector about `n`.
fn cosine_sample(rng: &mut Rng, n: DVec3) -> DVec3 {
    let cos = rng.next().sqrt();
    rotate(rng, n, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_phases_have_their_mean_cosines() {
        let mut rng = Rng(7);
        let n = 200_000;
        let ray: f64 = (0..n).map(|_| sample_rayleigh(&mut rng)).sum::<f64>() / n as f64;
        assert!(ray.abs() < 0.01, "rayleigh mean cos {ray}");
        // Cornette–Shanks' mean cosine: 3g(g² + 4) / (5(2 + g²)).
        let g = 0.8;
        let want = 3.0 * g * (g * g + 4.0) / (5.0 * (2.0 + g * g));
        let mie: f64 = (0..n).map(|_| sample_mie(&mut rng, g)).sum::<f64>() / n as f64;
        assert!((mie - want).abs() < 0.01, "mie mean cos {mie}, want {want}");
    }
}
