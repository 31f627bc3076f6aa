//! The truth the tables are judged by: every scattering order by brute force. Single
//! scattering by a fine adaptive ray march (the sun's transmittance marched at every step,
//! [`MonteCarlo::single`]); the orders beyond iterated one by one to convergence on a grid
//! finer in every dimension than the renderer's ([`Truth::GRID`], ten orders) and marched
//! along the view itself at 256 steps, with no sky-view table in between. [`MonteCarlo`]
//! checks it at a few directions.

use glam::DVec3;

use super::monte_carlo::{MonteCarlo, segment};
use super::multiple::Grid;
use super::reference::{Tables, direction_cosines};
use super::{BOTTOM_RADIUS, Coefficients, ray_length};

/// Steps of the truth's march of the multiple scattering along a view.
const VIEW_STEPS: u32 = 256;

/// The brute-force sky.
pub struct Truth {
    fine: Tables,
    march: MonteCarlo,
}

impl Truth {
    /// The grid of the truth's iterated orders.
    pub const GRID: Grid = Grid { dims: [24, 48, 48, 16], orders: 10, steps: 48 };

    /// The truth of the air `c` (iterating its orders takes tens of seconds).
    pub fn new(c: Coefficients) -> Truth {
        Truth::on(c, Truth::GRID)
    }

    /// The truth with its orders iterated on `grid`.
    pub fn on(c: Coefficients, grid: Grid) -> Truth {
        Truth { fine: Tables::transmittance_only(c).with_multiple_on(grid), march: MonteCarlo::new(c, 0) }
    }

    /// Sky radiance at a camera `altitude` km up, the sun at cos zenith `mu_s`, looking at
    /// `elevation` (radians) and `azimuth` from the sun (radians).
    pub fn radiance(&self, altitude: f64, mu_s: f64, elevation: f64, azimuth: f64) -> DVec3 {
        let r = BOTTOM_RADIUS + altitude.max(1e-4);
        let p = DVec3::new(0.0, r, 0.0);
        let sun = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), mu_s, 0.0);
        let d = DVec3::new(elevation.cos() * azimuth.cos(), elevation.sin(), elevation.cos() * azimuth.sin());
        let (single, _) = self.march.single(p, d, sun);
        let (mu, nu) = direction_cosines(elevation, azimuth, mu_s);
        let (len, ground) = ray_length(r, mu);
        let g = self.fine.gather(r, mu, mu_s, nu, len, ground, VIEW_STEPS, self.fine.multiple.as_ref());
        single + g.multiple + g.ground
    }

    /// Transmittance from a camera `altitude` km up to the top of the air along cos zenith
    /// `mu` (zero where the ray meets the ground).
    pub fn transmittance(&self, altitude: f64, mu: f64) -> DVec3 {
        let p = DVec3::new(0.0, BOTTOM_RADIUS + altitude.max(1e-4), 0.0);
        let d = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), mu, 0.0);
        let (len, ground) = segment(p, d);
        if ground {
            return DVec3::ZERO;
        }
        let tau = self.march.optical_depth(p, d, len);
        DVec3::new((-tau.x).exp(), (-tau.y).exp(), (-tau.z).exp())
    }
}
