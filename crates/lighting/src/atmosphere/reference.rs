//! The CPU twin of the atmosphere's tables (`shaders/atmosphere.wgsl`): the same
//! parameterisations, the same quadratures, the same bilinear lookups, in f64.

use glam::DVec3;
use rayon::prelude::*;

use super::multiple::Multiple;
use super::size::{AERIAL, SKY_STEPS, SKY_VIEW, TRANSMITTANCE, TRANSMITTANCE_STEPS};
use super::{
    BOTTOM_RADIUS, Coefficients, TOP_RADIUS, advance, azimuth_from_sun, hits_ground, mie_phase, ray_length,
    rayleigh_phase,
};
pub use super::{direction_cosines, horizon_elevation, march_step, split_coord, split_elevation};

const PI: f64 = std::f64::consts::PI;

/// A table of RGB texels looked up as a linearly filtered, edge-clamped texture.
#[derive(Debug, Clone)]
pub struct Table {
    /// Width, height, depth (layers or slices).
    pub dims: [u32; 3],
    /// Texels, x fastest, then y, then z.
    pub texels: Vec<DVec3>,
}

impl Table {
    fn build(dims: [u32; 3], f: impl Fn(u32, u32, u32) -> DVec3 + Sync) -> Table {
        let [w, h, d] = dims;
        let texels = (0..w * h * d).into_par_iter().map(|i| f(i % w, (i / w) % h, i / (w * h))).collect();
        Table { dims, texels }
    }

    /// The texel at (x, y, z).
    pub fn at(&self, x: u32, y: u32, z: u32) -> DVec3 {
        let [w, h, _] = self.dims;
        self.texels[(x + w * (y + h * z)) as usize]
    }

    /// Bilinear lookup at texture coordinates (u, v) of layer `z`.
    pub fn sample2(&self, u: f64, v: f64, z: u32) -> DVec3 {
        let [w, h, _] = self.dims;
        let (x0, x1, fx) = taps(u, w);
        let (y0, y1, fy) = taps(v, h);
        let a = self.at(x0, y0, z).lerp(self.at(x1, y0, z), fx);
        let b = self.at(x0, y1, z).lerp(self.at(x1, y1, z), fx);
        a.lerp(b, fy)
    }

    /// Trilinear lookup at texture coordinates (u, v, w).
    pub fn sample3(&self, u: f64, v: f64, w: f64) -> DVec3 {
        let (z0, z1, fz) = taps(w, self.dims[2]);
        self.sample2(u, v, z0).lerp(self.sample2(u, v, z1), fz)
    }
}

/// The two texels a linear filter blends at texture coordinate `u` over `n` texels.
fn taps(u: f64, n: u32) -> (u32, u32, f64) {
    let x = (u * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
    let x0 = x.floor() as u32;
    (x0, (x0 + 1).min(n - 1), x - x0 as f64)
}

/// Texture coordinate of `x` ∈ [0, 1] spanning texel centres 0 to n − 1.
pub fn unit_to_uv(x: f64, n: u32) -> f64 {
    0.5 / n as f64 + x.clamp(0.0, 1.0) * (1.0 - 1.0 / n as f64)
}

/// Inverse of [`unit_to_uv`] at texel `i`.
fn texel_unit(i: u32, n: u32) -> f64 {
    i as f64 / (n - 1).max(1) as f64
}

/// Transmittance-table coordinates of (r, mu) (Bruneton & Neyret 2008's mapping).
pub fn transmittance_uv(r: f64, mu: f64) -> (f64, f64) {
    let big_h = (TOP_RADIUS * TOP_RADIUS - BOTTOM_RADIUS * BOTTOM_RADIUS).sqrt();
    let rho = (r * r - BOTTOM_RADIUS * BOTTOM_RADIUS).max(0.0).sqrt();
    let d = (-r * mu + (r * r * (mu * mu - 1.0) + TOP_RADIUS * TOP_RADIUS).max(0.0).sqrt()).max(0.0);
    let (d_min, d_max) = (TOP_RADIUS - r, rho + big_h);
    let x_mu = (d - d_min) / (d_max - d_min).max(1e-12);
    (unit_to_uv(x_mu, TRANSMITTANCE[0]), unit_to_uv(rho / big_h, TRANSMITTANCE[1]))
}

/// (r, mu) of the transmittance table's texel (x, y).
fn transmittance_r_mu(x: u32, y: u32) -> (f64, f64) {
    let big_h = (TOP_RADIUS * TOP_RADIUS - BOTTOM_RADIUS * BOTTOM_RADIUS).sqrt();
    let rho = big_h * texel_unit(y, TRANSMITTANCE[1]);
    let r = (rho * rho + BOTTOM_RADIUS * BOTTOM_RADIUS).sqrt();
    let (d_min, d_max) = (TOP_RADIUS - r, rho + big_h);
    let d = d_min + texel_unit(x, TRANSMITTANCE[0]) * (d_max - d_min);
    let mu = if d <= 0.0 { 1.0 } else { ((big_h * big_h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0) };
    (r, mu)
}

/// Optical depth from (r, mu) to the top of the air, through the ground if the ray meets
/// it: `steps` midpoints spaced quadratically (dense near the start, where the air is).
pub fn optical_depth_to_top(c: &Coefficients, r: f64, mu: f64, steps: u32) -> DVec3 {
    let len = (-r * mu + (r * r * (mu * mu - 1.0) + TOP_RADIUS * TOP_RADIUS).max(0.0).sqrt()).max(0.0);
    let mut tau = DVec3::ZERO;
    let n = steps as f64;
    for i in 0..steps {
        let (a, b) = (i as f64 / n, (i + 1) as f64 / n);
        let t = len * (0.5 * (a + b)).powi(2);
        let dt = len * (b * b - a * a);
        let (r_t, _) = advance(r, mu, t);
        tau += c.medium(r_t - BOTTOM_RADIUS).extinction * dt;
    }
    tau
}

/// What a march along a ray gathered.
#[derive(Debug, Clone, Copy, Default)]
pub struct Gathered {
    /// Rayleigh single scattering without its phase.
    pub rayleigh: DVec3,
    /// Mie single scattering without its phase.
    pub mie: DVec3,
    /// Multiple scattering (orders two and up).
    pub multiple: DVec3,
    /// For a ray that ends on the ground, the lit ground it sees.
    pub ground: DVec3,
    /// Transmittance along the ray.
    pub transmittance: DVec3,
}

impl Gathered {
    /// Radiance toward the ray's start at cos θ = `nu` from the sun.
    pub fn radiance(&self, g: f64, nu: f64) -> DVec3 {
        self.single(g, nu) + self.multiple
    }

    /// What the sky-view table's third layer keeps: multiple scattering and the ground.
    pub fn isotropic(&self) -> DVec3 {
        self.multiple + self.ground
    }

    /// Its single scattering (and the ground it sees) at cos θ = `nu` from the sun.
    pub fn single(&self, g: f64, nu: f64) -> DVec3 {
        self.rayleigh * rayleigh_phase(nu) + self.mie * mie_phase(g, nu) + self.ground
    }
}

/// The atmosphere's tables on the CPU.
pub struct Tables {
    /// The coefficients they were made for.
    pub coefficients: Coefficients,
    /// Optical depth to the top of the air by (r, mu): interpolated as depth, where the
    /// transmittance itself would bend between texels, then exponentiated.
    pub transmittance: Table,
    /// The density of scattering orders two and up (made by [`Tables::with_multiple`]).
    pub multiple: Option<Multiple>,
}

impl Tables {
    /// The transmittance table of the air `c` (no multiple scattering yet).
    pub fn transmittance_only(c: Coefficients) -> Tables {
        let transmittance = Table::build([TRANSMITTANCE[0], TRANSMITTANCE[1], 1], |x, y, _| {
            let (r, mu) = transmittance_r_mu(x, y);
            optical_depth_to_top(&c, r, mu, TRANSMITTANCE_STEPS)
        });
        Tables { coefficients: c, transmittance, multiple: None }
    }

    /// Transmittance to the sun from (r, mu_s): zero where the planet hides it.
    pub fn sun_transmittance(&self, r: f64, mu_s: f64) -> DVec3 {
        if hits_ground(r, mu_s) {
            return DVec3::ZERO;
        }
        let (u, v) = transmittance_uv(r, mu_s);
        exp3(-self.transmittance.sample2(u, v, 0))
    }

    /// A march from (r, mu) over `len` km with the sun at cos zenith `mu_s` and cos `nu`
    /// from the ray: single scattering of both kinds, the multiple scattering of
    /// `multiple` if given, and the sunlit ground seen at its end if `ground` (lit by the
    /// sun and, with `multiple`, the sky).
    #[allow(clippy::too_many_arguments)]
    pub fn gather(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        len: f64,
        ground: bool,
        steps: u32,
        multiple: Option<&Multiple>,
    ) -> Gathered {
        let c = &self.coefficients;
        let mut out = Gathered::default();
        let mut tau = DVec3::ZERO;
        for k in 0..steps {
            let (t, dt) = march_step(k, steps, len);
            let (r_t, mu_t) = advance(r, mu, t);
            let m = c.medium(r_t - BOTTOM_RADIUS);
            let mu_st = ((r * mu_s + t * nu) / r_t).clamp(-1.0, 1.0);
            let sun = self.sun_transmittance(r_t, mu_st);
            let weight = exp3(-tau) * step_integral(m.extinction, dt);
            out.rayleigh += m.rayleigh * sun * weight;
            out.mie += m.mie * sun * weight;
            if let Some(ms) = multiple {
                let phi = azimuth_from_sun(mu_t, mu_st, nu);
                out.multiple += ms.density(c, r_t - BOTTOM_RADIUS, mu_st, mu_t, phi) * weight;
            }
            tau += m.extinction * dt;
        }
        out.transmittance = exp3(-tau);
        if ground {
            let mu_sg = ((r * mu_s + len * nu) / BOTTOM_RADIUS).clamp(-1.0, 1.0);
            let sky = multiple.map_or(DVec3::ZERO, |ms| ms.ground_irradiance(mu_sg));
            let lit = (self.sun_transmittance(BOTTOM_RADIUS, mu_sg) * mu_sg.max(0.0) + sky) * (c.ground_albedo / PI);
            out.ground = out.transmittance * lit;
        }
        out
    }

    fn ms(&self) -> Option<&Multiple> {
        self.multiple.as_ref()
    }

    /// The sky-view table for a camera at `altitude` km under a sun at cos zenith `mu_s`.
    pub fn sky_view(&self, altitude: f64, mu_s: f64) -> Table {
        let r = BOTTOM_RADIUS + altitude.max(1e-4);
        Table::build(SKY_VIEW, |x, y, layer| {
            let (mu, nu) = sky_view_direction(r, mu_s, x, y);
            let (len, ground) = ray_length(r, mu);
            let g = self.gather(r, mu, mu_s, nu, len, ground, SKY_STEPS, self.ms());
            [g.rayleigh, g.mie, g.isotropic()][layer as usize]
        })
    }

    /// The aerial-perspective volume (layer pairs: in-scattered radiance, transmittance)
    /// for a camera at `altitude` km, a sun at cos zenith `mu_s` and distances to `reach` km.
    pub fn aerial(&self, altitude: f64, mu_s: f64, reach: f64) -> (Table, Table) {
        let r = BOTTOM_RADIUS + altitude.max(1e-4);
        let g = self.coefficients.mie_g;
        // The air up to the surface the lighting pass draws there: the planet's own ground
        // (below the scene's terrain) neither stops the ray nor shows.
        let gathered = |x: u32, y: u32, z: u32| {
            let (mu, nu) = aerial_direction(mu_s, x, y);
            let d = texel_unit(z, AERIAL[2]) * reach;
            self.gather(r, mu, mu_s, nu, d, false, AERIAL_STEPS, self.ms())
        };
        let scatter = Table::build(AERIAL, |x, y, z| {
            let (_, nu) = aerial_direction(mu_s, x, y);
            let a = gathered(x, y, z);
            a.radiance(g, nu)
        });
        let transmit = Table::build(AERIAL, |x, y, z| gathered(x, y, z).transmittance);
        (scatter, transmit)
    }
}

/// Steps of an aerial-perspective texel's march.
pub const AERIAL_STEPS: u32 = 16;

/// ∫₀^dt e^(−σ·t) dt per channel.
fn step_integral(extinction: DVec3, dt: f64) -> DVec3 {
    (DVec3::ONE - exp3(-extinction * dt)) / extinction.max(DVec3::splat(1e-12))
}

fn exp3(v: DVec3) -> DVec3 {
    DVec3::new(v.x.exp(), v.y.exp(), v.z.exp())
}

/// Sky-view texture coordinates of a view at `elevation` (radians) and `azimuth` from the
/// sun (radians, 0 to π) from radius `r` ([`split_coord`] over the elevations).
pub fn sky_view_uv(r: f64, elevation: f64, azimuth: f64) -> (f64, f64) {
    let [w, h, _] = SKY_VIEW;
    let y = split_coord(r, elevation, h);
    let x = (azimuth / PI).clamp(0.0, 1.0) * (w - 1) as f64;
    ((x + 0.5) / w as f64, (y + 0.5) / h as f64)
}

/// (cos zenith, cos from the sun) of sky-view texel (x, y) from radius `r`.
fn sky_view_direction(r: f64, mu_s: f64, x: u32, y: u32) -> (f64, f64) {
    let [w, h, _] = SKY_VIEW;
    let e = split_elevation(r, y, h);
    let az = x as f64 / (w - 1) as f64 * PI;
    direction_cosines(e, az, mu_s)
}

/// Aerial-perspective texture coordinates (u, v) of a view at `elevation` and `azimuth`
/// from the sun (radians); the third is distance / reach.
pub fn aerial_uv(elevation: f64, azimuth: f64) -> (f64, f64) {
    let [w, h, _] = AERIAL;
    let e = (elevation / (PI / 2.0)).clamp(-1.0, 1.0);
    let y = 0.5 * (h - 1) as f64 * (1.0 + e.signum() * e.abs().sqrt());
    let x = (azimuth / PI).clamp(0.0, 1.0) * (w - 1) as f64;
    ((x + 0.5) / w as f64, (y + 0.5) / h as f64)
}

/// (cos zenith, cos from the sun) of aerial-perspective texel (x, y).
fn aerial_direction(mu_s: f64, x: u32, y: u32) -> (f64, f64) {
    let [w, h, _] = AERIAL;
    let s = 2.0 * y as f64 / (h - 1) as f64 - 1.0;
    let e = s.signum() * s * s * PI / 2.0;
    direction_cosines(e, x as f64 / (w - 1) as f64 * PI, mu_s)
}

/// Sky radiance looked up in a sky-view table made by [`Tables::sky_view`] for radius
/// `BOTTOM_RADIUS + altitude` and sun cos zenith `mu_s`: its three layers, the phase
/// functions applied at the view's exact angle from the sun.
pub fn sky_from_view(view: &Table, c: &Coefficients, altitude: f64, mu_s: f64, elevation: f64, azimuth: f64) -> DVec3 {
    let r = BOTTOM_RADIUS + altitude.max(1e-4);
    let (u, v) = sky_view_uv(r, elevation, azimuth);
    let (_, nu) = direction_cosines(elevation, azimuth, mu_s);
    view.sample2(u, v, 0) * rayleigh_phase(nu) + view.sample2(u, v, 1) * mie_phase(c.mie_g, nu) + view.sample2(u, v, 2)
}
