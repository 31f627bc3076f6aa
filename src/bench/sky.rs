//! `sylva bench sky`: the physical atmosphere against the analytic sky. Along the default
//! walk both render the same frames, interleaved frame by frame (`median_ms` of each and
//! their ratio); what a new sun costs (the tables remade on the GPU, the SH sky and sun
//! colour on the CPU: what a time-lapse pays a frame); then the tables against the
//! brute-force truth ([`super::sky_tables`]).

use std::path::PathBuf;

use anyhow::Result;
use sylva_frames::{Frames, FramesConfig, draw_frame};
use sylva_lighting::atmosphere::Atmosphere;
use sylva_lighting::atmosphere::gpu::{AtmosphereTables, ViewKey};
use sylva_lighting::atmosphere::light::{sky_sh, sun_colour};
use sylva_lighting::atmosphere::reference::Tables;
use sylva_lighting::{FrameSettings, Gpu};
use sylva_scene::LoadedScene;

use super::{interleaved, write_report};
use crate::output::write_png;
use crate::report::stats::{median, percentile};

/// Arguments of `sylva bench sky`.
#[derive(clap::Args, Debug)]
pub struct SkyArgs {
    /// The walk and the frame size.
    #[command(flatten)]
    pub walk: super::WalkArgs,
    /// Report file.
    #[arg(long, default_value = "bench_sky.json")]
    pub json: PathBuf,
    /// Sky directions the tables are judged at, a sun elevation (ten elevations).
    #[arg(long, default_value_t = 60)]
    pub directions: usize,
    /// Monte Carlo paths a channel at each direction the truth is checked at.
    #[arg(long, default_value_t = 4096)]
    pub paths: u32,
    /// Only the frame rows (no accuracy rows: the truth takes a minute).
    #[arg(long)]
    pub frames_only: bool,
}

/// Runs `sylva bench sky`.
pub fn sky(a: &SkyArgs) -> Result<()> {
    a.walk.check()?;
    let loaded = LoadedScene::builtin(a.walk.plants)?;
    let gpu = Gpu::headless()?;
    let air = Atmosphere::default();
    let t0 = std::time::Instant::now();
    let tables = Tables::shared(air.coefficients());
    let tables_ms = t0.elapsed().as_secs_f64() * 1e3;
    // Each config twice, in the order A B B A every round, so that whatever a round's place
    // costs falls on both alike.
    let configs = [("analytic", None), ("atmosphere", Some(air)), ("atmosphere", Some(air)), ("analytic", None)];
    let mut frames: Vec<Frames> = configs
        .iter()
        .map(|_| {
            Frames::new(
                &gpu,
                &loaded.scene,
                &FramesConfig::new(a.walk.width, a.walk.height).cell_size(loaded.cell_size),
            )
        })
        .collect::<Result<_>>()?;
    let to_sun = FrameSettings::sun_direction(loaded.sun.0, loaded.sun.1);
    let settings = |round: usize, k: usize| FrameSettings {
        atmosphere: configs[k].1,
        ..FrameSettings::daylight(a.walk.camera(&loaded, round.saturating_sub(1)), to_sun)
    };
    let stem = a.json.file_stem().map_or("bench_sky".into(), |s| s.to_string_lossy().into_owned());
    let bar = indicatif::ProgressBar::new((a.walk.frames * configs.len()) as u64);
    let step = |frames: &mut Vec<Frames>, round: usize, k: usize| {
        draw_frame(&gpu, &mut frames[k], &loaded.scene, &settings(round, k))
    };
    let after = |frames: &mut Vec<Frames>, round: usize, k: usize, _| -> Result<()> {
        if round == a.walk.frames / 2 && k < 2 {
            let img = frames[k].renderer().read_frame(&gpu)?;
            write_png(&img, &a.json.with_file_name(format!("{stem}_{}.png", configs[k].0)))?;
        }
        bar.inc(u64::from(round > 0));
        Ok(())
    };
    let times = interleaved(&gpu, &mut frames, configs.len(), (1, a.walk.frames), step, after)?;
    bar.finish_and_clear();
    let both = |k: usize| -> Vec<f64> { times[k].iter().chain(&times[3 - k]).copied().collect() };
    let base = median(&both(0));
    let mut rows: Vec<serde_json::Value> = (0..2)
        .map(|k| {
            let t = both(k);
            serde_json::json!({
                "config": configs[k].0,
                "median_ms": median(&t),
                "p95_ms": percentile(&t, 95.0),
                "ratio": median(&t) / base,
                "frame_ms": t,
            })
        })
        .collect();
    for r in &rows {
        crate::outln!(
            "{:<11} median {:>7.1} ms (×{:.3})",
            r["config"].as_str().unwrap_or(""),
            r["median_ms"],
            r["ratio"]
        )?;
    }
    let sun_change = sun_change_ms(&gpu, air, &tables)?;
    crate::outln!(
        "a new sun: tables {:.1} ms on the GPU, SH sky and sun colour {:.1} ms on the CPU; the air's orders iterated once in {:.0} ms",
        sun_change.0,
        sun_change.1,
        tables_ms
    )?;
    rows.push(serde_json::json!({
        "config": "new sun",
        "median_ms": sun_change.0 + sun_change.1,
        "gpu_tables_ms": sun_change.0,
        "cpu_light_ms": sun_change.1,
    }));
    if !a.frames_only {
        rows.extend(super::sky_tables::judge(&gpu, air, a.directions, a.paths)?);
    }
    let extra = serde_json::json!({
        "plants": a.walk.plants,
        "width": a.walk.width,
        "height": a.walk.height,
        "frames": a.walk.frames,
        "visibility_km": air.visibility_km(),
        "ground_albedo": air.ground_albedo,
        "multiple_scattering_ms": tables_ms,
        "timing": "draw_frame to device idle; the two configs interleaved frame by frame, each twice a round in the order analytic, atmosphere, atmosphere, analytic (each row: both runs); one warm-up frame each (the atmosphere's tables made in it)",
    });
    write_report(&a.json, &gpu.describe(), &rows, extra)
}

/// Median cost of a new sun over a day's suns: the GPU's tables (recorded, submitted,
/// waited for) and the CPU's SH sky and sun colour, ms.
fn sun_change_ms(gpu: &Gpu, air: Atmosphere, tables: &Tables) -> Result<(f64, f64)> {
    let mut t = AtmosphereTables::new(&gpu.device);
    let (mut g, mut c) = (Vec::new(), Vec::new());
    for k in 0..12 {
        let el = (2.0 + 6.0 * k as f32).to_radians();
        let to_sun = glam::Vec3::new(0.4 * el.cos(), el.sin(), -0.92 * el.cos());
        let key = ViewKey { air, to_sun, altitude_km: 0.0, reach_km: 0.6 };
        let t0 = std::time::Instant::now();
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        t.update(gpu, &mut enc, key);
        gpu.queue.submit([enc.finish()]);
        gpu.wait()?;
        let t1 = std::time::Instant::now();
        let l = to_sun.as_dvec3();
        std::hint::black_box((sky_sh(tables, 0.0, l), sun_colour(tables, 0.0, l.y)));
        let t2 = std::time::Instant::now();
        // The first includes the air's own transmittance table and the pipelines.
        if k > 0 {
            g.push((t1 - t0).as_secs_f64() * 1e3);
            c.push((t2 - t1).as_secs_f64() * 1e3);
        }
    }
    Ok((median(&g), median(&c)))
}
