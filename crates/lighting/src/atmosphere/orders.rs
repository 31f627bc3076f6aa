//! Iterating every scattering order (Bruneton & Neyret 2008's scheme, on the CPU): the
//! radiance field of each order over the grid of a [`Multiple`], the scattering density of
//! the next from it (the exact Rayleigh and Cornette–Shanks phases, quadrature normalised
//! per direction), the ground's bounces from each order's irradiance, up to
//! [`Grid::orders`]; the rest by the last orders' ratio.

use glam::DVec3;
use rayon::prelude::*;

use super::multiple::{Grid, Multiple, taps};
use super::reference::Tables;
use super::{
    BOTTOM_RADIUS, Coefficients, advance, azimuth_from_sun, march_step, mie_phase, ray_length, rayleigh_phase,
    split_elevation,
};

const PI: f64 = std::f64::consts::PI;

impl Tables {
    /// The tables of the air `c`, made once a process (or read from the folder set by
    /// [`super::cache::set_cache_dir`]): every renderer and test of the same air shares them
    /// (iterating the orders takes seconds).
    pub fn shared(c: Coefficients) -> std::sync::Arc<Tables> {
        use std::sync::{Arc, Mutex};
        static CACHE: Mutex<Vec<(Coefficients, Arc<Tables>)>> = Mutex::new(Vec::new());
        let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, t)) = cache.iter().find(|(k, _)| *k == c) {
            return t.clone();
        }
        let t = Arc::new(super::cache::load_or_make(c));
        if cache.len() >= 4 {
            cache.remove(0);
        }
        cache.push((c, t.clone()));
        t
    }

    /// Every table of the air `c`: transmittance and every order of multiple scattering.
    pub fn new(c: Coefficients) -> Tables {
        Tables::transmittance_only(c).with_multiple()
    }

    /// These tables with the multiple scattering iterated over their transmittance.
    pub fn with_multiple(self) -> Tables {
        self.with_multiple_on(Grid::TABLE)
    }

    /// These tables with the multiple scattering iterated on `grid`.
    pub fn with_multiple_on(mut self, grid: Grid) -> Tables {
        self.multiple = Some(Multiple::new(&self, grid));
        self
    }
}

impl Multiple {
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

/// ∫₀^dt e^(−σ·t) dt per channel.
fn step_integral(extinction: DVec3, dt: f64) -> DVec3 {
    (DVec3::ONE - exp3(-extinction * dt)) / extinction.max(DVec3::splat(1e-12))
}

fn exp3(v: DVec3) -> DVec3 {
    DVec3::new(v.x.exp(), v.y.exp(), v.z.exp())
}
