//! `sylva bench ground`: what ground vegetation costs and how close its bands come to every
//! blade drawn as a polygon. Views along the default walk are drawn bare (no ground cover),
//! with the default bands, and with every blade in range a polygon, interleaved frame by
//! frame; each is compared with a truth (every blade a polygon, supersampled), and the walk
//! is stepped in small steps to measure popping.

use std::path::PathBuf;

use anyhow::Result;
use image::RgbaImage;
use serde::Serialize;
use sylva_lighting::Gpu;
use sylva_population::ground::GroundSettings;
use sylva_population::{Camera, CameraPath, DEFAULT_FOV_DEG};
use sylva_scene::Scene;

use super::{BENCH_SUN, fixed_exposure, interleaved, write_report};
use crate::output::write_png;
use crate::report::image_metrics::{box_down, flip_mean, mean_abs, side_by_side};
use crate::report::plot::{Series, plot};
use crate::report::stats::{mean, median};
use sylva_frames::{Frames, FramesConfig, draw_frame, render_frame};

/// Arguments of `sylva bench ground`.
#[derive(clap::Args, Debug)]
pub struct GroundArgs {
    /// Plants in the default scene.
    #[arg(long, default_value_t = 4_000)]
    pub plants: usize,
    /// Frame width.
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Frame height.
    #[arg(long, default_value_t = 360)]
    pub height: u32,
    /// Views along the default walk (evenly spaced).
    #[arg(long, default_value_t = 6)]
    pub views: usize,
    /// Timed frames per view and configuration (after one warm-up frame).
    #[arg(long, default_value_t = 3)]
    pub frames: usize,
    /// Frames of the popping walk (steps of about 25 cm).
    #[arg(long, default_value_t = 16)]
    pub path_frames: usize,
    /// Supersampling of the truth a side (0: no truth).
    #[arg(long, default_value_t = 4)]
    pub truth_supersample: u32,
    /// Report file; the plot and images go beside it.
    #[arg(long, default_value = "bench_ground.json")]
    pub json: PathBuf,
    /// Also write every frame measured as PNGs here.
    #[arg(long)]
    pub images: Option<PathBuf>,
}

/// The configurations, in the order measured.
const CONFIGS: [&str; 3] = ["bare", "ground", "ground_polygons"];

fn config_of(name: &str, width: u32, height: u32) -> FramesConfig {
    // Shadows cached as in `fly`: a view's timed frames reuse the cascades its warm-up frame
    // drew, so that the rows differ by the ground alone.
    let base = FramesConfig::new(width, height)
        .antialias(crate::cli::Aa::None.samples(), crate::cli::Aa::None.temporal())
        .shadow_cache(true);
    match name {
        "bare" => base.ground(false),
        "ground_polygons" => base.ground_settings(GroundSettings::default().all_polygons()),
        _ => base,
    }
}

#[derive(Serialize)]
struct Row {
    config: String,
    /// Median of every timed frame of every view, ms.
    median_ms: f64,
    /// Mean over the views of FLIP against the truth (NaN without one).
    mean_flip: f64,
    /// Median blades drawn per frame (polygons + lines).
    ground_blades: u64,
    /// Median blades drawn as polygons.
    blade_polygons: u64,
    /// Median blades drawn as lines.
    blade_lines: u64,
    /// Median of the ground pass's GPU time, ms (0 without timestamps or blades).
    ground_pass_ms: f64,
    /// This configuration's median over `bare`'s.
    vs_bare: f64,
    /// Popping along the walk: mean absolute difference of consecutive frames beyond bare's,
    /// 8-bit levels.
    popping_extra: f64,
}

/// Runs `sylva bench ground`.
pub fn ground(a: &GroundArgs) -> Result<()> {
    let scene = Scene::default_scene(a.plants, 1)?;
    let gpu = Gpu::headless()?;
    let aspect = a.width as f32 / a.height as f32;
    let sun = bench_sun();
    let path = CameraPath::default_walk(&scene.terrain);
    let n = a.views.max(1);
    let cameras: Vec<(String, Camera)> = (0..n)
        .map(|i| {
            let t = i as f32 / n as f32;
            (format!("walk{:.2}", t), path.camera(&scene.terrain, t, DEFAULT_FOV_DEG, aspect))
        })
        .collect();
    eprintln!("adapter {}; {} plants; {} views", gpu.describe(), a.plants, cameras.len());
    let dir = a.json.with_extension("");
    let save = |kind: &str, view: &str, img: &RgbaImage| -> Result<()> {
        match &a.images {
            Some(d) => write_png(img, &d.join(format!("{kind}_{view}.png"))),
            None => Ok(()),
        }
    };

    let truths = match a.truth_supersample {
        0 => Vec::new(),
        k => truth(&gpu, &scene, &cameras, (a.width, a.height, k))?,
    };
    for ((name, _), t) in cameras.iter().zip(&truths) {
        save("truth", name, t)?;
    }

    let mut all: Vec<Frames> =
        CONFIGS.iter().map(|c| Frames::new(&gpu, &scene, &config_of(c, a.width, a.height))).collect::<Result<_>>()?;
    let mut flips = vec![Vec::new(); CONFIGS.len()];
    let mut blades = vec![Vec::new(); CONFIGS.len()];
    let mut ground_ms = vec![Vec::new(); CONFIGS.len()];
    let mut times = vec![Vec::new(); CONFIGS.len()];
    for (v, (name, cam)) in cameras.iter().enumerate() {
        let s = fixed_exposure(*cam, sun);
        let rounds = a.frames.max(1);
        let t = interleaved(
            &gpu,
            &mut all,
            CONFIGS.len(),
            (1, rounds),
            |all, _, k| draw_frame(&gpu, &mut all[k], &scene, &s),
            |all, round, k, _| {
                let f = &all[k];
                let (p, l) = f.renderer().ground_blades(&gpu)?;
                let pass = f.renderer().pass_times(&gpu)?.map_or(0.0, |p| p.ground_ms);
                if round >= 1 {
                    blades[k].push((p, l));
                    ground_ms[k].push(pass);
                }
                if round == rounds {
                    let img = f.renderer().read_frame(&gpu)?;
                    save(CONFIGS[k], name, &img)?;
                    if let Some(t) = truths.get(v) {
                        flips[k].push(flip_mean(t, &img));
                        if k == 1 && v == 0 {
                            write_png(&side_by_side(t, &img), &dir.join("side_by_side_truth_ground.png"))?;
                        }
                    }
                }
                Ok(())
            },
        )?;
        for (k, t) in t.into_iter().enumerate() {
            eprintln!("{name} {}: {:.0} ms", CONFIGS[k], median(&t));
            times[k].extend(t);
        }
    }

    // Popping: frame-to-frame change along the walk in small steps, beyond bare's.
    let change = |frames: &mut Frames| -> Result<Vec<f64>> {
        let mut prev: Option<RgbaImage> = None;
        let mut out = Vec::new();
        for i in 0..a.path_frames {
            let cam = path.camera(&scene.terrain, 0.1 + i as f32 * 0.0003, DEFAULT_FOV_DEG, aspect);
            let (img, _) = render_frame(&gpu, frames, &scene, &fixed_exposure(cam, sun))?;
            if let Some(p) = &prev {
                out.push(mean_abs(p, &img));
            }
            prev = Some(img);
        }
        Ok(out)
    };
    let bare_change = change(&mut all[0])?;
    let ground_change = change(&mut all[1])?;
    let polygon_change = change(&mut all[2])?;
    let extra = |c: &[f64]| mean(&c.iter().zip(&bare_change).map(|(g, b)| g - b).collect::<Vec<_>>());

    let bare_ms = median(&times[0]);
    let rows: Vec<Row> = (0..CONFIGS.len())
        .map(|k| {
            let mut total: Vec<u64> = blades[k].iter().map(|(p, l)| p + l).collect();
            let mut p: Vec<u64> = blades[k].iter().map(|b| b.0).collect();
            let mut l: Vec<u64> = blades[k].iter().map(|b| b.1).collect();
            let med = |v: &mut Vec<u64>| {
                v.sort_unstable();
                v.get(v.len() / 2).copied().unwrap_or(0)
            };
            Row {
                config: CONFIGS[k].into(),
                median_ms: median(&times[k]),
                mean_flip: if flips[k].is_empty() { f64::NAN } else { mean(&flips[k]) },
                ground_blades: med(&mut total),
                blade_polygons: med(&mut p),
                blade_lines: med(&mut l),
                ground_pass_ms: median(&ground_ms[k]),
                vs_bare: median(&times[k]) / bare_ms,
                popping_extra: [0.0, extra(&ground_change), extra(&polygon_change)][k],
            }
        })
        .collect();
    for r in &rows {
        eprintln!(
            "{}: {:.0} ms ({:.2}× bare), FLIP {:.4}, {} blades ({} polygons, {} lines), ground pass {:.0} ms, popping +{:.3}",
            r.config,
            r.median_ms,
            r.vs_bare,
            r.mean_flip,
            r.ground_blades,
            r.blade_polygons,
            r.blade_lines,
            r.ground_pass_ms,
            r.popping_extra
        );
    }
    let speedup = rows[2].median_ms / rows[1].median_ms;
    eprintln!("ground is {speedup:.1}× faster than ground_polygons");
    let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.mean_flip, r.median_ms)).collect();
    plot(
        &dir.join("time_vs_error.png"),
        &format!("Ground vegetation: frame time against error ({} plants, {}×{})", a.plants, a.width, a.height),
        "mean FLIP against the truth (every blade a polygon, supersampled)",
        "frame time (ms)",
        &[Series { name: "bare, ground, ground_polygons".into(), points, markers: true }],
        (900, 600),
    )?;
    let extra = serde_json::json!({
        "plants": a.plants,
        "width": a.width,
        "height": a.height,
        "views": cameras.iter().map(|c| &c.0).collect::<Vec<_>>(),
        "timing": "wall time of cull + LOD + ground selection + render + submit + device wait, median",
        "aa": "none",
        "truth": format!("ground_polygons at {0}×{0} samples a pixel, box filtered", a.truth_supersample),
        "ground_vs_bare": rows[1].vs_bare,
        "ground_speedup_vs_polygons": speedup,
        "popping": {
            "frames": a.path_frames,
            "bare_change_mean": mean(&bare_change),
            "ground_change_mean": mean(&ground_change),
            "polygons_change_mean": mean(&polygon_change),
            "unit": "mean absolute difference of consecutive frames, 8-bit levels",
        },
    });
    write_report(&a.json, &gpu.describe(), &rows, extra)
}

/// The benches' sun.
fn bench_sun() -> glam::Vec3 {
    sylva_lighting::FrameSettings::sun_direction(BENCH_SUN.0, BENCH_SUN.1)
}

/// Each camera's truth: every blade a polygon at `k`² samples a pixel, box filtered; the
/// plants at the level of detail the measured frames choose (their size in pixels is that of
/// the frame, not of the supersampled target), so only the ground differs.
fn truth(gpu: &Gpu, scene: &Scene, cameras: &[(String, Camera)], (w, h, k): (u32, u32, u32)) -> Result<Vec<RgbaImage>> {
    let config = FramesConfig::new(w * k, h * k)
        .antialias(crate::cli::Aa::None.samples(), crate::cli::Aa::None.temporal())
        .ground_settings(GroundSettings::default().all_polygons());
    let mut frames = Frames::new(gpu, scene, &config)?;
    frames.set_viewport_height(h);
    let sun = bench_sun();
    let mut out = Vec::new();
    for (name, cam) in cameras {
        let t = std::time::Instant::now();
        let (img, _) = render_frame(gpu, &mut frames, scene, &fixed_exposure(*cam, sun))?;
        eprintln!("truth {name}: {}×{} in {:.1} s", w * k, h * k, t.elapsed().as_secs_f64());
        out.push(box_down(&img, k));
    }
    Ok(out)
}
