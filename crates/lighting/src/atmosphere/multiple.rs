//! Multiple scattering, every order (Bruneton & Neyret 2008's iteration on the CPU): the
//! radiance field of each order over altitude, sun elevation and view direction, the
//! scattering density of the next from it (the exact Rayleigh and Cornette–Shanks phases,
//! quadrature normalised per direction), the ground's bounces from each order's
//! irradiance, until [`ORDERS`]; the rest by the last orders' ratio. What the tables keep
//! is the density divided by each kind's scattering coefficient (smooth over altitude):
//! the in-scattered radiance of orders two and up at a point is
//! `σ_R(h)·rayleigh + σ_M(h)·mie`.

use glam::DVec3;
use rayon::prelude::*;

use super::reference::{Tables, march_step, split_coord, split_elevation};
use super::{BOTTOM_RADIUS, Coefficients, TOP_RADIUS, advance, mie_phase, ray_length, rayleigh_phase};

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

    fn unindex(&self, k: usize) -> (usize, usize, usize, usize) {
        let [_, ns, nm, np] = self.dims;
        let m = k % nm;
        let p = (k / nm) % np;
        let j = (k / (nm * np)) % ns;
        let i = k / (nm * np * ns);
        (i, j, m, p)
    }

    /// (r, cos zenith, sun cos zenith, cos from the sun) of a texel.
    fn texel_geometry(&self, i: usize, j: usize, m: usize, p: usize) -> (f64, f64, f64, f64) {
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

    /// Iterates the orders for the air of `tables`.
    pub fn new(tables: &Tables, grid: Grid) -> Multiple {
        let c = tables.coefficients;
        let g = grid;
        let [nh, ns, _, _] = g.dims;
        let count = g.count();
        // The first order: single scattering and the sunlit ground, seen from every texel.
        let first: Vec<DVec3> = (0..count)
            .into_par_iter()
            .map(|k| {
                let (i, j, m, p) = g.unindex(k);
                let (r, mu, mu_s, nu) = g.texel_geometry(i, j, m, p);
                let (len, ground) = ray_length(r, mu);
                tables.gather(r, mu, mu_s, nu, len, ground, g.steps, None).single(c.mie_g, nu)
            })
            .collect();
        let quad: Vec<Quadrature> = (0..nh).into_par_iter().map(|i| Quadrature::new(&g, i).weigh(c.mie_g)).collect();
        let mut field = first;
        let mut ground = ground_irradiance(&g, &field, &quad[0]);
        let mut sky_ground = vec![DVec3::ZERO; ns];
        let mut total = Multiple {
            grid,
            rayleigh: vec![DVec3::ZERO; count],
            mie: vec![DVec3::ZERO; count],
            ground_sky: vec![DVec3::ZERO; ns],
        };
        let mut last_two = [DVec3::ZERO; 2];
        for order in 2..=g.orders {
            // The density of this order from the field of the last.
            let parts: Vec<(DVec3, DVec3)> = (0..count)
                .into_par_iter()
                .map(|k| {
                    let (i, j, m, p) = g.unindex(k);
                    let block = g.index(i, j, 0, 0);
                    quad[i].scatter(m, p, &field[block..block + g.dims[2] * g.dims[3]])
                })
                .collect();
            let density = Multiple {
                grid,
                rayleigh: parts.iter().map(|p| p.0).collect(),
                mie: parts.iter().map(|p| p.1).collect(),
                ground_sky: vec![DVec3::ZERO; ns],
            };
            let sum: DVec3 = density.rayleigh.iter().chain(&density.mie).sum();
            last_two = [last_two[1], sum];
            for k in 0..count {
                total.rayleigh[k] += density.rayleigh[k];
                total.mie[k] += density.mie[k];
            }
            if order == g.orders {
                break;
            }
            // This order's field: the density marched along every texel's ray, and the
            // ground lit by the last order.
            let lit_ground = ground.clone();
            field = (0..count)
                .into_par_iter()
                .map(|k| {
                    let (i, j, m, p) = g.unindex(k);
                    let (r, mu, mu_s, nu) = g.texel_geometry(i, j, m, p);
                    march_density(&c, &density, (r, mu, mu_s, nu), &lit_ground)
                })
                .collect();
            ground = ground_irradiance(&g, &field, &quad[0]);
            for (s, g) in sky_ground.iter_mut().zip(&ground) {
                *s += *g;
            }
        }
        // The orders left: a geometric series of the last two's ratio.
        let q = (last_two[1] / last_two[0].max(DVec3::splat(1e-30))).clamp(DVec3::ZERO, DVec3::splat(0.9));
        let tail = q / (DVec3::ONE - q);
        let scale = DVec3::ONE + tail * share_of_last(&total, last_two[1]);
        for k in 0..count {
            total.rayleigh[k] *= scale;
            total.mie[k] *= scale;
        }
        let first_ground = ground_irradiance_first(tables, &g);
        total.ground_sky = sky_ground.iter().zip(&first_ground).map(|(a, b)| *a + *b).collect();
        total
    }
}

/// The last order's share of the summed orders (to scale the tail onto the whole).
fn share_of_last(total: &Multiple, last: DVec3) -> DVec3 {
    let sum: DVec3 = total.rayleigh.iter().chain(&total.mie).sum();
    last / sum.max(DVec3::splat(1e-30))
}

/// The sky's first-order irradiance on the ground (single scattering arriving there).
fn ground_irradiance_first(tables: &Tables, g: &Grid) -> Vec<DVec3> {
    let c = tables.coefficients;
    let q = Quadrature::new(g, 0);
    (0..g.dims[1])
        .map(|j| {
            let mut e = DVec3::ZERO;
            for (m, p, w, cos) in q.upper() {
                let (r, mu, mu_s, nu) = g.texel_geometry(0, j, m, p);
                let (len, ground) = ray_length(r, mu);
                e += tables.gather(r, mu, mu_s, nu, len, ground, g.steps, None).single(c.mie_g, nu) * (w * cos);
            }
            e
        })
        .collect()
}

/// The local azimuth from the sun of a direction of cos zenith `mu` at cos `nu` from a sun
/// at cos zenith `mu_s`.
pub fn azimuth_from_sun(mu: f64, mu_s: f64, nu: f64) -> f64 {
    let d = ((1.0 - mu * mu) * (1.0 - mu_s * mu_s)).max(0.0).sqrt();
    if d < 1e-9 { 0.0 } else { ((nu - mu * mu_s) / d).clamp(-1.0, 1.0).acos() }
}

/// A texel's field of the next order: its density marched along the ray, and the ground
/// at its end lit by `ground` (irradiance by sun elevation).
fn march_density(c: &Coefficients, density: &Multiple, ray: (f64, f64, f64, f64), ground: &[DVec3]) -> DVec3 {
    let (r, mu, mu_s, nu) = ray;
    let g = &density.grid;
    let (len, hits) = ray_length(r, mu);
    let mut tau = DVec3::ZERO;
    let mut l = DVec3::ZERO;
    for k in 0..g.steps {
        let (t, dt) = march_step(k, g.steps, len);
        let (r_t, mu_t) = advance(r, mu, t);
        let h = r_t - BOTTOM_RADIUS;
        let m = c.medium(h);
        let mu_st = ((r * mu_s + t * nu) / r_t).clamp(-1.0, 1.0);
        let phi = azimuth_from_sun(mu_t, mu_st, nu);
        let j = density.density(c, h, mu_st, mu_t, phi);
        l += j * exp3(-tau) * step_integral(m.extinction, dt);
        tau += m.extinction * dt;
    }
    if hits {
        let mu_sg = ((r * mu_s + len * nu) / BOTTOM_RADIUS).clamp(-1.0, 1.0);
        let e: DVec3 = taps(g.sun_coord(mu_sg), g.dims[1]).into_iter().map(|(j, w)| ground[j] * w).sum();
        l += exp3(-tau) * e * (c.ground_albedo / PI);
    }
    l
}

/// The ground's irradiance of a field (its upward directions at altitude 0) by sun elevation.
fn ground_irradiance(g: &Grid, field: &[DVec3], q: &Quadrature) -> Vec<DVec3> {
    (0..g.dims[1]).map(|j| q.upper().map(|(m, p, w, cos)| field[g.index(0, j, m, p)] * (w * cos)).sum()).collect()
}

/// The direction grid of one altitude as a quadrature over the sphere: every grid
/// direction's solid angle (azimuths mirrored: the field is symmetric about the sun's
/// plane), and the phase weights from each direction to each other.
struct Quadrature {
    /// Per grid direction (m, p): elevation, azimuth and solid angle (both mirrors).
    cells: Vec<(f64, f64, f64)>,
    /// Elevation of the horizon at this altitude.
    horizon: f64,
    /// Elevations on the grid.
    nm: usize,
    /// Per grid direction, the normalised Rayleigh and Mie weights of every grid direction
    /// (filled by [`Quadrature::weigh`]).
    weights: Vec<Vec<(f32, f32)>>,
}

impl Quadrature {
    fn new(g: &Grid, i: usize) -> Quadrature {
        let [_, _, nm, np] = g.dims;
        let r = BOTTOM_RADIUS + g.altitude_of(i).max(1e-4);
        let horizon = super::reference::horizon_elevation(r);
        let e: Vec<f64> = (0..nm).map(|m| split_elevation(r, m as u32, nm as u32)).collect();
        let half = nm / 2;
        // Cell bounds in elevation: midpoints, each half closed at the horizon and the pole.
        let bound = |m: usize, upper_side: bool| -> f64 {
            if m < half {
                if upper_side {
                    if m + 1 == half { horizon } else { 0.5 * (e[m] + e[m + 1]) }
                } else if m == 0 {
                    -PI / 2.0
                } else {
                    0.5 * (e[m - 1] + e[m])
                }
            } else if upper_side {
                if m + 1 == nm { PI / 2.0 } else { 0.5 * (e[m] + e[m + 1]) }
            } else if m == half {
                horizon
            } else {
                0.5 * (e[m - 1] + e[m])
            }
        };
        let dphi = PI / (np - 1) as f64;
        let mut cells = Vec::with_capacity(nm * np);
        for p in 0..np {
            let width = if p == 0 || p + 1 == np { dphi } else { 2.0 * dphi };
            for (m, &em) in e.iter().enumerate() {
                let band = bound(m, true).sin() - bound(m, false).sin();
                cells.push((em, g.azimuth_of(p), band * width));
            }
        }
        Quadrature { cells, horizon, nm, weights: Vec::new() }
    }

    /// Fills the phase weights of the Mie asymmetry `g`.
    fn weigh(mut self, g: f64) -> Quadrature {
        let nm = self.nm;
        self.weights = (0..self.cells.len()).map(|k| self.phase_weights(g, k % nm, k / nm)).collect();
        self
    }

    /// Upward grid directions: (m, p, solid angle, cos zenith).
    fn upper(&self) -> impl Iterator<Item = (usize, usize, f64, f64)> + '_ {
        let nm = self.nm;
        self.cells
            .iter()
            .enumerate()
            .filter(|(_, c)| c.0 > self.horizon.max(0.0))
            .map(move |(k, c)| (k % nm, k / nm, c.2, c.0.sin()))
    }

    /// The normalised phase weights of every grid direction toward direction (m, p).
    fn phase_weights(&self, g: f64, m: usize, p: usize) -> Vec<(f32, f32)> {
        let nm = self.nm;
        let (e0, a0, _) = self.cells[p * nm + m];
        let d0 = (e0.cos() * a0.cos(), e0.sin(), e0.cos() * a0.sin());
        let mut w = Vec::with_capacity(self.cells.len());
        let (mut wr_sum, mut wm_sum) = (0.0, 0.0);
        for &(e, a, omega) in &self.cells {
            let mirrored = a > 0.0 && a < PI - 1e-9;
            let c1 = e.cos() * a.cos() * d0.0 + e.sin() * d0.1;
            let c2 = e.cos() * a.sin() * d0.2;
            // Both mirrors of an azimuth share the cell's solid angle.
            let (wr, wm) = if mirrored {
                let (pa, pb) = (c1 + c2, c1 - c2);
                (
                    0.5 * omega * (rayleigh_phase(pa) + rayleigh_phase(pb)),
                    0.5 * omega * (mie_phase(g, pa) + mie_phase(g, pb)),
                )
            } else {
                (omega * rayleigh_phase(c1 + c2), omega * mie_phase(g, c1 + c2))
            };
            wr_sum += wr;
            wm_sum += wm;
            w.push((wr, wm));
        }
        w.into_iter().map(|(a, b)| ((a / wr_sum) as f32, (b / wm_sum) as f32)).collect()
    }

    /// The phase-weighted mean of `field` over the sphere toward direction (m, p):
    /// Rayleigh's and Mie's.
    fn scatter(&self, m: usize, p: usize, field: &[DVec3]) -> (DVec3, DVec3) {
        let (mut r, mut s) = (DVec3::ZERO, DVec3::ZERO);
        for (l, &(wr, wm)) in field.iter().zip(&self.weights[p * self.nm + m]) {
            r += *l * f64::from(wr);
            s += *l * f64::from(wm);
        }
        (r, s)
    }
}

/// The grid coordinate's two taps and weights (clamped, never across a split half for the
/// view elevation: `split_coord` keeps each half's coordinates inside it).
fn taps(x: f64, n: usize) -> [(usize, f64); 2] {
    let x = x.clamp(0.0, (n - 1) as f64);
    let i0 = x.floor() as usize;
    let i1 = (i0 + 1).min(n - 1);
    let f = x - i0 as f64;
    [(i0, 1.0 - f), (i1, f)]
}

/// ∫₀^dt e^(−σ·t) dt per channel.
fn step_integral(extinction: DVec3, dt: f64) -> DVec3 {
    (DVec3::ONE - exp3(-extinction * dt)) / extinction.max(DVec3::splat(1e-12))
}

fn exp3(v: DVec3) -> DVec3 {
    DVec3::new(v.x.exp(), v.y.exp(), v.z.exp())
}
