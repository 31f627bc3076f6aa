//! `sylva bench …`: benchmarks with JSON reports, one file per bench on one harness.
//!
//! The harness: [`interleaved`] times configurations frame by frame, so that the machine's
//! drift hits every one alike; [`settle`] and [`measure`] time one view after a temporal
//! method's history has settled; [`truth_frames`] renders the supersampled reference;
//! [`write_report`] writes every bench's JSON in one shape,
//! `{"adapter", "machine", "command", "rows": [...], …}`, with `median_ms` and `mean_flip`
//! in the rows where they apply. Statistics come from [`crate::report::stats`] (one percentile
//! definition for every report) and image errors from [`crate::report::image_metrics`].

pub mod aa;
pub mod cull;
pub mod effects;
pub mod farm;
pub mod frame;
pub mod ground;
pub mod lod;
pub mod shade;
pub mod shadows;
pub mod sky;
mod sky_tables;
pub mod stream;
pub mod stream_landscape;
pub mod wind;

use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use glam::Vec3;
use image::RgbaImage;
use serde::Serialize;
use sylva_lighting::{FrameSettings, FrameStats, Gpu};
use sylva_population::{Camera, LodSettings};
use sylva_scene::Scene;

use crate::output::write_bytes;
use crate::report::image_metrics::box_down;
use sylva_frames::{Frames, FramesConfig, draw_frame, render_frame};

/// The fixed exposure of the benches that compare images: the automatic one adapts over
/// frames, so frames drawn after different histories (a truth drawn once, a frame measured
/// after a TAA cycle) would differ in brightness, not in detail.
pub const BENCH_EXPOSURE: f32 = 0.8;

/// Sun (azimuth, elevation in degrees) of the still views of `bench lod` and `bench aa`:
/// high enough that the views' crowns are lit, low enough for long shadows.
pub const BENCH_SUN: (f32, f32) = (200.0, 32.0);

/// The walk a frame-by-frame bench renders: the default scene's plants, the first `frames` of
/// the default walk divided into `walk_frames` (`fly`'s spacing), and the frame size.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct WalkArgs {
    /// Plants in the default scene.
    #[arg(long, default_value_t = 4000)]
    pub plants: usize,
    /// Frames measured: the first of the walk (each config renders all of them).
    #[arg(long, default_value_t = 24)]
    pub frames: usize,
    /// Frames the whole walk is divided into (the step between frames; `fly`'s default).
    #[arg(long, default_value_t = 120)]
    pub walk_frames: usize,
    /// Frame width.
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Frame height.
    #[arg(long, default_value_t = 360)]
    pub height: u32,
}

impl WalkArgs {
    /// Checks the counts.
    pub fn check(&self) -> Result<()> {
        anyhow::ensure!(self.frames > 0 && self.walk_frames > 0, "--frames and --walk-frames must be at least 1");
        Ok(())
    }

    /// The camera of frame `i` of the walk.
    pub fn camera(&self, loaded: &sylva_scene::LoadedScene, i: usize) -> Camera {
        let aspect = self.width as f32 / self.height as f32;
        let t = i as f32 / self.walk_frames as f32;
        loaded.path.camera(&loaded.scene.terrain, t, sylva_population::DEFAULT_FOV_DEG, aspect)
    }
}

/// The machine a report was measured on: CPU model, logical cores, memory, OS.
pub fn machine() -> serde_json::Value {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu = cpuinfo
        .lines()
        .find_map(|l| l.strip_prefix("model name").and_then(|r| r.split_once(':')).map(|(_, v)| v.trim().to_string()));
    let meminfo = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
    let mem_kib = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok());
    serde_json::json!({
        "cpu": cpu,
        "cores": std::thread::available_parallelism().map_or(0, |n| n.get()),
        "memory_gib": mem_kib.map(|k| (k as f64 / (1 << 20) as f64 * 10.0).round() / 10.0),
        "os": std::env::consts::OS,
    })
}

/// The command line that made a report, as typed (`sylva bench lod --json …`).
pub fn command_line() -> String {
    let mut args = std::env::args();
    args.next();
    std::iter::once("sylva".to_string()).chain(args).collect::<Vec<_>>().join(" ")
}

/// Writes a bench report: `adapter`, [`machine`], [`command_line`] and `rows` first, then
/// every field of `extra` (an object; other values are ignored).
pub fn write_report(path: &Path, adapter: &str, rows: &impl Serialize, extra: serde_json::Value) -> Result<()> {
    let mut out = serde_json::Map::new();
    out.insert("adapter".into(), adapter.into());
    out.insert("machine".into(), machine());
    out.insert("command".into(), command_line().into());
    out.insert("rows".into(), serde_json::to_value(rows)?);
    if let serde_json::Value::Object(m) = extra {
        out.extend(m);
    }
    write_bytes(serde_json::to_string_pretty(&serde_json::Value::Object(out))?.as_bytes(), path)
}

/// Times `step(state, round, config)` for `warmup + rounds` rounds over `configs`
/// configurations, interleaved (every configuration once a round), waiting for the device
/// before and after each step; then `after(state, round, config, what step returned)` runs
/// untimed (reading the frame back, comparing it). Warm-up rounds are not recorded. Per
/// configuration, its step times in ms.
pub fn interleaved<S, R>(
    gpu: &Gpu,
    state: &mut S,
    configs: usize,
    (warmup, rounds): (usize, usize),
    mut step: impl FnMut(&mut S, usize, usize) -> Result<R>,
    mut after: impl FnMut(&mut S, usize, usize, R) -> Result<()>,
) -> Result<Vec<Vec<f64>>> {
    let mut times = vec![Vec::with_capacity(rounds); configs];
    for round in 0..warmup + rounds {
        for (k, t) in times.iter_mut().enumerate() {
            gpu.wait()?;
            let start = Instant::now();
            let r = step(state, round, k)?;
            gpu.wait()?;
            if round >= warmup {
                t.push(start.elapsed().as_secs_f64() * 1e3);
            }
            after(state, round, k, r)?;
        }
    }
    Ok(times)
}

/// Starts a view afresh: neither the TAA history nor the LOD's hysteresis of the previous
/// view or setting carries over (figures would depend on the order measured), then a
/// temporal method's history is built over a jitter cycle, as it is in a fly-through.
pub fn settle(gpu: &Gpu, frames: &mut Frames, scene: &Scene, s: &FrameSettings) -> Result<()> {
    frames.reset_history();
    let still = if frames.renderer().is_taa() { crate::cli::TAA_STILL_FRAMES } else { 1 };
    for _ in 1..still {
        draw_frame(gpu, frames, scene, s)?;
    }
    Ok(())
}

/// One view timed: a warm-up frame (cell uploads), `n` timed frames (submit to device idle),
/// then one read back.
pub struct Measured {
    /// The timed frames, ms.
    pub times_ms: Vec<f64>,
    /// The frame read back after them.
    pub image: RgbaImage,
    /// What that frame drew.
    pub stats: FrameStats,
}

impl Measured {
    /// The median of the timed frames.
    pub fn median_ms(&self) -> f64 {
        crate::report::stats::median(&self.times_ms)
    }
}

/// Times `n` frames of one view (see [`Measured`]); no settling first.
pub fn measure(gpu: &Gpu, frames: &mut Frames, scene: &Scene, s: &FrameSettings, n: usize) -> Result<Measured> {
    draw_frame(gpu, frames, scene, s)?;
    gpu.wait()?;
    let mut times_ms = Vec::new();
    for _ in 0..n.max(1) {
        let t = Instant::now();
        draw_frame(gpu, frames, scene, s)?;
        gpu.wait()?;
        times_ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let (image, stats) = render_frame(gpu, frames, scene, s)?;
    Ok(Measured { times_ms, image, stats })
}

/// [`settle`], then [`measure`].
pub fn measure_settled(gpu: &Gpu, frames: &mut Frames, scene: &Scene, s: &FrameSettings, n: usize) -> Result<Measured> {
    settle(gpu, frames, scene, s)?;
    measure(gpu, frames, scene, s, n)
}

/// A bench view's settings at [`BENCH_EXPOSURE`].
pub fn fixed_exposure(camera: Camera, sun: Vec3) -> FrameSettings {
    FrameSettings { exposure: Some(BENCH_EXPOSURE), ..FrameSettings::daylight(camera, sun) }
}

/// The truth of each camera: full polygons at `k`² samples a pixel (`width·k × height·k`,
/// one sample each, no anti-aliasing), box filtered in linear light to `width × height`.
/// `settings` gives each camera's frame settings; `label` names the cameras in the log.
pub fn truth_frames(
    gpu: &Gpu,
    scene: &Scene,
    cameras: &[(String, Camera)],
    (width, height, k): (u32, u32, u32),
    settings: impl Fn(&Camera) -> FrameSettings,
) -> Result<Vec<RgbaImage>> {
    let (w, h) = (width * k, height * k);
    let lod = LodSettings { enabled: false, viewport_height: h as f32, ..Default::default() };
    let mut frames = Frames::new(
        gpu,
        scene,
        &FramesConfig::new(w, h).lod(lod).antialias(crate::cli::Aa::None.samples(), crate::cli::Aa::None.temporal()),
    )?;
    let mut out = Vec::with_capacity(cameras.len());
    for (name, cam) in cameras {
        let t = Instant::now();
        let (img, _) = render_frame(gpu, &mut frames, scene, &settings(cam))?;
        tracing::debug!("truth {name}: {w}×{h} in {:.1} s", t.elapsed().as_secs_f64());
        out.push(box_down(&img, k));
    }
    Ok(out)
}
