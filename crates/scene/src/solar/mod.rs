//! The sun's place in the sky at an instant and a place: NREL's Solar Position Algorithm
//! (Reda & Andreas 2004, "Solar position algorithm for solar radiation applications",
//! ±0.0003° over −2000…6000), in f64 throughout. [`when`] turns local dates and time
//! zones into the instant; [`beam`] the sun's colour through a clear sky.

pub mod beam;
mod tables;
pub mod when;

use tables::{B0, B1, L0, L1, L2, L3, L4, L5, NUTATION_ABCD, NUTATION_Y, R0, R1, R2, R3, R4};

/// Where and in which air the sun is seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observer {
    /// Latitude in degrees, north positive.
    pub latitude: f64,
    /// Longitude in degrees, east positive.
    pub longitude: f64,
    /// Height above the ellipsoid in metres.
    pub elevation: f64,
    /// Air pressure in hPa (refraction).
    pub pressure: f64,
    /// Air temperature in °C (refraction).
    pub temperature: f64,
    /// ΔT = TT − UT in seconds.
    pub delta_t: f64,
}

impl Observer {
    /// At a latitude and longitude, at sea level, 1013.25 hPa, 12 °C, ΔT 67 s.
    pub fn at(latitude: f64, longitude: f64) -> Self {
        Self { latitude, longitude, elevation: 0.0, pressure: 1013.25, temperature: 12.0, delta_t: 67.0 }
    }
}

/// The sun's topocentric position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunPosition {
    /// Azimuth in degrees clockwise from north, 0…360.
    pub azimuth: f64,
    /// Elevation in degrees, refraction-corrected.
    pub elevation: f64,
    /// Zenith angle in degrees (90 − elevation).
    pub zenith: f64,
    /// Elevation without refraction.
    pub elevation_geometric: f64,
}

/// The sun's apparent radius plus the refraction at the horizon, in degrees, below which
/// SPA applies no refraction (pvlib's `atmos_refract`).
const ATMOS_REFRACT: f64 = 0.5667;

fn series(terms: &[[f64; 3]], jme: f64) -> f64 {
    terms.iter().map(|[a, b, c]| a * (b + c * jme).cos()).sum()
}

fn poly(sums: &[f64], x: f64) -> f64 {
    sums.iter().rev().fold(0.0, |acc, s| acc * x + s)
}

fn wrap360(x: f64) -> f64 {
    x.rem_euclid(360.0)
}

/// The sun's position at Unix time `unix` (seconds since 1970-01-01T00:00:00 UTC, UT) seen
/// by `o`.
pub fn sun_position(unix: f64, o: &Observer) -> SunPosition {
    let jd = unix / 86400.0 + 2440587.5;
    let jde = jd + o.delta_t / 86400.0;
    let jc = (jd - 2451545.0) / 36525.0;
    let jce = (jde - 2451545.0) / 36525.0;
    let jme = jce / 10.0;
    // The Earth's heliocentric longitude, latitude and radius.
    let l = wrap360((poly(&[&L0[..], &L1, &L2, &L3, &L4, &L5].map(|t| series(t, jme)), jme) / 1e8).to_degrees());
    let b = (poly(&[series(&B0, jme), series(&B1, jme)], jme) / 1e8).to_degrees();
    let r = poly(&[&R0[..], &R1, &R2, &R3, &R4].map(|t| series(t, jme)), jme) / 1e8;
    let theta = wrap360(l + 180.0);
    let beta = -b;
    // Nutation in longitude and obliquity.
    let x = [
        297.85036 + 445267.111480 * jce - 0.0019142 * jce.powi(2) + jce.powi(3) / 189474.0,
        357.52772 + 35999.050340 * jce - 0.0001603 * jce.powi(2) - jce.powi(3) / 300000.0,
        134.96298 + 477198.867398 * jce + 0.0086972 * jce.powi(2) + jce.powi(3) / 56250.0,
        93.27191 + 483202.017538 * jce - 0.0036825 * jce.powi(2) + jce.powi(3) / 327270.0,
        125.04452 - 1934.136261 * jce + 0.0020708 * jce.powi(2) + jce.powi(3) / 450000.0,
    ];
    let (mut dpsi, mut deps) = (0.0, 0.0);
    for (y, [a, bb, c, d]) in NUTATION_Y.iter().zip(NUTATION_ABCD.iter()) {
        let arg = y.iter().zip(x.iter()).map(|(yi, xi)| yi * xi).sum::<f64>().to_radians();
        dpsi += (a + bb * jce) * arg.sin();
        deps += (c + d * jce) * arg.cos();
    }
    let (dpsi, deps) = (dpsi / 36_000_000.0, deps / 36_000_000.0);
    let u = jme / 10.0;
    let eps0 = poly(&[84381.448, -4680.93, -1.55, 1999.25, -51.38, -249.67, -39.05, 7.12, 27.87, 5.79, 2.45], u);
    let eps = eps0 / 3600.0 + deps;
    let lambda = theta + dpsi - 20.4898 / (3600.0 * r);
    // Apparent sidereal time at Greenwich.
    let nu0 =
        wrap360(280.46061837 + 360.98564736629 * (jd - 2451545.0) + 0.000387933 * jc.powi(2) - jc.powi(3) / 38710000.0);
    let nu = nu0 + dpsi * eps.to_radians().cos();
    let (lr, er, br) = (lambda.to_radians(), eps.to_radians(), beta.to_radians());
    let alpha = wrap360((lr.sin() * er.cos() - br.tan() * er.sin()).atan2(lr.cos()).to_degrees());
    let delta = (br.sin() * er.cos() + br.cos() * er.sin() * lr.sin()).asin().to_degrees();
    let h = wrap360(nu + o.longitude - alpha);
    // Parallax: topocentric right ascension, declination and hour angle.
    let xi = (8.794 / (3600.0 * r)).to_radians();
    let phi = o.latitude.to_radians();
    let uu = (0.99664719 * phi.tan()).atan();
    let xt = uu.cos() + o.elevation / 6378140.0 * phi.cos();
    let yt = 0.99664719 * uu.sin() + o.elevation / 6378140.0 * phi.sin();
    let (hr, dr) = (h.to_radians(), delta.to_radians());
    let dalpha = (-xt * xi.sin() * hr.sin()).atan2(dr.cos() - xt * xi.sin() * hr.cos());
    let delta_p = ((dr.sin() - yt * xi.sin()) * dalpha.cos()).atan2(dr.cos() - xt * xi.sin() * hr.cos());
    let h_p = hr - dalpha;
    let e0 = (phi.sin() * delta_p.sin() + phi.cos() * delta_p.cos() * h_p.cos()).asin().to_degrees();
    let refraction = if e0 >= -(0.26667 + ATMOS_REFRACT) {
        (o.pressure / 1010.0) * (283.0 / (273.0 + o.temperature)) * 1.02
            / (60.0 * (e0 + 10.3 / (e0 + 5.11)).to_radians().tan())
    } else {
        0.0
    };
    let e = e0 + refraction;
    let gamma = wrap360(h_p.sin().atan2(h_p.cos() * phi.sin() - delta_p.tan() * phi.cos()).to_degrees());
    SunPosition { azimuth: wrap360(gamma + 180.0), elevation: e, zenith: 90.0 - e, elevation_geometric: e0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's worked example (Reda & Andreas 2004, table A5.1): 2003-10-17 12:30:30
    /// local time (UTC−7), 39.742476° N 105.1786° W, 1830.14 m, 820 hPa, 11 °C, ΔT 67 s:
    /// zenith 50.11162°, azimuth 194.34024°.
    #[test]
    fn the_papers_example() {
        let unix = when::unix_utc(2003, 10, 17, 19, 30, 30.0).unwrap();
        let o = Observer {
            latitude: 39.742476,
            longitude: -105.1786,
            elevation: 1830.14,
            pressure: 820.0,
            temperature: 11.0,
            delta_t: 67.0,
        };
        let p = sun_position(unix, &o);
        assert!((p.zenith - 50.11162).abs() < 1e-4, "zenith {}", p.zenith);
        assert!((p.azimuth - 194.34024).abs() < 1e-4, "azimuth {}", p.azimuth);
    }

    /// Konstanz at the June solstice: the sun culminates in the south near 90 − 47.66 + 23.44.
    #[test]
    fn noon_at_the_solstice_in_konstanz() {
        let o = Observer::at(47.66, 9.18);
        let (mut best, mut at) = (-90.0, 0.0);
        let start = when::unix_utc(2026, 6, 21, 10, 0, 0.0).unwrap();
        for m in 0..180 {
            let p = sun_position(start + m as f64 * 60.0, &o);
            if p.elevation > best {
                (best, at) = (p.elevation, p.azimuth);
            }
        }
        assert!((best - (90.0 - 47.66 + 23.44)).abs() < 0.1, "{best}");
        assert!((at - 180.0).abs() < 1.0, "{at}");
    }
}
