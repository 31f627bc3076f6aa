//! `sylva bench lod`: speed against error. Fixed views of the default walk are rendered with
//! full polygons (the reference) and with the level of detail at a range of qualities; per
//! quality we report what was drawn, the frame time and the image error (mean FLIP, RMSE),
//! plus a plot, a side-by-side image and the popping along the camera path.

use std::path::PathBuf;

use anyhow::Result;
use glam::Vec3;
use image::RgbaImage;
use serde::Serialize;
use sylva_lighting::model::Effects;
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::{Camera, CameraPath, DEFAULT_FOV_DEG, DEFAULT_NEAR, EYE_HEIGHT, LodSettings, WALKER_FAR};
use sylva_scene::Scene;

use super::{BENCH_EXPOSURE, BENCH_SUN, Measured, measure_settled, truth_frames, write_report};
use crate::output::write_png;
use crate::report::image_metrics::{flip_mean, mean_abs, rmse, side_by_side};
use crate::report::plot::{Series, plot};
use crate::report::stats::{mean, median};
use sylva_frames::{Frames, FramesConfig, draw_frame, render_frame};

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
    #[arg(long, value_enum, default_value_t = crate::cli::Aa::Taa)]
    pub aa: crate::cli::Aa,
    /// Effects of every frame (as `render --effects`): leaving one out shows its share of
    /// the LOD error.
    #[arg(long, default_value = "all")]
    pub effects: String,
    /// Also write every frame measured (truth, full polygons, each quality) as PNGs here.
    #[arg(long)]
    pub images: Option<PathBuf>,
    /// Ground vegetation in the frames (`off`, the default: this bench measures the plants;
    /// `bench ground` measures the grass).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::Off)]
    pub ground: crate::cli::Switch,
    /// Leave out plants hidden behind others and the parts of crowns outside the frame or hidden
    /// (`auto`: off, the default scene is resident).
    #[arg(long, value_enum, default_value_t = crate::cli::Occlusion::Auto)]
    pub occlusion: crate::cli::Occlusion,
}

#[derive(Serialize, Clone)]
struct Measurement {
    view: String,
    /// The timed frames of this view, ms.
    frames_ms: Vec<f64>,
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
    /// `polygons` (the reference) or `q<quality>`.
    config: String,
    quality: Option<f32>,
    /// Median of every timed frame of every view.
    median_ms: f64,
    /// Mean over the views of each view's median.
    mean_frame_ms: f64,
    speedup_vs_full: f64,
    mean_flip: f64,
    mean_rmse: f64,
    mean_flip_truth: f64,
    views: Vec<Measurement>,
}

/// Far plane of the overview from 30 m up (it sees the whole 10,000-plant square).
const OVERVIEW_FAR: f32 = 900.0;

/// The views: near and middle of the walk, a far overview, and a dense stand.
pub(crate) fn views(scene: &Scene, aspect: f32) -> Vec<(String, Camera)> {
    let path = CameraPath::default_walk(&scene.terrain);
    let mut out = vec![
        ("near".to_string(), path.camera(&scene.terrain, 0.0, DEFAULT_FOV_DEG, aspect)),
        ("middle".to_string(), path.camera(&scene.terrain, 0.37, DEFAULT_FOV_DEG, aspect)),
    ];
    let c = scene.terrain.center;
    let half = scene.terrain.size * 0.5;
    let eye = scene.eye_at(c.x, c.y + half - 5.0, 30.0);
    out.push((
        "far".into(),
        Camera {
            eye,
            target: scene.eye_at(c.x, c.y, 0.0),
            fov_y_deg: DEFAULT_FOV_DEG,
            aspect,
            near: DEFAULT_NEAR,
            far: OVERVIEW_FAR,
        },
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
    let eye = scene.eye_at(target.x, target.z + 25.0, EYE_HEIGHT);
    let camera = Camera { eye, target, fov_y_deg: DEFAULT_FOV_DEG, aspect, near: DEFAULT_NEAR, far: WALKER_FAR };
    out.push(("dense".into(), camera));
    out
}

/// A view's settings at the benches' fixed exposure.
fn lit(camera: Camera, sun: Vec3, effects: Effects) -> FrameSettings {
    FrameSettings { exposure: Some(BENCH_EXPOSURE), effects, ..FrameSettings::daylight(camera, sun) }
}

impl Measurement {
    fn of(view: &str, m: &Measured, against: Option<&RgbaImage>, truth: Option<&RgbaImage>) -> Measurement {
        Measurement {
            view: view.to_string(),
            frames_ms: m.times_ms.clone(),
            triangles: m.stats.triangles,
            points: m.stats.points,
            lines: m.stats.lines,
            draw_calls: m.stats.draw_calls,
            frame_ms: m.median_ms(),
            flip_mean: against.map_or(0.0, |r| flip_mean(r, &m.image)),
            rmse: against.map_or(0.0, |r| rmse(r, &m.image)),
            flip_truth: truth.map_or(f64::NAN, |t| flip_mean(t, &m.image)),
        }
    }
}

/// A quality setting's row from its views.
fn setting(quality: Option<f32>, views: Vec<Measurement>, full_ms: Option<f64>) -> Setting {
    let all: Vec<f64> = views.iter().flat_map(|m| m.frames_ms.iter().copied()).collect();
    let per_view = |f: fn(&Measurement) -> f64| mean(&views.iter().map(f).collect::<Vec<_>>());
    let mean_frame_ms = per_view(|m| m.frame_ms);
    Setting {
        config: quality.map_or("polygons".into(), |q| format!("q{q}")),
        quality,
        median_ms: median(&all),
        mean_frame_ms,
        speedup_vs_full: full_ms.map_or(1.0, |f| f / mean_frame_ms),
        mean_flip: per_view(|m| m.flip_mean),
        mean_rmse: per_view(|m| m.rmse),
        mean_flip_truth: per_view(|m| m.flip_truth),
        views,
    }
}

/// Runs `sylva bench lod`.
pub fn lod(a: &LodArgs) -> Result<()> {
    let effects = Effects::parse(&a.effects).map_err(|e| anyhow::anyhow!("--effects: {e}"))?;
    let mut scene = Scene::default_scene(a.plants, 1)?;
    if !a.ground.on() {
        scene.ground_cover = None;
    }
    let gpu = Gpu::headless()?;
    let aspect = a.width as f32 / a.height as f32;
    let sun = FrameSettings::sun_direction(BENCH_SUN.0, BENCH_SUN.1);
    let base = LodSettings {
        viewport_height: a.height as f32,
        occlusion: a.occlusion.resolve(false),
        caster_occlusion: a.occlusion.casters(),
        ..Default::default()
    };
    let config = FramesConfig::new(a.width, a.height)
        .lod(LodSettings { enabled: false, ..base })
        .antialias(a.aa.samples(), a.aa.temporal());
    let mut frames = Frames::new(&gpu, &scene, &config)?;
    let dir = a.json.with_extension("");
    let views = views(&scene, aspect);
    eprintln!("adapter {}; {} plants; {} views", gpu.describe(), a.plants, views.len());

    let truths = match a.truth_supersample {
        0 => Vec::new(),
        k => truth_frames(&gpu, &scene, &views, (a.width, a.height, k), |c| lit(*c, sun, effects))?,
    };
    let save = |kind: &str, view: &str, img: &RgbaImage| -> Result<()> {
        match &a.images {
            Some(d) => write_png(img, &d.join(format!("{kind}_{view}.png"))),
            None => Ok(()),
        }
    };
    for ((name, _), t) in views.iter().zip(&truths) {
        save("truth", name, t)?;
    }
    let mut refs = Vec::new();
    let mut full = Vec::new();
    for (k, (name, cam)) in views.iter().enumerate() {
        let m = measure_settled(&gpu, &mut frames, &scene, &lit(*cam, sun, effects), a.frames)?;
        eprintln!("reference {name}: {:.0} ms, {} triangles", m.median_ms(), m.stats.triangles);
        save("polygons", name, &m.image)?;
        full.push(Measurement::of(name, &m, None, truths.get(k)));
        refs.push(m.image);
    }
    let mut settings = vec![setting(None, full, None)];
    let full_ms = settings[0].mean_frame_ms;
    eprintln!("full polygons against the truth (the aliasing floor): FLIP {:.4}", settings[0].mean_flip_truth);
    for &q in &a.qualities {
        frames.set_lod_settings(LodSettings { quality: q, enabled: true, ..base });
        let mut ms = Vec::new();
        for (k, ((name, cam), r)) in views.iter().zip(&refs).enumerate() {
            let m = measure_settled(&gpu, &mut frames, &scene, &lit(*cam, sun, effects), a.frames)?;
            save(&format!("q{q}"), name, &m.image)?;
            if q == 1.0 && name == "middle" {
                write_png(&side_by_side(r, &m.image), &dir.join("side_by_side_middle.png"))?;
            }
            ms.push(Measurement::of(name, &m, Some(r), truths.get(k)));
        }
        let s = setting(Some(q), ms, Some(full_ms));
        eprintln!(
            "quality {q}: {:.0} ms (×{:.1}), FLIP {:.4}, RMSE {:.4}, FLIP against the truth {:.4}",
            s.mean_frame_ms, s.speedup_vs_full, s.mean_flip, s.mean_rmse, s.mean_flip_truth
        );
        settings.push(s);
    }

    // Popping: frame-to-frame change along the path beyond what the reference shows.
    let path = CameraPath::default_walk(&scene.terrain);
    let mut change = |lod: Option<f32>| -> Result<Vec<f64>> {
        frames.set_lod_settings(match lod {
            Some(q) => LodSettings { quality: q, enabled: true, ..base },
            None => LodSettings { enabled: false, ..base },
        });
        let mut prev: Option<RgbaImage> = None;
        let mut out = Vec::new();
        let first = path.camera(&scene.terrain, 0.1, DEFAULT_FOV_DEG, aspect);
        // The TAA history starts afresh at the path; the LOD's hysteresis carries on from the
        // setting just measured, as it would in a viewer whose quality was just changed.
        frames.renderer_mut().reset_history();
        for _ in 1..a.aa.still_frames() {
            draw_frame(&gpu, &mut frames, &scene, &lit(first, sun, effects))?;
        }
        for i in 0..a.path_frames {
            // Small steps (about 25 cm): LOD changes, not motion, should dominate the difference.
            let cam = path.camera(&scene.terrain, 0.1 + i as f32 * 0.0003, DEFAULT_FOV_DEG, aspect);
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
    let extra_change: Vec<f64> = lod_change.iter().zip(&ref_change).map(|(l, r)| l - r).collect();
    let popping_mean = mean(&extra_change);
    let popping_max = crate::report::stats::max(&extra_change);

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
    let extra = serde_json::json!({
        "plants": a.plants,
        "width": a.width,
        "height": a.height,
        "timing": "wall time of cull + LOD + render + submit + device wait, median",
        "aa": a.aa,
        "occlusion": a.occlusion.resolve(false),
        "settings": &settings,
        "popping": {
            "frames": a.path_frames,
            "reference_change_mean": mean(&ref_change),
            "lod_change_mean": mean(&lod_change),
            "extra_change_mean": popping_mean,
            "extra_change_max": popping_max,
            "unit": "mean absolute difference of consecutive frames, 8-bit levels",
        },
        "goal_5x_at_flip_0.1": goal,
    });
    write_report(&a.json, &gpu.describe(), &settings, extra)?;
    eprintln!(
        "popping: LOD adds {popping_mean:.3} levels per frame on average (max {popping_max:.3}); goal setting: {goal:?}"
    );
    Ok(())
}
