//! `sylva bench ground`: what ground vegetation costs and how close it comes to every blade
//! drawn as a polygon, over the whole frame and over the ground region alone. Short walks at
//! a few places of the default walk (a walker's step a frame) are drawn bare, with the
//! default bands and with every blade in range a polygon, without anti-aliasing and with TAA
//! (after `fly`'s warm-up), interleaved frame by frame; every frame is compared with its
//! truth (every blade a polygon, supersampled), whose own render also gives the ground
//! region ([`region`]).

mod region;
mod truth;

use std::path::PathBuf;

use anyhow::Result;
use image::RgbaImage;
use serde::Serialize;
use sylva_lighting::Gpu;
use sylva_population::ground::GroundSettings;
use sylva_population::{Camera, CameraPath, DEFAULT_FOV_DEG};
use sylva_scene::Scene;

use super::{BENCH_SUN, fixed_exposure, interleaved, settle, write_report};
use crate::cli::Aa;
use crate::output::write_png;
use crate::report::image_metrics::{flip_mean, side_by_side};
use crate::report::plot::{Series, plot};
use crate::report::stats::{max, mean, median};
use region::{colour_error, region_change, region_flip, region_mean};
use sylva_frames::{Frames, FramesConfig, draw_frame};
use truth::{Truth, truths};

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
    /// Places along the default walk (evenly spaced), each the start of a short walk.
    #[arg(long, default_value_t = 3)]
    pub places: usize,
    /// Frames of each short walk (each measured, each with its truth).
    #[arg(long, default_value_t = 4)]
    pub steps: usize,
    /// Metres walked between frames (5 cm: 1.4 m/s at 30 frames a second).
    #[arg(long, default_value_t = 0.05)]
    pub step_m: f32,
    /// Supersampling of the truth a side (its samples a pixel are the square).
    #[arg(long, default_value_t = 4)]
    pub truth_supersample: u32,
    /// Report file; the plot and images go beside it.
    #[arg(long, default_value = "bench_ground.json")]
    pub json: PathBuf,
    /// Also write every frame measured as PNGs here.
    #[arg(long)]
    pub images: Option<PathBuf>,
}

/// The rows, in the order measured: (config, anti-aliasing). Every blade a polygon takes
/// seconds a frame on a CPU adapter, so it is drawn without TAA only (a TAA row would add
/// fly's 15 warm-up frames a place).
const ROWS: [(&str, Aa); 5] =
    [("bare", Aa::None), ("ground", Aa::None), ("ground_polygons", Aa::None), ("bare", Aa::Taa), ("ground", Aa::Taa)];

fn config_of(name: &str, aa: Aa, width: u32, height: u32) -> FramesConfig {
    // Shadows cached as in `fly`: a walk's frames reuse the cascades while the sun's view of
    // them holds, so that the rows differ by the ground alone.
    let base = FramesConfig::new(width, height).antialias(aa.samples(), aa.temporal()).shadow_cache(true);
    match name {
        "bare" => base.ground(false),
        "ground_polygons" => base.ground_settings(GroundSettings::default().all_polygons()),
        _ => base,
    }
}

fn aa_name(aa: Aa) -> &'static str {
    if aa.temporal() { "taa" } else { "none" }
}

#[derive(Serialize)]
struct Row {
    config: String,
    aa: String,
    /// Median of every measured frame, ms.
    median_ms: f64,
    /// Mean over the frames of FLIP against the truth, whole frame.
    mean_flip: f64,
    /// Mean over the frames of FLIP over the ground region.
    ground_flip: f64,
    /// Over the frames, the largest relative difference of the ground region's mean linear
    /// RGB from the truth's, worst channel.
    colour_error: f64,
    /// Along the walks, the ground region's mean absolute frame-to-frame change beyond the
    /// truth's own, 8-bit levels.
    shimmer_extra: f64,
    /// Median blades drawn per frame (polygons + lines).
    ground_blades: u64,
    /// Median blades drawn as polygons.
    blade_polygons: u64,
    /// Median blades drawn as lines.
    blade_lines: u64,
    /// Median GPU time of the choosing compute pass, ms (0 without timestamps or blades).
    select_pass_ms: f64,
    /// Median GPU time of the drawing pass, ms.
    draw_pass_ms: f64,
    /// This row's median over the bare row's of the same anti-aliasing.
    vs_bare: f64,
}

/// What one row gathered over the frames.
#[derive(Default)]
struct Gathered {
    times: Vec<f64>,
    flips: Vec<f64>,
    ground_flips: Vec<f64>,
    colour: Vec<f64>,
    shimmer: Vec<f64>,
    blades: Vec<(u64, u64)>,
    select_ms: Vec<f64>,
    draw_ms: Vec<f64>,
}

/// Runs `sylva bench ground`.
pub fn ground(a: &GroundArgs) -> Result<()> {
    let scene = Scene::default_scene(a.plants, 1)?;
    let gpu = Gpu::headless()?;
    let sun = sylva_lighting::FrameSettings::sun_direction(BENCH_SUN.0, BENCH_SUN.1);
    let walks = walks(&scene, a);
    let frames_total = walks.iter().map(Vec::len).sum::<usize>();
    eprintln!("adapter {}; {} plants; {} places × {} frames", gpu.describe(), a.plants, walks.len(), a.steps);
    let save = |kind: &str, view: &str, img: &RgbaImage| -> Result<()> {
        match &a.images {
            Some(d) => write_png(img, &d.join(format!("{kind}_{view}.png"))),
            None => Ok(()),
        }
    };
    let truth = truths(&gpu, &scene, &walks, (a.width, a.height, a.truth_supersample.max(1)), sun)?;
    for (i, t) in truth.iter().enumerate() {
        save("truth", &frame_name(i, a.steps), &t.image)?;
    }
    let truth_cut = truth.iter().any(|t| t.cut);
    // The truth's own shimmer: its change between consecutive frames of a walk, over the
    // pixels that are ground in both.
    let truth_change = walk_changes(&truth.iter().map(|t| &t.image).collect::<Vec<_>>(), &truth, a.steps);

    let mut gathered: Vec<Gathered> = ROWS.iter().map(|_| Gathered::default()).collect();
    for aa in [Aa::None, Aa::Taa] {
        let rows: Vec<usize> = (0..ROWS.len()).filter(|&r| ROWS[r].1 == aa).collect();
        let mut all: Vec<Frames> = rows
            .iter()
            .map(|&r| Frames::new(&gpu, &scene, &config_of(ROWS[r].0, aa, a.width, a.height)))
            .collect::<Result<_>>()?;
        let mut images: Vec<Vec<RgbaImage>> = vec![Vec::with_capacity(frames_total); rows.len()];
        for (p, walk) in walks.iter().enumerate() {
            let first = fixed_exposure(walk[0], sun);
            for f in all.iter_mut() {
                settle(&gpu, f, &scene, &first)?;
            }
            let settings = |round: usize| fixed_exposure(walk[round.saturating_sub(1)], sun);
            let times = interleaved(
                &gpu,
                &mut all,
                rows.len(),
                (1, walk.len()),
                |all, round, k| draw_frame(&gpu, &mut all[k], &scene, &settings(round)),
                |all, round, k, _| {
                    if round == 0 {
                        return Ok(());
                    }
                    let f = &all[k];
                    let g = &mut gathered[rows[k]];
                    g.blades.push(f.renderer().ground_blades(&gpu)?);
                    let pass = f.renderer().pass_times(&gpu)?.unwrap_or_default();
                    g.select_ms.push(pass.ground_select_ms);
                    g.draw_ms.push(pass.ground_ms);
                    let img = f.renderer().read_frame(&gpu)?;
                    let i = p * a.steps + round - 1;
                    let t = &truth[i];
                    g.flips.push(flip_mean(&t.image, &img));
                    g.ground_flips.push(region_flip(&t.image, &img, &t.region));
                    let (tm, im) = (region_mean(&t.image, &t.region), region_mean(&img, &t.region));
                    tracing::debug!("frame {i} {}: ground mean {im:?}, truth {tm:?}", ROWS[rows[k]].0);
                    g.colour.push(colour_error(tm, im));
                    let (config, aa) = ROWS[rows[k]];
                    save(&format!("{config}_{}", aa_name(aa)), &frame_name(i, a.steps), &img)?;
                    if i == 0 && config == "ground" {
                        let name = format!("side_by_side_truth_ground_{}.png", aa_name(aa));
                        write_png(&side_by_side(&t.image, &img), &a.json.with_extension("").join(name))?;
                    }
                    images[k].push(img);
                    Ok(())
                },
            )?;
            for (k, t) in times.into_iter().enumerate() {
                let (config, aa) = ROWS[rows[k]];
                eprintln!("place {p} {config} {}: {:.0} ms", aa_name(aa), median(&t));
                gathered[rows[k]].times.extend(t);
            }
        }
        for (k, imgs) in images.iter().enumerate() {
            let change = walk_changes(&imgs.iter().collect::<Vec<_>>(), &truth, a.steps);
            gathered[rows[k]].shimmer = change.iter().zip(&truth_change).map(|(c, t)| c - t).collect();
        }
    }

    let rows = report_rows(&gathered);
    for r in &rows {
        eprintln!(
            "{} {}: {:.0} ms ({:.2}× bare), FLIP {:.3}, ground FLIP {:.3}, colour {:.1} %, shimmer +{:.2}, {} blades \
             ({} polygons, {} lines), passes {:.0} + {:.0} ms",
            r.config,
            r.aa,
            r.median_ms,
            r.vs_bare,
            r.mean_flip,
            r.ground_flip,
            100.0 * r.colour_error,
            r.shimmer_extra,
            r.ground_blades,
            r.blade_polygons,
            r.blade_lines,
            r.select_pass_ms,
            r.draw_pass_ms
        );
    }
    let dir = a.json.with_extension("");
    let points = |aa: &str| -> Vec<(f64, f64)> {
        rows.iter().filter(|r| r.aa == aa).map(|r| (r.ground_flip, r.median_ms)).collect()
    };
    plot(
        &dir.join("time_vs_error.png"),
        &format!("Ground vegetation: frame time against error ({} plants, {}×{})", a.plants, a.width, a.height),
        "mean FLIP over the ground region against the truth",
        "frame time (ms)",
        &[
            Series { name: "no AA: bare, ground, ground_polygons".into(), points: points("none"), markers: true },
            Series { name: "TAA: bare, ground".into(), points: points("taa"), markers: true },
        ],
        (900, 600),
    )?;
    let extra = serde_json::json!({
        "plants": a.plants,
        "width": a.width,
        "height": a.height,
        "places": walks.len(),
        "steps": a.steps,
        "step_m": a.step_m,
        "timing": "wall time of cull + LOD + ground selection + render + submit + device wait, median",
        "truth": format!(
            "every blade a polygon, {0}×{0} samples a pixel, box filtered; ground region from the same geometry in the surface view",
            a.truth_supersample
        ),
        "truth_cut": truth_cut,
        "ground_share": mean(&truth.iter().map(|t| t.region.share()).collect::<Vec<_>>()),
        "truth_shimmer": mean(&truth_change),
        "taa_warmup_frames": crate::cli::TAA_STILL_FRAMES,
    });
    write_report(&a.json, &gpu.describe(), &rows, extra)
}

/// The frames of each short walk: `places` starts spread over the default walk, `steps`
/// frames each, `step_m` apart.
fn walks(scene: &Scene, a: &GroundArgs) -> Vec<Vec<Camera>> {
    let path = CameraPath::default_walk(&scene.terrain);
    let length: f32 =
        (0..1000).map(|i| path.ground(i as f32 / 1000.0).distance(path.ground((i + 1) as f32 / 1000.0))).sum();
    let dt = a.step_m / length.max(1e-3);
    let aspect = a.width as f32 / a.height as f32;
    let n = a.places.max(1);
    (0..n)
        .map(|p| {
            let t0 = p as f32 / n as f32;
            (0..a.steps.max(1))
                .map(|s| path.camera(&scene.terrain, t0 + s as f32 * dt, DEFAULT_FOV_DEG, aspect))
                .collect()
        })
        .collect()
}

fn frame_name(i: usize, steps: usize) -> String {
    format!("place{}_step{}", i / steps.max(1), i % steps.max(1))
}

/// Along each walk, the change from each frame to the next over the pixels that are ground
/// in both truths.
fn walk_changes(images: &[&RgbaImage], truth: &[Truth], steps: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 1..images.len() {
        if i % steps.max(1) != 0 {
            let region = truth[i - 1].region.and(&truth[i].region);
            out.push(region_change(images[i - 1], images[i], &region));
        }
    }
    out
}

fn report_rows(gathered: &[Gathered]) -> Vec<Row> {
    let med = |v: Vec<u64>| {
        let mut v = v;
        v.sort_unstable();
        v.get(v.len() / 2).copied().unwrap_or(0)
    };
    let bare = |aa: Aa| {
        let r = ROWS.iter().position(|r| r.0 == "bare" && r.1 == aa).unwrap_or(0);
        median(&gathered[r].times)
    };
    ROWS.iter()
        .zip(gathered)
        .map(|(&(config, aa), g)| Row {
            config: config.into(),
            aa: aa_name(aa).into(),
            median_ms: median(&g.times),
            mean_flip: mean(&g.flips),
            ground_flip: mean(&g.ground_flips),
            colour_error: max(&g.colour),
            shimmer_extra: if g.shimmer.is_empty() { f64::NAN } else { mean(&g.shimmer) },
            ground_blades: med(g.blades.iter().map(|(p, l)| p + l).collect()),
            blade_polygons: med(g.blades.iter().map(|b| b.0).collect()),
            blade_lines: med(g.blades.iter().map(|b| b.1).collect()),
            select_pass_ms: median(&g.select_ms),
            draw_pass_ms: median(&g.draw_ms),
            vs_bare: median(&g.times) / bare(aa),
        })
        .collect()
}
