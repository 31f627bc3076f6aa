//! `sylva bench sky`'s accuracy rows: the atmosphere's tables as the GPU makes them, read
//! back and looked up as the sky pass does, against the brute-force truth
//! (`atmosphere::truth`: single scattering marched finely, every further order iterated on
//! a finer grid to convergence): sky radiance over `directions` directions of the sky at
//! ten sun elevations from −4° to 90°, the sun's transmittance over altitudes and
//! elevations; and the truth against Monte Carlo paths at eight directions.

use std::f64::consts::PI;

use anyhow::Result;
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use sylva_lighting::Gpu;
use sylva_lighting::atmosphere::gpu::{AtmosphereTables, ViewKey};
use sylva_lighting::atmosphere::monte_carlo::MonteCarlo;
use sylva_lighting::atmosphere::reference::{Table, sky_from_view, transmittance_uv};
use sylva_lighting::atmosphere::size::{SKY_VIEW, TRANSMITTANCE};
use sylva_lighting::atmosphere::truth::Truth;
use sylva_lighting::atmosphere::{Atmosphere, BOTTOM_RADIUS};

use crate::report::stats::{max, mean};

/// The sun elevations judged (degrees).
pub const SUN_ELEVATIONS: [f64; 10] = [-4.0, -2.0, 0.0, 2.0, 5.0, 10.0, 20.0, 40.0, 60.0, 90.0];

fn table(dims: [u32; 3], texels: &[[f32; 4]]) -> Table {
    Table { dims, texels: texels.iter().map(|t| DVec3::new(t[0].into(), t[1].into(), t[2].into())).collect() }
}

/// Largest relative error over the channels.
fn rel(a: DVec3, b: DVec3) -> f64 {
    ((a - b) / b.max(DVec3::splat(1e-12))).abs().max_element()
}

/// Stratified sky directions (elevation, azimuth from the sun): uniform in solid angle,
/// from just above the horizon to the zenith, over azimuths 0 to π.
fn directions(n: usize) -> Vec<(f64, f64)> {
    let rows = 10;
    let cols = n.div_ceil(rows).max(1);
    (0..rows * cols)
        .map(|i| {
            let u = ((i % rows) as f64 + 0.5) / rows as f64;
            let e = (0.004 + 0.996 * u).asin();
            (e, ((i / rows) as f64 + 0.5) / cols as f64 * PI)
        })
        .collect()
}

/// The accuracy rows.
pub fn judge(gpu: &Gpu, air: Atmosphere, n: usize, paths: u32) -> Result<Vec<serde_json::Value>> {
    let c = air.coefficients();
    eprintln!("sylva: iterating the truth's scattering orders (about a minute) …");
    let t0 = std::time::Instant::now();
    let truth = Truth::new(c);
    let truth_s = t0.elapsed().as_secs_f64();
    let mut tables = AtmosphereTables::new(&gpu.device);
    let mut rows = Vec::new();
    let dirs = directions(n);
    let mut transmittance = None;
    for el in SUN_ELEVATIONS {
        let mu_s = el.to_radians().sin();
        let (s, co) = (mu_s as f32, el.to_radians().cos() as f32);
        let key = ViewKey { air, to_sun: Vec3::new(0.6 * co, s, -0.8 * co), altitude_km: 0.0, reach_km: 1.0 };
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        tables.update(gpu, &mut enc, key);
        gpu.queue.submit([enc.finish()]);
        let [t, sky, _, _] = tables.read(gpu)?;
        transmittance.get_or_insert(table([TRANSMITTANCE[0], TRANSMITTANCE[1], 1], &t));
        let view = table(SKY_VIEW, &sky);
        let errs: Vec<f64> = dirs
            .par_iter()
            .map(|&(e, az)| rel(sky_from_view(&view, &c, 0.0, mu_s, e, az), truth.radiance(0.0, mu_s, e, az)))
            .collect();
        let within = errs.iter().filter(|&&e| e <= 0.03).count();
        crate::outln!(
            "sun {el:>5.1}°: sky within 3 % of the truth at {within} of {} directions; mean {:.2} %, worst {:.2} %",
            errs.len(),
            100.0 * mean(&errs),
            100.0 * max(&errs)
        )?;
        rows.push(serde_json::json!({
            "config": "tables vs truth",
            "sun_elevation_deg": el,
            "directions": errs.len(),
            "within_3pct": within,
            "share_within_3pct": within as f64 / errs.len() as f64,
            "mean_rel_err": mean(&errs),
            "worst_rel_err": max(&errs),
        }));
    }
    // The sun's transmittance: the GPU's table looked up against the fine march.
    let t = transmittance.expect("ten suns were judged");
    let mut errs = Vec::new();
    for h in [0.0, 0.5, 2.0, 8.0] {
        for k in 0..60 {
            let el = -1.0 + 91.0 * (k as f64 / 59.0).powi(2);
            let mu = el.to_radians().sin();
            let want = truth.transmittance(h, mu);
            if want.min_element() < 1e-3 {
                continue;
            }
            let (u, v) = transmittance_uv(BOTTOM_RADIUS + h.max(1e-4), mu);
            let tau = t.sample2(u, v, 0);
            errs.push(rel(DVec3::new((-tau.x).exp(), (-tau.y).exp(), (-tau.z).exp()), want));
        }
    }
    crate::outln!("sun transmittance: {} samples, worst {:.3} % off the march", errs.len(), 100.0 * max(&errs))?;
    rows.push(serde_json::json!({
        "config": "sun transmittance vs march",
        "samples": errs.len(),
        "mean_rel_err": mean(&errs),
        "worst_rel_err": max(&errs),
    }));
    // The truth against Monte Carlo (two runs of `paths` paths: their spread is its noise).
    for el in [5.0f64, 30.0] {
        let mu_s = el.to_radians().sin();
        let picks: Vec<(f64, f64)> =
            directions(40).into_iter().step_by(10).chain(directions(40).into_iter().skip(5).step_by(10)).collect();
        let mc = MonteCarlo::new(c, paths);
        let out: Vec<(f64, f64)> = picks
            .iter()
            .enumerate()
            .map(|(i, &(e, az))| {
                let a = mc.radiance(0.0, mu_s, e, az, 2 * i as u64);
                let b = mc.radiance(0.0, mu_s, e, az, 2 * i as u64 + 1);
                let m = 0.5 * (a + b);
                (rel(truth.radiance(0.0, mu_s, e, az), m), rel(a, m))
            })
            .collect();
        let diffs: Vec<f64> = out.iter().map(|o| o.0).collect();
        let noise: Vec<f64> = out.iter().map(|o| o.1).collect();
        crate::outln!(
            "truth vs Monte Carlo at sun {el}°: {} directions, mean {:.2} %, worst {:.2} % (the paths' own spread {:.2} %)",
            diffs.len(),
            100.0 * mean(&diffs),
            100.0 * max(&diffs),
            100.0 * mean(&noise)
        )?;
        rows.push(serde_json::json!({
            "config": "truth vs monte carlo",
            "sun_elevation_deg": el,
            "directions": diffs.len(),
            "paths": paths,
            "mean_rel_diff": mean(&diffs),
            "worst_rel_diff": max(&diffs),
            "monte_carlo_spread": mean(&noise),
        }));
    }
    rows.push(serde_json::json!({ "config": "truth", "grid": Truth::GRID.dims, "orders": Truth::GRID.orders, "seconds": truth_s }));
    Ok(rows)
}
