//! The sun's direct beam through a clear sky at three wavelengths standing for linear red,
//! green and blue (680, 550 and 440 nm): Beer–Lambert over the relative air mass (Kasten &
//! Young 1989) with Rayleigh scattering (Hansen & Travis 1974's fit, scaled by pressure),
//! ozone's Chappuis absorption (0.3 atm-cm) and aerosols by Ångström's law. Relative to the
//! sun above the air: warm near the horizon, near white at noon.

/// Wavelengths in µm standing for linear red, green and blue.
pub const WAVELENGTHS_UM: [f64; 3] = [0.680, 0.550, 0.440];

/// Ozone absorption coefficients (cm⁻¹ at STP) at [`WAVELENGTHS_UM`] (Vigroux's Chappuis
/// band values) and the column they apply to.
const OZONE_K: [f64; 3] = [0.040, 0.085, 0.003];
const OZONE_ATM_CM: f64 = 0.3;

/// The air's state for the beam.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClearSky {
    /// Air pressure at the ground, hPa (Rayleigh depth scales with it).
    pub pressure: f64,
    /// Ångström's turbidity β: the aerosol optical depth at 1 µm (0.02 clean, 0.05 rural
    /// default, 0.2 hazy).
    pub turbidity: f64,
    /// Ångström's exponent α (1.3 for continental aerosol).
    pub alpha: f64,
}

impl Default for ClearSky {
    fn default() -> Self {
        Self { pressure: 1013.25, turbidity: 0.05, alpha: 1.3 }
    }
}

/// Relative optical air mass at apparent zenith angle `zenith_deg` (Kasten & Young 1989;
/// 1 overhead, about 38 at the horizon).
pub fn air_mass(zenith_deg: f64) -> f64 {
    let z = zenith_deg.clamp(0.0, 90.0);
    1.0 / (z.to_radians().cos() + 0.50572 * (96.07995 - z).powf(-1.6364))
}

/// Rayleigh optical depth at sea level for `um` µm (Hansen & Travis 1974).
fn rayleigh(um: f64) -> f64 {
    0.008569 * um.powi(-4) * (1.0 + 0.0113 * um.powi(-2) + 0.00013 * um.powi(-4))
}

impl ClearSky {
    /// Vertical optical depths at [`WAVELENGTHS_UM`].
    pub fn optical_depths(&self) -> [f64; 3] {
        let p = self.pressure / 1013.25;
        let mut t = [0.0; 3];
        for (k, um) in WAVELENGTHS_UM.iter().enumerate() {
            t[k] = rayleigh(*um) * p + OZONE_K[k] * OZONE_ATM_CM + self.turbidity * um.powf(-self.alpha);
        }
        t
    }

    /// The beam's linear RGB at the ground for the sun at refraction-corrected `elevation_deg`,
    /// relative to the sun above the air; black once the sun's upper limb has set (−0.833°).
    pub fn sun_rgb(&self, elevation_deg: f64) -> [f64; 3] {
        if elevation_deg <= -0.8333 {
            return [0.0; 3];
        }
        let m = air_mass(90.0 - elevation_deg);
        self.optical_depths().map(|tau| (-tau * m).exp())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_low_sun_is_red_the_high_sun_near_white() {
        let sky = ClearSky::default();
        let ratio = |el: f64| {
            let c = sky.sun_rgb(el);
            c[0] / c[2]
        };
        assert!(ratio(5.0) >= 1.3 * ratio(60.0), "{} vs {}", ratio(5.0), ratio(60.0));
        let noon = sky.sun_rgb(65.0);
        assert!(noon.iter().all(|&c| c > 0.5 && c < 1.0), "{noon:?}");
        assert_eq!(sky.sun_rgb(-2.0), [0.0; 3]);
        assert!((air_mass(0.0) - 1.0).abs() < 1e-3 && (air_mass(90.0) - 37.9).abs() < 0.5);
        // Haze dims and whitens relative to clean air.
        let hazy = ClearSky { turbidity: 0.3, ..sky };
        assert!(hazy.sun_rgb(30.0)[1] < sky.sun_rgb(30.0)[1]);
    }
}
