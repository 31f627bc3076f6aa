//! `sylva bench wind`: the default walk at a walker's pace in calm air and in a wind,
//! interleaved frame by frame in one run: frame time, the shadow cascades drawn a frame, and
//! the TAA frames' FLIP against a truth of the same instant (16 samples a pixel, full
//! polygons, the same wind at the same time), so that what the wind costs in time and in
//! sharpness (ghosts behind what moves, shadows that lag) is read from one report.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, ensure};
use serde::Serialize;
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::{Camera, DEFAULT_FOV_DEG, Wind};
use sylva_scene::{LoadedScene, Scene};

use super::{BENCH_SUN, fixed_exposure, settle, truth_frames, write_report};
use crate::report::image_metrics::flip_mean;
use crate::report::stats::{mean, median};
use sylva_frames::{Frames, FramesConfig, draw_frame};

/// Arguments of `sylva bench wind`.
#[derive(clap::Args, Debug)]
pub struct WindBenchArgs {
    /// Plants in the built-in scene.
    #[arg(long, default_value_t = 4000)]
    pub plants: usize,
    /// Frame width.
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Frame height.
    #[arg(long, default_value_t = 360)]
    pub height: u32,
    /// Frames of the walk measured, after a few from its start that warm up (each a 30th of a
    /// second after the last).
    #[arg(long, default_value_t = 24)]
    pub frames: usize,
    /// Frames the whole walk would take: 7200 walk the default loop at about 1.6 m/s.
    #[arg(long, default_value_t = 7200)]
    pub walk_frames: usize,
    /// Frames per second: frame i is at i / fps seconds.
    #[arg(long, default_value_t = 30)]
    pub fps: u32,
    /// The wind row's wind, `SPEED,DIRECTION` (m/s, degrees from north it blows from).
    #[arg(long, value_parser = crate::cli::parse_pair_arg, default_value = "6,240")]
    pub wind: (f32, f32),
    /// Every how many frames the TAA frame is compared with its truth.
    #[arg(long, default_value_t = 4)]
    pub truth_every: usize,
    /// Ground vegetation in the frames (the truth draws it as the frames do, its blades by
    /// their bands: the grass's own truth is `bench ground`'s).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub ground: crate::cli::Switch,
    /// Report file.
    #[arg(long, default_value = "bench_wind.json")]
    pub json: PathBuf,
}

#[derive(Serialize)]
struct Row {
    /// "calm" or "wind".
    config: &'static str,
    /// Mean wind speed (m/s).
    wind_speed: f32,
    median_ms: f64,
    p95_ms: f64,
    /// Mean FLIP of the compared TAA frames against their truths.
    mean_flip: f64,
    /// FLIP of each compared frame.
    flip: Vec<f64>,
    /// Shadow cascades drawn a frame, on average.
    cascades_per_frame: f64,
    /// Frame time and FLIP over the calm row's.
    time_vs_calm: f64,
    flip_vs_calm: f64,
}

/// Walk frames drawn before the timed ones (shader compiles, the first cell uploads and the
/// shadow cache's first maps), not recorded.
const WARMUP: usize = 4;

/// Per configuration: its frames and what it measured.
struct Run {
    frames: Frames,
    cascades: Vec<u32>,
    flip: Vec<f64>,
}

/// Runs `sylva bench wind`.
pub fn wind(a: &WindBenchArgs) -> Result<()> {
    ensure!(a.frames >= 2 && a.truth_every >= 1, "--frames must be ≥ 2 and --truth-every ≥ 1");
    ensure!(a.walk_frames >= a.frames, "--walk-frames must be at least --frames");
    ensure!((1..=240).contains(&a.fps), "--fps {}: must be in 1..=240", a.fps);
    let windy = Wind::new(a.wind.0, a.wind.1)
        .filter(|w| !w.is_calm())
        .ok_or_else(|| anyhow::anyhow!("--wind {},{}: needs a speed in (0, 32] m/s", a.wind.0, a.wind.1))?;
    let loaded = LoadedScene::builtin(a.plants)?;
    let mut scene: Scene = loaded.scene;
    if !a.ground.on() {
        scene.ground_cover = None;
    }
    let gpu = Gpu::headless()?;
    let sun = FrameSettings::sun_direction(BENCH_SUN.0, BENCH_SUN.1);
    let aspect = a.width as f32 / a.height as f32;
    let cameras: Vec<Camera> = (0..WARMUP + a.frames)
        .map(|i| loaded.path.camera(&scene.terrain, i as f32 / a.walk_frames as f32, DEFAULT_FOV_DEG, aspect))
        .collect();
    let winds = [Wind::CALM, windy];
    let names = ["calm", "wind"];
    let settings = |k: usize, i: usize| FrameSettings {
        wind: winds[k],
        time: i as f32 / a.fps as f32,
        ..fixed_exposure(cameras[i], sun)
    };
    // As `fly` draws a walk: TAA, cached shadow maps.
    let config = FramesConfig::new(a.width, a.height).antialias(crate::cli::Aa::Taa.samples(), true).shadow_cache(true);
    let mut runs = Vec::new();
    for k in 0..2 {
        let mut frames = Frames::new(&gpu, &scene, &config)?;
        // The walk's first frame gets a history, as a fly's does.
        settle(&gpu, &mut frames, &scene, &settings(k, 0))?;
        runs.push(Run { frames, cascades: Vec::new(), flip: Vec::new() });
    }
    let compared: Vec<usize> =
        (WARMUP..WARMUP + a.frames).filter(|i| (i - WARMUP).is_multiple_of(a.truth_every)).collect();
    let mut shots: Vec<Vec<image::RgbaImage>> = vec![Vec::new(), Vec::new()];
    // Rounds alternate which row goes first (A B, B A, ...): on lavapipe whichever draws
    // first in a round ran slower with the ground on.
    let mut times: Vec<Vec<f64>> = vec![Vec::new(), Vec::new()];
    for i in 0..WARMUP + a.frames {
        let order = if i % 2 == 0 { [0, 1] } else { [1, 0] };
        for k in order {
            gpu.wait()?;
            let start = Instant::now();
            let stats = draw_frame(&gpu, &mut runs[k].frames, &scene, &settings(k, i))?;
            gpu.wait()?;
            if i < WARMUP {
                continue;
            }
            times[k].push(start.elapsed().as_secs_f64() * 1e3);
            runs[k].cascades.push(stats.cascades_drawn);
            if (i - WARMUP).is_multiple_of(a.truth_every) {
                shots[k].push(runs[k].frames.read_frame(&gpu)?);
            }
        }
    }
    eprintln!("walk: {} frames of each row; truths of {} frames each", a.frames, compared.len());
    let mut rows: Vec<Row> = Vec::new();
    for (k, run) in runs.iter_mut().enumerate() {
        let views: Vec<(String, Camera)> = compared.iter().map(|&i| (format!("frame {i}"), cameras[i])).collect();
        // Each truth at its own instant: the camera is found by name, the time by index.
        let at = |cam: &Camera| {
            let i = compared[views.iter().position(|(_, c)| c == cam).unwrap_or(0)];
            settings(k, i)
        };
        let truths = truth_frames(&gpu, &scene, &views, (a.width, a.height, 4), at)?;
        run.flip = truths.iter().zip(&shots[k]).map(|(t, f)| flip_mean(t, f)).collect();
        let ms = &times[k];
        let (calm_ms, calm_flip) = rows.first().map_or((None, None), |r| (Some(r.median_ms), Some(r.mean_flip)));
        let (median_ms, mean_flip) = (median(ms), mean(&run.flip));
        let row = Row {
            config: names[k],
            wind_speed: winds[k].speed,
            median_ms,
            p95_ms: crate::report::stats::percentile(ms, 95.0),
            mean_flip,
            flip: run.flip.clone(),
            cascades_per_frame: mean(&run.cascades.iter().map(|&c| f64::from(c)).collect::<Vec<_>>()),
            time_vs_calm: calm_ms.map_or(1.0, |c| median_ms / c),
            flip_vs_calm: calm_flip.map_or(1.0, |c| mean_flip / c),
        };
        eprintln!(
            "{}: median {:.1} ms (×{:.2}), FLIP {:.4} (×{:.2}), {:.2} cascades a frame",
            row.config, row.median_ms, row.time_vs_calm, row.mean_flip, row.flip_vs_calm, row.cascades_per_frame
        );
        rows.push(row);
    }
    let extra = serde_json::json!({
        "plants": a.plants,
        "size": [a.width, a.height],
        "wind": { "speed": windy.speed, "direction": windy.direction_deg, "gustiness": windy.gustiness },
        "walk": { "frames": a.frames, "warmup": WARMUP, "walk_frames": a.walk_frames, "fps": a.fps },
        "truth": "4×4 supersampled full polygons, no anti-aliasing, box filtered in linear light, at the frame's instant",
        "ground": a.ground.on(),
    });
    write_report(&a.json, &gpu.describe(), &rows, extra)
}
