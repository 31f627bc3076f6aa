//! `sylva bench aa`: each anti-aliasing method the adapter offers against a truth of 16
//! samples a pixel (4×4 supersampled, box filtered in linear light), on the four views of
//! `bench lod`: frame time, mean FLIP, and shimmer along a slow walk (the frame-to-frame
//! change beyond the truth's, which is the motion itself). Full polygons throughout, so that
//! only the anti-aliasing differs from the truth.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, ensure};
use glam::Vec3;
use image::RgbaImage;
use serde::Serialize;
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::{Camera, LodSettings};
use sylva_scene::Scene;

use super::lod::views;
use super::{BENCH_SUN, fixed_exposure, measure, settle, truth_frames, write_report};
use crate::cli::Aa;
use crate::output::write_png;
use crate::report::image_metrics::{flip_mean, mean_abs};
use crate::report::plot::{Series, plot};
use crate::report::stats::{mean, median};
use sylva_frames::{Frames, FramesConfig, render_frame};

/// Arguments of `sylva bench aa`.
#[derive(clap::Args, Debug)]
pub struct AaArgs {
    /// Plants in the built-in scene.
    #[arg(long, default_value_t = 2000)]
    pub plants: usize,
    /// Frame width.
    #[arg(long, default_value_t = 480)]
    pub width: u32,
    /// Frame height.
    #[arg(long, default_value_t = 270)]
    pub height: u32,
    /// Timed frames per view and method (median).
    #[arg(long, default_value_t = 3)]
    pub frames: usize,
    /// Frames of the slow walk for shimmer (5 cm apart).
    #[arg(long, default_value_t = 12)]
    pub walk: usize,
    /// Step of the walk in metres (5 cm: a walker filmed at 30 fps; the default
    /// fly-through's 120 frames step about 3 m).
    #[arg(long, default_value_t = 0.05)]
    pub step: f32,
    /// Report file.
    #[arg(long, default_value = "bench_aa.json")]
    pub json: PathBuf,
    /// Also write each view's truth and each method's frame as PNGs into this folder.
    #[arg(long)]
    pub images: Option<PathBuf>,
    /// Ground vegetation in the frames (`off`, the default: this bench measures the plants;
    /// `bench ground` measures the grass).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::Off)]
    pub ground: crate::cli::Switch,
}

#[derive(Serialize)]
struct MethodRow {
    /// The method, as `--aa` names it.
    config: Aa,
    aa: Aa,
    samples: u32,
    /// Median frame time per view, ms.
    frame_ms: Vec<f64>,
    /// Mean FLIP against the truth per view.
    flip: Vec<f64>,
    /// Median of every timed frame of every view.
    median_ms: f64,
    mean_frame_ms: f64,
    mean_flip: f64,
    /// Mean absolute frame-to-frame change along the walk (0–255 per channel).
    walk_change: f64,
    /// `walk_change` less the truth's: flicker (negative: the method changes less than the
    /// truth from frame to frame, i.e. it smooths or lags the motion itself).
    shimmer: f64,
    /// Mean FLIP of the walk's frames against the truth's frames: what motion costs (blur,
    /// lag, ghosts), which `shimmer` alone does not show.
    walk_flip: f64,
    time_vs_none: f64,
    flip_vs_none: f64,
    shimmer_vs_none: f64,
}

const SUPERSAMPLE: u32 = 4;
fn walk(start: &Camera, n: usize, step: f32) -> Vec<Camera> {
    let dir = (start.target - start.eye).normalize_or(Vec3::NEG_Z) * Vec3::new(1.0, 0.0, 1.0);
    (0..n)
        .map(|i| Camera {
            eye: start.eye + dir * step * i as f32,
            target: start.target + dir * step * i as f32,
            ..*start
        })
        .collect()
}

fn walk_change(frames: &[RgbaImage]) -> f64 {
    let d: f64 = frames.windows(2).map(|w| mean_abs(&w[0], &w[1])).sum();
    d / (frames.len().saturating_sub(1)).max(1) as f64
}

/// Runs `sylva bench aa`.
pub fn aa(a: &AaArgs) -> Result<()> {
    ensure!(a.frames > 0 && a.walk >= 2, "--frames must be ≥ 1 and --walk ≥ 2");
    ensure!(a.step.is_finite() && a.step > 0.0 && a.step <= 100.0, "--step {}: must be in (0, 100] metres", a.step);
    let mut scene = Scene::default_scene(a.plants, 1)?;
    if !a.ground.on() {
        scene.ground_cover = None;
    }
    let gpu = Gpu::headless()?;
    let sun = FrameSettings::sun_direction(BENCH_SUN.0, BENCH_SUN.1);
    let aspect = a.width as f32 / a.height as f32;
    let views = views(&scene, aspect);
    let path = walk(&views[0].1, a.walk, a.step);
    let settings = |cam: &Camera| fixed_exposure(*cam, sun);
    let full = |h: u32| LodSettings { enabled: false, viewport_height: h as f32, ..Default::default() };

    // The truth: full polygons at 4× the size a side, box filtered.
    let size = (a.width, a.height, SUPERSAMPLE);
    let t0 = Instant::now();
    let truths = truth_frames(&gpu, &scene, &views, size, settings)?;
    if let Some(dir) = &a.images {
        for ((name, _), t) in views.iter().zip(&truths) {
            write_png(t, &dir.join(format!("{name}_truth.png")))?;
        }
    }
    let walk_views: Vec<(String, Camera)> = path.iter().enumerate().map(|(i, c)| (format!("walk {i}"), *c)).collect();
    let truth_walk = truth_frames(&gpu, &scene, &walk_views, size, settings)?;
    let (tw, th) = (a.width * SUPERSAMPLE, a.height * SUPERSAMPLE);
    let truth_change = walk_change(&truth_walk);
    eprintln!(
        "truth: {} views and {} walk frames at {tw}×{th} in {:.0} s",
        views.len(),
        path.len(),
        t0.elapsed().as_secs_f64()
    );

    let mut rows: Vec<MethodRow> = Vec::new();
    for aa in [Aa::None, Aa::Msaa2, Aa::Msaa4, Aa::Msaa8, Aa::Taa] {
        let config = FramesConfig::new(a.width, a.height).lod(full(a.height)).antialias(aa.samples(), aa.temporal());
        let mut frames = match Frames::new(&gpu, &scene, &config) {
            Ok(f) => f,
            Err(e) if aa != Aa::None => {
                eprintln!("{aa:?}: skipped ({e:#})");
                continue;
            }
            Err(e) => return Err(e),
        };
        let (mut frame_ms, mut flip, mut all_ms) = (Vec::new(), Vec::new(), Vec::new());
        // A temporal method starts each view and the walk from a history built over a jitter
        // cycle at its first camera, as it has in a fly-through; the timed frames blend too.
        for (k, (_, cam)) in views.iter().enumerate() {
            settle(&gpu, &mut frames, &scene, &settings(cam))?;
            let m = measure(&gpu, &mut frames, &scene, &settings(cam), a.frames)?;
            frame_ms.push(m.median_ms());
            all_ms.extend_from_slice(&m.times_ms);
            let img = m.image;
            flip.push(flip_mean(&truths[k], &img));
            if let Some(dir) = &a.images {
                let method = serde_json::to_value(aa)?;
                write_png(&img, &dir.join(format!("{}_{}.png", views[k].0, method.as_str().unwrap_or("aa"))))?;
            }
        }
        let mut walked = Vec::new();
        settle(&gpu, &mut frames, &scene, &settings(&path[0]))?;
        for cam in &path {
            walked.push(render_frame(&gpu, &mut frames, &scene, &settings(cam))?.0);
        }
        let change = walk_change(&walked);
        let walk_flip = walked.iter().zip(&truth_walk).map(|(w, t)| flip_mean(t, w)).sum::<f64>() / walked.len() as f64;
        let (mean_frame_ms, mean_flip) = (mean(&frame_ms), mean(&flip));
        let shimmer = change - truth_change;
        let base = rows.first();
        let ratio = |x: f64, b: Option<f64>| b.map_or(1.0, |b| x / b);
        let row = MethodRow {
            config: aa,
            aa,
            median_ms: median(&all_ms),
            samples: aa.samples(),
            time_vs_none: ratio(mean_frame_ms, base.map(|b| b.mean_frame_ms)),
            flip_vs_none: ratio(mean_flip, base.map(|b| b.mean_flip)),
            shimmer_vs_none: ratio(shimmer, base.map(|b| b.shimmer)),
            frame_ms,
            flip,
            mean_frame_ms,
            mean_flip,
            walk_change: change,
            shimmer,
            walk_flip,
        };
        eprintln!(
            "{aa:?}: {:.0} ms (×{:.2}), FLIP {:.4} (×{:.2}), shimmer {:.3} (×{:.2}), walk FLIP {:.4}",
            row.mean_frame_ms,
            row.time_vs_none,
            row.mean_flip,
            row.flip_vs_none,
            row.shimmer,
            row.shimmer_vs_none,
            row.walk_flip
        );
        rows.push(row);
    }
    let extra = serde_json::json!({
        "plants": a.plants,
        "size": [a.width, a.height],
        "truth": format!("{SUPERSAMPLE}×{SUPERSAMPLE} supersampled full polygons, box filtered in linear light"),
        "views": views.iter().map(|v| v.0.clone()).collect::<Vec<_>>(),
        "walk": { "frames": path.len(), "step_m": a.step, "truth_change": truth_change },
        "methods": &rows,
    });
    write_report(&a.json, &gpu.describe(), &rows, extra)?;
    // Error against time, a marker per method: still views and walk.
    let series: Vec<Series> = rows
        .iter()
        .flat_map(|r| {
            let name = serde_json::to_value(r.aa).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default();
            [
                Series {
                    name: format!("{name}: still views"),
                    points: vec![(r.mean_frame_ms, r.mean_flip)],
                    markers: true,
                },
                Series { name: format!("{name}: walk"), points: vec![(r.mean_frame_ms, r.walk_flip)], markers: true },
            ]
        })
        .collect();
    plot(
        &a.json.with_extension("png"),
        &format!("Anti-aliasing: FLIP against 16 samples a pixel ({}×{}, {} plants)", a.width, a.height, a.plants),
        "milliseconds a frame",
        "mean FLIP",
        &series,
        (1000, 600),
    )?;
    Ok(())
}
