//! `sylva bench lod`: speed against error. Fixed views of the default walk are rendered with
//! full polygons (the reference) and with the level of detail at a range of qualities; per
//! quality we report what was drawn, the frame time and the image error (mean FLIP, RMSE),
//! plus a plot, a side-by-side image and the popping along the camera path.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use glam::Vec3;
use image::RgbaImage;
use serde::Serialize;
use sylva_lighting::model::Effects;
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::{Camera, CameraPath, LodSettings};

use crate::frame::{Frames, FramesConfig, draw_frame, render_frame};
use crate::output::{write_bytes, write_png};
use crate::plot::{Series, plot};
use sylva_scene::Scene;

/// Arguments of `sylva bench lod`.
#[derive(clap::Args, Debug)]
pub struct LodArgs {
    /// Plants in the default scene.
    #[arg(long, default_value_t = 10_000)]
    pub plants: usize,
    /// Frame width.
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Frame height.
    #[arg(long, default_value_t = 360)]
    pub height: u32,
    /// Timed frames per measurement (median).
    #[arg(long, default_value_t = 3)]
    pub frames: usize,
    /// Quality settings to measure.
    #[arg(long, default_value = "0.25,0.5,0.75,1,1.5,2,3", value_delimiter = ',')]
    pub qualities: Vec<f32>,
    /// Frames along the path for the popping measurement.
    #[arg(long, default_value_t = 24)]
    pub path_frames: usize,
    /// Report file; the plot and images go beside it.
    #[arg(long, default_value = "bench_lod.json")]
    pub json: PathBuf,
    /// Supersampling of the truth: full polygons at this many times the size a side, box
    /// filtered (in linear light) to the frame size (0: no truth).
    #[arg(long, default_value_t = 4)]
    pub truth_supersample: u32,
    /// Anti-aliasing of the measured frames (the truth has none: it is supersampled). TAA,
    /// the renderer's default, settles for a jitter cycle at each view before it is timed.
    #[arg(long, value_enum, default_value_t = crate::Aa::Taa)]
    pub aa: crate::Aa,
    /// Effects of every frame (as `render --effects`): leaving one out shows its share of
    /// the LOD error.
    #[arg(long, default_value = "all")]
    pub effects: String,
    /// Also write every frame measured (truth, full polygons, each quality) as PNGs here.
    #[arg(long)]
    pub images: Option<PathBuf>,
}

#[derive(Serialize, Clone)]
struct Measurement {
    view: String,
    triangles: u64,
    points: u64,
    lines: u64,
    draw_calls: u32,
    frame_ms: f64,
    flip_mean: f64,
    rmse: f64,
    /// Mean FLIP against the supersampled truth (NaN without one).
    flip_truth: f64,
}

#[derive(Serialize)]
struct Setting {
    quality: Option<f32>,
    mean_frame_ms: f64,
    speedup_vs_full: f64,
    mean_flip: f64,
    mean_rmse: f64,
    mean_flip_truth: f64,
    views: Vec<Measurement>,
}

/// The views: near and middle of the walk, a far overview, and a dense stand.
pub(crate) fn views(scene: &Scene, aspect: f32) -> Vec<(String, Camera)> {
    let path = CameraPath::default_walk(&scene.terrain);
    let mut out = vec![
        ("near".to_string(), path.camera(&scene.terrain, 0.0, 60.0, aspect)),
        ("middle".to_string(), path.camera(&scene.terrain, 0.37, 60.0, aspect)),
    ];
    let c = scene.terrain.center;
    let half = scene.terrain.size * 0.5;
    let eye = scene.eye_at(c.x, c.y + half - 5.0, 30.0);
    out.push((
        "far".into(),
        Camera { eye, target: scene.eye_at(c.x, c.y, 0.0), fov_y_deg: 60.0, aspect, near: 0.1, far: 900.0 },
    ));
    // The densest 32 m square, seen from 25 m away.
    let mut best = (0usize, Vec3::ZERO);
    let mut q = scene.population.world.query::<&sylva_population::Transform>();
    let mut grid = std::collections::HashMap::new();
    for t in q.iter() {
        let k = ((t.position.x / 32.0).floor() as i32, (t.position.z / 32.0).floor() as i32);
        let e = grid.entry(k).or_insert((0usize, Vec3::ZERO));
        e.0 += 1;
        e.1 += t.position;
    }
    for (_, (n, sum)) in grid {
        if n > best.0 {
            best = (n, sum / n as f32);
        }
    }
    let target = best.1 + Vec3::new(0.0, 3.0, 0.0);
    let eye = scene.eye_at(target.x, target.z + 25.0, 1.7);
    out.push(("dense".into(), Camera { eye, target, fov_y_deg: 60.0, aspect, near: 0.1, far: 600.0 }));
    out
}

/// Mean FLIP error of `b` against the reference `a` (sRGB, default viewing distance).
pub fn flip_mean(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let rgb = |i: &RgbaImage| i.pixels().flat_map(|p| [p.0[0], p.0[1], p.0[2]]).collect::<Vec<u8>>();
    let (w, h) = a.dimensions();
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(a));
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(b));
    let err = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&err).mean() as f64
}

fn rmse(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let mut s = 0.0f64;
    for (p, q) in a.pixels().zip(b.pixels()) {
        for k in 0..3 {
            let d = (p.0[k] as f64 - q.0[k] as f64) / 255.0;
            s += d * d;
        }
    }
    (s / (a.width() * a.height() * 3).max(1) as f64).sqrt()
}

pub fn mean_abs(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let s: u64 =
        a.pixels().zip(b.pixels()).map(|(p, q)| (0..3).map(|k| p.0[k].abs_diff(q.0[k]) as u64).sum::<u64>()).sum();
    s as f64 / (a.width() * a.height() * 3).max(1) as f64
}

pub(crate) fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { 0.0 } else { v[v.len() / 2] }
}

/// [`measure`] after a temporal method's history has settled at the view (a jitter cycle,
/// from a reset history); the same as `measure` for other methods.
pub(crate) fn measure_settled(
    gpu: &Gpu,
    frames: &mut Frames,
    scene: &Scene,
    s: &FrameSettings,
    n: usize,
    aa: crate::Aa,
) -> Result<(f64, RgbaImage, sylva_lighting::FrameStats)> {
    // A view is a jump: neither the TAA history nor the LOD's hysteresis of the previous
    // view or setting may carry over (the figures would depend on the order measured).
    frames.renderer.reset_history();
    frames.lod.reset_history();
    for _ in 1..aa.still_frames() {
        draw_frame(gpu, frames, scene, s)?;
    }
    measure(gpu, frames, scene, s, n)
}

/// Median wall time of `n` frames (submit + device wait), then one read back.
pub(crate) fn measure(
    gpu: &Gpu,
    frames: &mut Frames,
    scene: &Scene,
    s: &FrameSettings,
    n: usize,
) -> Result<(f64, RgbaImage, sylva_lighting::FrameStats)> {
    draw_frame(gpu, frames, scene, s)?; // warm-up (uploads cells)
    gpu.wait()?;
    let mut times = Vec::new();
    for _ in 0..n.max(1) {
        let t = Instant::now();
        draw_frame(gpu, frames, scene, s)?;
        gpu.wait()?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let (img, stats) = render_frame(gpu, frames, scene, s)?;
    Ok((median(&mut times), img, stats))
}

fn side_by_side(a: &RgbaImage, b: &RgbaImage) -> RgbaImage {
    let (w, h) = a.dimensions();
    let mut out = RgbaImage::new(w * 3, h);
    image::imageops::overlay(&mut out, a, 0, 0);
    image::imageops::overlay(&mut out, b, w as i64, 0);
    let diff = RgbaImage::from_fn(w, h, |x, y| {
        let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
        let d = |k: usize| (p.0[k].abs_diff(q.0[k]) as u32 * 4).min(255) as u8;
        image::Rgba([d(0), d(1), d(2), 255])
    });
    image::imageops::overlay(&mut out, &diff, 2 * w as i64, 0);
    out
}

/// Box-filters an sRGB image by `k` a side, averaging linear light.
pub fn box_down(img: &RgbaImage, k: u32) -> RgbaImage {
    let lin = |c: u8| {
        let c = c as f64 / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    };
    let enc = |c: f64| {
        let s = if c <= 0.0031308 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
        (s.clamp(0.0, 1.0) * 255.0).round() as u8
    };
    RgbaImage::from_fn(img.width() / k, img.height() / k, |x, y| {
        let mut sum = [0.0f64; 3];
        for dy in 0..k {
            for dx in 0..k {
                let p = img.get_pixel(x * k + dx, y * k + dy).0;
                (0..3).for_each(|c| sum[c] += lin(p[c]));
            }
        }
        let n = (k * k) as f64;
        image::Rgba([enc(sum[0] / n), enc(sum[1] / n), enc(sum[2] / n), 255])
    })
}

/// A view's settings, at a fixed exposure: the automatic one adapts over frames, so frames
/// drawn after different histories (a truth drawn once, a frame measured after a TAA cycle)
/// would differ in brightness, not in detail.
fn lit(camera: Camera, sun: Vec3, effects: Effects) -> FrameSettings {
    FrameSettings { exposure: Some(BENCH_EXPOSURE), effects, ..FrameSettings::daylight(camera, sun) }
}

/// The fixed exposure of `bench lod` and `bench aa`.
pub(crate) const BENCH_EXPOSURE: f32 = 0.8;

/// The truth of each view: full polygons at `truth_supersample`² samples a pixel.
fn truth_frames(
    gpu: &Gpu,
    scene: &Scene,
    views: &[(String, Camera)],
    sun: Vec3,
    a: &LodArgs,
    effects: Effects,
) -> Result<Vec<RgbaImage>> {
    let k = a.truth_supersample;
    if k == 0 {
        return Ok(Vec::new());
    }
    let (w, h) = (a.width * k, a.height * k);
    let lod = LodSettings { enabled: false, viewport_height: h as f32, ..Default::default() };
    let mut frames = Frames::new(gpu, scene, &FramesConfig::new(w, h).lod(lod))?;
    let mut out = Vec::new();
    for (name, cam) in views {
        let t = Instant::now();
        let (img, _) = render_frame(gpu, &mut frames, scene, &lit(*cam, sun, effects))?;
        eprintln!("truth {name}: {w}×{h} in {:.1} s", t.elapsed().as_secs_f64());
        out.push(box_down(&img, k));
    }
    Ok(out)
}

/// Runs `sylva bench lod`.
pub fn lod(a: &LodArgs) -> Result<()> {
    let effects = Effects::parse(&a.effects).map_err(|e| anyhow::anyhow!("--effects: {e}"))?;
    let scene = Scene::default_scene(a.plants, 1)?;
    let gpu = Gpu::headless()?;
    let aspect = a.width as f32 / a.height as f32;
    let sun = FrameSettings::sun_direction(200.0, 32.0);
    let base = LodSettings { viewport_height: a.height as f32, ..Default::default() };
    let config = FramesConfig::new(a.width, a.height).lod(LodSettings { enabled: false, ..base }).aa(a.aa);
    let mut frames = Frames::new(&gpu, &scene, &config)?;
    let dir = a.json.with_extension("");
    let views = views(&scene, aspect);
    eprintln!("adapter {}; {} plants; {} views", gpu.describe(), a.plants, views.len());

    let truths = truth_frames(&gpu, &scene, &views, sun, a, effects)?;
    let save = |kind: &str, view: &str, img: &RgbaImage| -> Result<()> {
        match &a.images {
            Some(d) => write_png(img, &d.join(format!("{kind}_{view}.png"))),
            None => Ok(()),
        }
    };
    for ((name, _), t) in views.iter().zip(&truths) {
        save("truth", name, t)?;
    }
    let truth_flip = |k: usize, img: &RgbaImage| truths.get(k).map_or(f64::NAN, |t| flip_mean(t, img));
    let mut refs = Vec::new();
    let mut full = Vec::new();
    for (k, (name, cam)) in views.iter().enumerate() {
        let s = lit(*cam, sun, effects);
        let (ms, img, st) = measure_settled(&gpu, &mut frames, &scene, &s, a.frames, a.aa)?;
        eprintln!("reference {name}: {ms:.0} ms, {} triangles", st.triangles);
        save("polygons", name, &img)?;
        full.push(Measurement {
            view: name.clone(),
            triangles: st.triangles,
            points: st.points,
            lines: st.lines,
            draw_calls: st.draw_calls,
            frame_ms: ms,
            flip_mean: 0.0,
            rmse: 0.0,
            flip_truth: truth_flip(k, &img),
        });
        refs.push(img);
    }
    let full_ms = full.iter().map(|m| m.frame_ms).sum::<f64>() / full.len() as f64;
    let mean_truth = |v: &[Measurement]| v.iter().map(|m| m.flip_truth).sum::<f64>() / v.len().max(1) as f64;
    let mut settings = vec![Setting {
        quality: None,
        mean_frame_ms: full_ms,
        speedup_vs_full: 1.0,
        mean_flip: 0.0,
        mean_rmse: 0.0,
        mean_flip_truth: mean_truth(&full),
        views: full,
    }];
    eprintln!("full polygons against the truth (the aliasing floor): FLIP {:.4}", settings[0].mean_flip_truth);
    for &q in &a.qualities {
        frames.lod.settings = LodSettings { quality: q, enabled: true, ..base };
        let mut ms = Vec::new();
        for (k, ((name, cam), r)) in views.iter().zip(&refs).enumerate() {
            let s = lit(*cam, sun, effects);
            let (t, img, st) = measure_settled(&gpu, &mut frames, &scene, &s, a.frames, a.aa)?;
            save(&format!("q{q}"), name, &img)?;
            if q == 1.0 && name == "middle" {
                write_png(&side_by_side(r, &img), &dir.join("side_by_side_middle.png"))?;
            }
            ms.push(Measurement {
                view: name.clone(),
                triangles: st.triangles,
                points: st.points,
                lines: st.lines,
                draw_calls: st.draw_calls,
                frame_ms: t,
                flip_mean: flip_mean(r, &img),
                rmse: rmse(r, &img),
                flip_truth: truth_flip(k, &img),
            });
        }
        let n = ms.len() as f64;
        let mean_ms = ms.iter().map(|m| m.frame_ms).sum::<f64>() / n;
        let s = Setting {
            quality: Some(q),
            mean_frame_ms: mean_ms,
            speedup_vs_full: full_ms / mean_ms,
            mean_flip: ms.iter().map(|m| m.flip_mean).sum::<f64>() / n,
            mean_rmse: ms.iter().map(|m| m.rmse).sum::<f64>() / n,
            mean_flip_truth: mean_truth(&ms),
            views: ms,
        };
        eprintln!(
            "quality {q}: {:.0} ms (×{:.1}), FLIP {:.4}, RMSE {:.4}, FLIP against the truth {:.4}",
            s.mean_frame_ms, s.speedup_vs_full, s.mean_flip, s.mean_rmse, s.mean_flip_truth
        );
        settings.push(s);
    }

    // Popping: frame-to-frame change along the path beyond what the reference shows.
    let path = CameraPath::default_walk(&scene.terrain);
    let mut change = |lod: Option<f32>| -> Result<Vec<f64>> {
        frames.lod.settings = match lod {
            Some(q) => LodSettings { quality: q, enabled: true, ..base },
            None => LodSettings { enabled: false, ..base },
        };
        let mut prev: Option<RgbaImage> = None;
        let mut out = Vec::new();
        frames.renderer.reset_history();
        let first = path.camera(&scene.terrain, 0.1, 60.0, aspect);
        for _ in 1..a.aa.still_frames() {
            draw_frame(&gpu, &mut frames, &scene, &lit(first, sun, effects))?;
        }
        for i in 0..a.path_frames {
            // Small steps (about 25 cm): LOD changes, not motion, should dominate the difference.
            let cam = path.camera(&scene.terrain, 0.1 + i as f32 * 0.0003, 60.0, aspect);
            let (img, _) = render_frame(&gpu, &mut frames, &scene, &lit(cam, sun, effects))?;
            if let Some(p) = &prev {
                out.push(mean_abs(p, &img));
            }
            prev = Some(img);
        }
        Ok(out)
    };
    let ref_change = change(None)?;
    let lod_change = change(Some(1.0))?;
    let extra: Vec<f64> = lod_change.iter().zip(&ref_change).map(|(l, r)| l - r).collect();
    let popping_mean = extra.iter().sum::<f64>() / extra.len().max(1) as f64;
    let popping_max = extra.iter().copied().fold(f64::NEG_INFINITY, f64::max);

    let points: Vec<(f64, f64)> = settings.iter().map(|s| (s.mean_flip, s.mean_frame_ms)).collect();
    plot(
        &dir.join("time_vs_error.png"),
        &format!("LOD: frame time against error ({} plants, {}×{})", a.plants, a.width, a.height),
        "mean FLIP against full polygons",
        "frame time (ms)",
        &[Series { name: "quality settings (full polygons at FLIP 0)".into(), points, markers: true }],
        (900, 600),
    )?;
    let goal = settings
        .iter()
        .filter(|s| s.quality.is_some() && s.speedup_vs_full >= 5.0 && s.mean_flip <= 0.1)
        .map(|s| s.quality)
        .next();
    let report = serde_json::json!({
        "adapter": gpu.describe(),
        "plants": a.plants,
        "width": a.width,
        "height": a.height,
        "timing": "wall time of cull + LOD + render + submit + device wait, median",
        "aa": a.aa,
        "settings": settings,
        "popping": {
            "frames": a.path_frames,
            "reference_change_mean": ref_change.iter().sum::<f64>() / ref_change.len().max(1) as f64,
            "lod_change_mean": lod_change.iter().sum::<f64>() / lod_change.len().max(1) as f64,
            "extra_change_mean": popping_mean,
            "extra_change_max": popping_max,
            "unit": "mean absolute difference of consecutive frames, 8-bit levels",
        },
        "goal_5x_at_flip_0.1": goal,
    });
    write_bytes(serde_json::to_string_pretty(&report)?.as_bytes(), &a.json)?;
    eprintln!(
        "popping: LOD adds {popping_mean:.3} levels per frame on average (max {popping_max:.3}); goal setting: {goal:?}"
    );
    Ok(())
}
