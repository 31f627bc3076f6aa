//! The density of multiple scattering (orders two and up, iterated in `orders.rs`) over
//! altitude, sun elevation and view direction, and its lookups. What the table keeps is the
//! density divided by each kind's scattering coefficient (smooth over altitude): the
//! in-scattered radiance of orders two and up at a point is `σ_R(h)·rayleigh + σ_M(h)·mie`.

use glam::DVec3;

use super::{BOTTOM_RADIUS, Coefficients, TOP_RADIUS, split_coord, split_elevation};

const PI: f64 = std::f64::consts::PI;
/// Lowest sun elevation the table holds (radians): below it the sky is night.
pub const SUN_MIN: f64 = -12.0 * PI / 180.0;
/// Share of the sun grid below the horizon.
pub const SUN_SPLIT: f64 = 0.3;

/// The grid of a multiple-scattering table and how far its iteration goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Grid {
    /// Altitudes, sun elevations, view elevations (halves above and below the horizon)
    /// and azimuths from the sun (0 to π).
    pub dims: [usize; 4],
    /// Scattering orders computed one by one (the rest by the last two's ratio).
    pub orders: usize,
    /// Steps of each march through the field.
    pub steps: u32,
}

impl Grid {
    /// The renderer's table (its GPU volume is `dims[2]·dims[3]` × `dims[1]` × `dims[0]`).
    pub const TABLE: Grid = Grid { dims: [16, 32, 32, 12], orders: 5, steps: 32 };
}

/// The multiple-scattering density of orders two and up.
#[derive(Debug, Clone)]
pub struct Multiple {
    /// Its grid.
    pub grid: Grid,
    /// Per texel (index [`Multiple::index`]): the Rayleigh and the Mie parts.
    pub rayleigh: Vec<DVec3>,
    /// See [`Multiple::rayleigh`].
    pub mie: Vec<DVec3>,
    /// The ground's irradiance from the sky (orders one and up, no direct sun) by sun
    /// elevation (the table's grid), per unit sun irradiance.
    pub ground_sky: Vec<DVec3>,
}

impl Grid {
    /// Altitude (km) of grid index `i` (dense near the ground).
    pub fn altitude_of(&self, i: usize) -> f64 {
        let x = i as f64 / (self.dims[0] - 1) as f64;
        (TOP_RADIUS - BOTTOM_RADIUS) * x * x
    }

    /// Continuous grid coordinate of altitude `h` km.
    pub fn altitude_coord(&self, h: f64) -> f64 {
        ((h / (TOP_RADIUS - BOTTOM_RADIUS)).clamp(0.0, 1.0)).sqrt() * (self.dims[0] - 1) as f64
    }

    /// Sun elevation (radians) of grid index `j`: [`SUN_SPLIT`] of the grid below the
    /// horizon, the rest above it, each squeezed toward the horizon (sqrt), where twilight
    /// changes the sky fastest.
    pub fn sun_of(&self, j: usize) -> f64 {
        let x = j as f64 / (self.dims[1] - 1) as f64;
        if x < SUN_SPLIT {
            let t = 1.0 - x / SUN_SPLIT;
            SUN_MIN * t * t
        } else {
            let t = (x - SUN_SPLIT) / (1.0 - SUN_SPLIT);
            PI / 2.0 * t * t
        }
    }

    /// Continuous grid coordinate of sun cos zenith `mu_s` (inverse of [`Grid::sun_of`]).
    pub fn sun_coord(&self, mu_s: f64) -> f64 {
        let e = mu_s.clamp(-1.0, 1.0).asin();
        let x = if e < 0.0 {
            SUN_SPLIT * (1.0 - (e / SUN_MIN).clamp(0.0, 1.0).sqrt())
        } else {
            SUN_SPLIT + (1.0 - SUN_SPLIT) * (e / (PI / 2.0)).clamp(0.0, 1.0).sqrt()
        };
        x * (self.dims[1] - 1) as f64
    }

    /// Azimuth from the sun (radians) of grid index `p`.
    pub fn azimuth_of(&self, p: usize) -> f64 {
        p as f64 / (self.dims[3] - 1) as f64 * PI
    }

    /// Flat index of (altitude, sun, view elevation, azimuth); the azimuth blocks follow
    /// each other along x in the GPU's volume (x = azimuth · elevations + elevation).
    pub fn index(&self, i: usize, j: usize, m: usize, p: usize) -> usize {
        ((i * self.dims[1] + j) * self.dims[3] + p) * self.dims[2] + m
    }

    /// Texels in all.
    pub fn count(&self) -> usize {
        self.dims.iter().product()
    }

    pub(super) fn unindex(&self, k: usize) -> (usize, usize, usize, usize) {
        let [_, ns, nm, np] = self.dims;
        let m = k % nm;
        let p = (k / nm) % np;
        let j = (k / (nm * np)) % ns;
        let i = k / (nm * np * ns);
        (i, j, m, p)
    }

    /// (r, cos zenith, sun cos zenith, cos from the sun) of a texel.
    pub(super) fn texel_geometry(&self, i: usize, j: usize, m: usize, p: usize) -> (f64, f64, f64, f64) {
        let r = BOTTOM_RADIUS + self.altitude_of(i).max(1e-4);
        let e = split_elevation(r, m as u32, self.dims[2] as u32);
        let es = self.sun_of(j);
        let phi = self.azimuth_of(p);
        let mu = e.sin();
        (r, mu, es.sin(), e.cos() * phi.cos() * es.cos() + mu * es.sin())
    }
}

impl Multiple {
    /// The density of orders two and up toward a viewer looking along a direction of cos
    /// zenith `mu` and azimuth `phi` from the sun, at altitude `h` under a sun at `mu_s`.
    pub fn density(&self, c: &Coefficients, h: f64, mu_s: f64, mu: f64, phi: f64) -> DVec3 {
        let m = c.medium(h);
        let (r, s) = self.lookup(h, mu_s, mu, phi);
        m.rayleigh * r + m.mie * s
    }

    /// The stored (Rayleigh, Mie) parts, interpolated over the four coordinates.
    pub fn lookup(&self, h: f64, mu_s: f64, mu: f64, phi: f64) -> (DVec3, DVec3) {
        let g = &self.grid;
        let r = BOTTOM_RADIUS + h.max(0.0);
        let ch = g.altitude_coord(h);
        let cs = g.sun_coord(mu_s);
        let cm = split_coord(r, mu.clamp(-1.0, 1.0).asin(), g.dims[2] as u32);
        let cp = (phi.clamp(0.0, PI) / PI) * (g.dims[3] - 1) as f64;
        let (mut a, mut b) = (DVec3::ZERO, DVec3::ZERO);
        for (i, wi) in taps(ch, g.dims[0]) {
            for (j, wj) in taps(cs, g.dims[1]) {
                for (mm, wm) in taps(cm, g.dims[2]) {
                    for (p, wp) in taps(cp, g.dims[3]) {
                        let w = wi * wj * wm * wp;
                        if w > 0.0 {
                            let k = g.index(i, j, mm, p);
                            a += self.rayleigh[k] * w;
                            b += self.mie[k] * w;
                        }
                    }
                }
            }
        }
        (a, b)
    }

    /// The sky's irradiance on the ground under a sun at `mu_s`.
    pub fn ground_irradiance(&self, mu_s: f64) -> DVec3 {
        taps(self.grid.sun_coord(mu_s), self.grid.dims[1]).into_iter().map(|(j, w)| self.ground_sky[j] * w).sum()
    }
}

/// The grid coordinate's two taps and weights (clamped, never across a split half for the
/// view elevation: `split_coord` keeps each half's coordinates inside it).
pub(super) fn taps(x: f64, n: usize) -> [(usize, f64); 2] {
    let x = x.clamp(0.0, (n - 1) as f64);
    let i0 = x.floor() as usize;
    let i1 = (i0 + 1).min(n - 1);
    let f = x - i0 as f64;
    [(i0, 1.0 - f), (i1, f)]
}
