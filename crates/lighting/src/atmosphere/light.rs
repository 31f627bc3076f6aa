//! What the atmosphere gives the lighting model: the sun's colour at the plants (its
//! transmittance) and the sky's light as order-2 SH, both in the renderer's units (the
//! sun above the air [`SUN_ABOVE_AIR`] in each channel; a surface's colour is its albedo
//! times its irradiance, so radiance is shown times π).

use glam::{DVec3, Vec3};

use super::reference::{Tables, direction_cosines};
use super::{BOTTOM_RADIUS, ray_length};
use crate::sky::Sh9;

/// The sun above the air in the renderer's units: a sun at 40° through the default air
/// keeps about the analytic sky's green (0.93).
pub const SUN_ABOVE_AIR: f64 = 1.35;
/// Steps of each direction's march for the SH projection.
const SH_STEPS: u32 = 32;
/// Polar cells of the SH projection (twice as many in azimuth).
const SH_CELLS: usize = 24;

/// Sky radiance (per unit sun irradiance) toward world direction `d` (unit, +Y up) from a
/// camera `altitude` km up under the sun at unit `to_sun`: the march of the tables'
/// integrals straight along the ray (no sky-view table), ground seen below the horizon.
pub fn sky_radiance(tables: &Tables, altitude: f64, to_sun: DVec3, d: DVec3) -> DVec3 {
    let r = BOTTOM_RADIUS + altitude.max(1e-4);
    let mu_s = to_sun.y.clamp(-1.0, 1.0);
    let (e, az) = view_angles(d, to_sun);
    let (mu, nu) = direction_cosines(e, az, mu_s);
    let (len, ground) = ray_length(r, mu);
    tables
        .gather(r, mu, mu_s, nu, len, ground, SH_STEPS, tables.multiple.as_ref())
        .radiance(tables.coefficients.mie_g, nu)
}

/// Elevation and azimuth from the sun (radians) of world direction `d` (twin of
/// `atm_view_angles` in `shaders/atmosphere_common.wgsl`).
pub fn view_angles(d: DVec3, to_sun: DVec3) -> (f64, f64) {
    let e = d.y.clamp(-1.0, 1.0).asin();
    let (a, s) = (glam::DVec2::new(d.x, d.z), glam::DVec2::new(to_sun.x, to_sun.z));
    let az = if a.length() > 1e-9 && s.length() > 1e-9 {
        (a.dot(s) / (a.length() * s.length())).clamp(-1.0, 1.0).acos()
    } else {
        0.0
    };
    (e, az)
}

/// The sun's colour at a camera `altitude` km up under the sun at cos zenith `mu_s`.
pub fn sun_colour(tables: &Tables, altitude: f64, mu_s: f64) -> Vec3 {
    (tables.sun_transmittance(BOTTOM_RADIUS + altitude.max(1e-4), mu_s) * SUN_ABOVE_AIR).as_vec3()
}

/// The sky's light at a camera `altitude` km up under the sun at unit `to_sun`, as SH of
/// the shown radiance (π · [`SUN_ABOVE_AIR`] · L): what crowns and ground take as ambient.
pub fn sky_sh(tables: &Tables, altitude: f64, to_sun: DVec3) -> Sh9 {
    let k = std::f64::consts::PI * SUN_ABOVE_AIR;
    Sh9::project(|d| sky_radiance(tables, altitude, to_sun, d) * k, SH_CELLS)
}
