use std::f64::consts::PI;

use glam::DVec3;

use super::light::{sky_radiance, sun_colour};
use super::monte_carlo::MonteCarlo;
use super::multiple::Grid;
use super::reference::{Tables, sky_from_view, split_coord, split_elevation};
use super::truth::Truth;
use super::*;

fn tables() -> std::sync::Arc<Tables> {
    Tables::shared(Atmosphere::default().coefficients())
}

fn luminance(v: DVec3) -> f64 {
    0.2126 * v.x + 0.7152 * v.y + 0.0722 * v.z
}

#[test]
fn grids_round_trip_their_coordinates() {
    let g = Grid::TABLE;
    for j in 0..g.dims[1] {
        assert!((g.sun_coord(g.sun_of(j).sin()) - j as f64).abs() < 1e-9, "sun {j}");
    }
    for h in [1e-4, 0.3, 12.0] {
        let r = BOTTOM_RADIUS + h;
        for y in 0..32 {
            // Within the nudge off the horizon (1e-5 rad, magnified by the sqrt next to it).
            let c = split_coord(r, split_elevation(r, y, 32), 32);
            assert!((c - y as f64).abs() < 0.05, "h {h} y {y}: {c}");
        }
        // Just above and below the horizon fall in different halves.
        let e_h = reference::horizon_elevation(r);
        assert!(split_coord(r, e_h + 1e-7, 32) >= 16.0 && split_coord(r, e_h - 1e-7, 32) <= 15.0);
    }
    // The GPU's uniform holds one ground irradiance a sun grid row.
    assert_eq!(g.dims[1], 32);
}

#[test]
fn transmittance_table_within_one_percent_of_a_fine_march() {
    let c = Atmosphere::default().coefficients();
    let t = Tables::transmittance_only(c);
    let truth = MonteCarlo::new(c, 0);
    let mut worst: f64 = 0.0;
    for h in [0.0, 0.4, 2.0, 9.0, 30.0] {
        for k in 0..40 {
            let el = -2.0 + 92.0 * (k as f64 / 39.0).powi(2);
            let mu = el.to_radians().sin();
            let r = BOTTOM_RADIUS + h + 1e-4;
            if hits_ground(r, mu) {
                continue;
            }
            let p = DVec3::new(0.0, r, 0.0);
            let d = DVec3::new((1.0 - mu * mu).sqrt(), mu, 0.0);
            let (len, _) = monte_carlo::segment(p, d);
            let tau = truth.optical_depth(p, d, len);
            let want = DVec3::new((-tau.x).exp(), (-tau.y).exp(), (-tau.z).exp());
            let got = t.sun_transmittance(r, mu);
            for ch in 0..3 {
                if want[ch] > 1e-3 {
                    worst = worst.max((got[ch] - want[ch]).abs() / want[ch]);
                }
            }
        }
    }
    assert!(worst < 0.01, "worst relative error {worst}");
}

#[test]
fn the_sun_reddens_toward_the_horizon() {
    let t = tables();
    let ratio = |el: f64| {
        let c = sun_colour(&t, 0.0, el.to_radians().sin());
        c.x / c.z
    };
    let (low, high) = (ratio(5.0), ratio(60.0));
    assert!(low >= 1.3 * high, "red/blue at 5°: {low}, at 60°: {high}");
    let noon = sun_colour(&t, 0.0, 60f64.to_radians().sin());
    assert!(noon.min_element() > 0.6 * noon.max_element(), "near white at noon: {noon}");
    assert_eq!(sun_colour(&t, 0.0, -0.05), glam::Vec3::ZERO, "set below the horizon");
}

#[test]
fn the_noon_horizon_is_brighter_than_the_zenith() {
    let t = tables();
    let c = t.coefficients;
    let mu_s = 60f64.to_radians().sin();
    let view = t.sky_view(0.0, mu_s);
    for az in [0.5, 1.5, 3.0] {
        let horizon = luminance(sky_from_view(&view, &c, 0.0, mu_s, 0.01, az));
        let zenith = luminance(sky_from_view(&view, &c, 0.0, mu_s, PI / 2.0 - 1e-3, az));
        assert!(horizon > zenith, "azimuth {az}: horizon {horizon}, zenith {zenith}");
    }
}

#[test]
fn a_twilight_sky_is_finite_and_darker_than_the_day() {
    let t = tables();
    let c = t.coefficients;
    for el in [-4.0f64, -8.0, -30.0] {
        let mu_s = el.to_radians().sin();
        let view = t.sky_view(0.0, mu_s);
        assert!(view.texels.iter().all(|v| v.is_finite() && v.min_element() >= 0.0), "sun at {el}°");
        let day = sky_from_view(&t.sky_view(0.0, 0.5), &c, 0.0, 0.5, 0.3, 1.0);
        let dusk = sky_from_view(&view, &c, 0.0, mu_s, 0.3, 1.0);
        assert!(luminance(dusk) < 0.2 * luminance(day), "sun at {el}°: {dusk} against {day}");
    }
    let below = sky_radiance(&t, 0.0, DVec3::new(0.0, -0.2, 0.98).normalize(), DVec3::new(0.3, -0.5, 0.8).normalize());
    assert!(below.is_finite());
}

/// The sky-view table against the brute-force truth (its orders on a coarse grid here, to
/// keep the test short; `sylva bench sky` runs the full truth over 600 directions and ten
/// suns) and the truth against Monte Carlo at two directions.
#[test]
fn the_sky_view_follows_the_truth() {
    let t = tables();
    let c = t.coefficients;
    let truth = Truth::on(c, Grid { dims: [16, 24, 40, 12], orders: 8, steps: 32 });
    for el_s in [3.0f64, 30.0] {
        let mu_s = el_s.to_radians().sin();
        let view = t.sky_view(0.0, mu_s);
        let mut errs = Vec::new();
        for i in 0..24 {
            let e = ((i % 6) as f64 + 0.5) / 6.0 * 1.5;
            let az = ((i / 6) as f64 + 0.5) / 4.0 * PI;
            let a = sky_from_view(&view, &c, 0.0, mu_s, e, az);
            let b = truth.radiance(0.0, mu_s, e, az);
            errs.push(((a - b) / b).abs().max_element());
        }
        let mean = errs.iter().sum::<f64>() / errs.len() as f64;
        let worst = errs.iter().cloned().fold(0.0, f64::max);
        assert!(mean < 0.02 && worst < 0.05, "sun {el_s}°: mean {mean}, worst {worst}");
    }
    let mc = MonteCarlo::new(c, 1500);
    for (e, az) in [(0.3, 2.0), (0.9, 0.8)] {
        let mu_s = 30f64.to_radians().sin();
        let a = truth.radiance(0.0, mu_s, e, az);
        let b = mc.radiance(0.0, mu_s, e, az, 5);
        let err = ((a - b) / b).abs().max_element();
        assert!(err < 0.06, "direction ({e}, {az}): truth {a}, Monte Carlo {b}");
    }
}
