//! A physical atmosphere after Hillaire (2020, "A scalable and production ready sky and
//! atmosphere rendering technique"): Rayleigh and Mie scattering, Mie and ozone absorption
//! over a spherical planet, tabulated as a transmittance table, a multiple-scattering
//! density, a sky-view table and an aerial-perspective volume. [`reference`] is
//! the CPU twin of every table (`shaders/atmosphere.wgsl` computes them on the GPU);
//! [`multiple`] iterates every scattering order (Bruneton & Neyret 2008) where Hillaire
//! assumes isotropic orders beyond the first; [`truth`] judges the tables, and
//! [`monte_carlo`] checks the truth.
//!
//! Lengths are kilometres, coefficients per kilometre; radiance is per unit irradiance of
//! the sun above the air in each channel (linear red, green, blue at 680, 550, 440 nm).

pub mod cache;
pub mod gpu;
pub mod light;
pub mod monte_carlo;
pub mod multiple;
mod orders;
pub mod reference;
pub mod truth;

use glam::DVec3;

/// Planet radius (km): the ground.
pub const BOTTOM_RADIUS: f64 = 6360.0;
/// Radius of the atmosphere's top (km).
pub const TOP_RADIUS: f64 = 6460.0;
/// Rayleigh scattering at sea level (per km) at 680, 550, 440 nm (Hillaire 2020, Bruneton 2017).
pub const RAYLEIGH_SCATTERING: [f64; 3] = [5.802e-3, 13.558e-3, 33.1e-3];
/// Rayleigh density scale height (km).
pub const RAYLEIGH_SCALE: f64 = 8.0;
/// Mie density scale height (km).
pub const MIE_SCALE: f64 = 1.2;
/// Share of the aerosols' extinction that scatters (Hillaire's 3.996 / 4.44).
pub const MIE_ALBEDO: f64 = 0.9;
/// Ångström exponent of the aerosols' extinction over wavelength.
pub const MIE_ANGSTROM: f64 = 1.3;
/// Ozone absorption at its peak density (per km; Hillaire 2020).
pub const OZONE_ABSORPTION: [f64; 3] = [0.650e-3, 1.881e-3, 0.085e-3];
/// Wavelengths (µm) standing for the channels.
pub const WAVELENGTHS_UM: [f64; 3] = [0.680, 0.550, 0.440];
/// Koschmieder's constant: visibility = 3.912 / extinction at 550 nm (2 % contrast).
const KOSCHMIEDER: f64 = 3.912;

/// The air: how hazy, and what the ground reflects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Atmosphere {
    /// Aerosol (Mie) extinction at the ground at 550 nm, per km.
    pub mie_extinction: f64,
    /// Mie phase asymmetry g (Cornette–Shanks).
    pub mie_g: f64,
    /// Diffuse albedo of the ground (what bounces back into the air).
    pub ground_albedo: f64,
}

impl Default for Atmosphere {
    /// A clear rural day: 40 km visibility, ground albedo 0.2.
    fn default() -> Self {
        Self::from_visibility_km(40.0, 0.2)
    }
}

impl Atmosphere {
    /// The air whose meteorological visibility at the ground is `km` (Koschmieder: 2 %
    /// contrast at 550 nm, Rayleigh included; at most the clean air's ~290 km).
    pub fn from_visibility_km(km: f64, ground_albedo: f64) -> Self {
        let ext = (KOSCHMIEDER / km.max(1e-3) - RAYLEIGH_SCATTERING[1]).max(0.0);
        Self { mie_extinction: ext, mie_g: 0.8, ground_albedo: ground_albedo.clamp(0.0, 1.0) }
    }

    /// The air of Ångström turbidity β (aerosol optical depth at 1 µm, as in
    /// `sylva_scene::solar::beam::ClearSky`): its optical depth at 550 nm spread over the
    /// Mie scale height.
    pub fn from_turbidity(beta: f64, ground_albedo: f64) -> Self {
        let tau_550 = beta.max(0.0) * 0.55f64.powf(-MIE_ANGSTROM);
        Self { mie_extinction: tau_550 / MIE_SCALE, mie_g: 0.8, ground_albedo: ground_albedo.clamp(0.0, 1.0) }
    }

    /// The visibility (km) this air gives at the ground.
    pub fn visibility_km(&self) -> f64 {
        KOSCHMIEDER / (self.mie_extinction + RAYLEIGH_SCATTERING[1])
    }

    /// The coefficients of every channel at the ground.
    pub fn coefficients(&self) -> Coefficients {
        let mut mie_ext = [0.0; 3];
        for (k, um) in WAVELENGTHS_UM.iter().enumerate() {
            mie_ext[k] = self.mie_extinction * (um / 0.55).powf(-MIE_ANGSTROM);
        }
        Coefficients {
            rayleigh: DVec3::from(RAYLEIGH_SCATTERING),
            mie_scattering: DVec3::from(mie_ext) * MIE_ALBEDO,
            mie_extinction: DVec3::from(mie_ext),
            ozone: DVec3::from(OZONE_ABSORPTION),
            mie_g: self.mie_g,
            ground_albedo: self.ground_albedo,
        }
    }
}

/// The per-channel coefficients at density 1 (per km).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// Rayleigh scattering (= its extinction).
    pub rayleigh: DVec3,
    /// Mie scattering.
    pub mie_scattering: DVec3,
    /// Mie extinction.
    pub mie_extinction: DVec3,
    /// Ozone absorption at its peak.
    pub ozone: DVec3,
    /// Mie phase asymmetry.
    pub mie_g: f64,
    /// Ground albedo.
    pub ground_albedo: f64,
}

/// What the air does at one point.
#[derive(Debug, Clone, Copy)]
pub struct Medium {
    /// Rayleigh scattering.
    pub rayleigh: DVec3,
    /// Mie scattering.
    pub mie: DVec3,
    /// Total extinction.
    pub extinction: DVec3,
}

impl Medium {
    /// Total scattering.
    pub fn scattering(&self) -> DVec3 {
        self.rayleigh + self.mie
    }
}

impl Coefficients {
    /// The medium at altitude `h` km above the ground.
    pub fn medium(&self, h: f64) -> Medium {
        let h = h.max(0.0);
        let dr = (-h / RAYLEIGH_SCALE).exp();
        let dm = (-h / MIE_SCALE).exp();
        // Ozone: a tent rising from 10 km to its peak at 25 km and falling to 0 at 40 km.
        let doz = (1.0 - (h - 25.0).abs() / 15.0).max(0.0);
        let rayleigh = self.rayleigh * dr;
        let mie = self.mie_scattering * dm;
        Medium { rayleigh, mie, extinction: rayleigh + self.mie_extinction * dm + self.ozone * doz }
    }
}

/// Rayleigh's phase function at cos θ = `nu` (per steradian).
pub fn rayleigh_phase(nu: f64) -> f64 {
    3.0 / (16.0 * std::f64::consts::PI) * (1.0 + nu * nu)
}

/// Cornette–Shanks' Mie phase function at cos θ = `nu` (per steradian).
pub fn mie_phase(g: f64, nu: f64) -> f64 {
    let k = 3.0 / (8.0 * std::f64::consts::PI) * (1.0 - g * g) / (2.0 + g * g);
    k * (1.0 + nu * nu) / (1.0 + g * g - 2.0 * g * nu).max(1e-12).powf(1.5)
}

/// Distance along a ray from radius `r` with zenith cosine `mu` to the sphere of radius
/// `radius` (the far crossing from inside, the near one from outside), if it meets it.
pub fn ray_sphere(r: f64, mu: f64, radius: f64) -> Option<f64> {
    let disc = r * r * (mu * mu - 1.0) + radius * radius;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let far = -r * mu + s;
    let near = -r * mu - s;
    if near > 0.0 {
        Some(near)
    } else if far > 0.0 {
        Some(far)
    } else {
        None
    }
}

/// Whether a ray from radius `r` with zenith cosine `mu` hits the ground.
pub fn hits_ground(r: f64, mu: f64) -> bool {
    mu < 0.0 && r * r * (mu * mu - 1.0) + BOTTOM_RADIUS * BOTTOM_RADIUS >= 0.0
}

/// Length of the ray from radius `r` with zenith cosine `mu` inside the air: to the ground
/// if it meets it, else to the top.
pub fn ray_length(r: f64, mu: f64) -> (f64, bool) {
    if hits_ground(r, mu) {
        let s = (r * r * (mu * mu - 1.0) + BOTTOM_RADIUS * BOTTOM_RADIUS).max(0.0).sqrt();
        ((-r * mu - s).max(0.0), true)
    } else {
        let s = (r * r * (mu * mu - 1.0) + TOP_RADIUS * TOP_RADIUS).max(0.0).sqrt();
        ((-r * mu + s).max(0.0), false)
    }
}

/// Radius and zenith cosine after `t` km along a ray from (`r`, `mu`).
pub fn advance(r: f64, mu: f64, t: f64) -> (f64, f64) {
    let r_t = (t * t + 2.0 * r * mu * t + r * r).max(0.0).sqrt();
    let mu_t = if r_t > 0.0 { ((r * mu + t) / r_t).clamp(-1.0, 1.0) } else { mu };
    (r_t, mu_t)
}

/// Each half of a split elevation grid keeps this far (radians) off the horizon: a ray
/// exactly at the horizon grazes the ground.
const HORIZON_EPS: f64 = 1e-5;

/// Position along a march of `steps` over `len`: step `i`'s midpoint and length
/// (quadratic spacing, as the shader's `march_step`).
pub fn march_step(i: u32, steps: u32, len: f64) -> (f64, f64) {
    let n = steps as f64;
    let (a, b) = (i as f64 / n, (i + 1) as f64 / n);
    (len * (0.5 * (a + b)).powi(2), len * (b * b - a * a))
}

/// Elevation (radians) of the horizon seen from radius `r`.
pub fn horizon_elevation(r: f64) -> f64 {
    let h = (r - BOTTOM_RADIUS).max(0.0);
    -((h * (2.0 * BOTTOM_RADIUS + h)).sqrt() / BOTTOM_RADIUS).atan()
}

/// Continuous texel coordinate (0 to n − 1) of a view at `elevation` from radius `r` on a
/// grid of `n` elevations split at the horizon: the upper half from the horizon up, the
/// lower from it down, each squeezed toward the horizon (sqrt); a coordinate never falls
/// between the halves, so no lookup blends sky with ground.
pub fn split_coord(r: f64, elevation: f64, n: u32) -> f64 {
    let half = (n / 2) as f64;
    let e_h = horizon_elevation(r);
    if elevation >= e_h {
        let t = ((elevation - e_h) / (std::f64::consts::FRAC_PI_2 - e_h)).clamp(0.0, 1.0);
        half + t.sqrt() * (half - 1.0)
    } else {
        let t = ((e_h - elevation) / (e_h + std::f64::consts::FRAC_PI_2)).clamp(0.0, 1.0);
        half - 1.0 - t.sqrt() * (half - 1.0)
    }
}

/// The elevation of texel `y` of [`split_coord`]'s grid (nudged off the horizon itself).
pub fn split_elevation(r: f64, y: u32, n: u32) -> f64 {
    let half = n / 2;
    let e_h = horizon_elevation(r);
    if y >= half {
        let s = (y - half) as f64 / (half - 1) as f64;
        e_h + HORIZON_EPS + s * s * (std::f64::consts::FRAC_PI_2 - e_h - HORIZON_EPS)
    } else {
        let s = (half - 1 - y) as f64 / (half - 1) as f64;
        e_h - HORIZON_EPS - s * s * (e_h + std::f64::consts::FRAC_PI_2 - HORIZON_EPS)
    }
}

/// (cos zenith, cos from the sun) of a view at elevation `e` and azimuth `az` from the sun.
pub fn direction_cosines(e: f64, az: f64, mu_s: f64) -> (f64, f64) {
    let mu = e.sin();
    let sin_s = (1.0 - mu_s * mu_s).max(0.0).sqrt();
    (mu, (e.cos() * az.cos() * sin_s + mu * mu_s).clamp(-1.0, 1.0))
}

/// The local azimuth from the sun of a direction of cos zenith `mu` at cos `nu` from a sun
/// at cos zenith `mu_s`.
pub fn azimuth_from_sun(mu: f64, mu_s: f64, nu: f64) -> f64 {
    let d = ((1.0 - mu * mu) * (1.0 - mu_s * mu_s)).max(0.0).sqrt();
    if d < 1e-9 { 0.0 } else { ((nu - mu * mu_s) / d).clamp(-1.0, 1.0).acos() }
}

/// The table sizes, shared with `shaders/atmosphere.wgsl`.
pub mod size {
    /// Transmittance table: cos zenith × altitude.
    pub const TRANSMITTANCE: [u32; 2] = [256, 64];
    /// Sky-view table: azimuth from the sun × elevation, three layers (Rayleigh and Mie
    /// single scattering without their phase, multiple scattering).
    pub const SKY_VIEW: [u32; 3] = [96, 128, 3];
    /// Aerial-perspective volume: azimuth from the sun × elevation × distance.
    pub const AERIAL: [u32; 3] = [32, 32, 32];
    /// Ray-march steps of a sky-view texel.
    pub const SKY_STEPS: u32 = 64;
    /// Steps of a transmittance texel.
    pub const TRANSMITTANCE_STEPS: u32 = 64;
}

#[cfg(test)]
mod tests;
