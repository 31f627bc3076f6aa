//! `sylva bench shadows`: the sun's shadows along the default walk against a truth, for one
//! map (`single`: to 120 m, as one map fitted to the view, drawn every frame and cached),
//! 2, 3 and 4 cascades drawn every frame (`csm2`…`csm4`) and the renderer's default (its
//! cascades, cached). The truth is
//! four cascades of `--truth-size`² (8192² by default) drawn every frame: texels a quarter
//! of the default's and under 4 mm at the walker's feet, finer everywhere within 120 m than
//! one 16384² map over that range. Every config draws the same frames with the same LOD,
//! effects and exposure, no anti-aliasing and no grass blades, so that what differs is the
//! shadow term; the error is mean FLIP against the truth over the whole frame, over pixels
//! within 15 m of the eye (`near_flip`) and beyond 120 m (`far_flip`), found from a frame of
//! each pixel's distance ([`DebugView::Distance`]).

use std::path::PathBuf;

use anyhow::Result;
use image::RgbaImage;
use serde::Serialize;
use sylva_lighting::{CascadeConfig, DebugView, FrameSettings, Gpu};
use sylva_scene::LoadedScene;

use super::{BENCH_EXPOSURE, interleaved, write_report};
use crate::report::image_metrics::flip_map;
use crate::report::stats::{mean, median, percentile};
use sylva_frames::{Frames, FramesConfig, draw_frame};

/// Arguments of `sylva bench shadows`.
#[derive(clap::Args, Debug)]
pub struct ShadowsArgs {
    /// The walk and the frame size.
    #[command(flatten)]
    pub walk: super::WalkArgs,
    /// Texels a side of each of the truth's four cascades.
    #[arg(long, default_value_t = 8192)]
    pub truth_size: u32,
    /// Report file.
    #[arg(long, default_value = "bench_shadows.json")]
    pub json: PathBuf,
    /// Configs to measure, comma-separated (default: all of them); the truth is always drawn.
    #[arg(long, value_delimiter = ',', value_parser = CONFIGS)]
    pub configs: Vec<String>,
}

/// The configs `bench shadows` can measure besides the truth.
const CONFIGS: [&str; 6] = ["single", "single cached", "csm2", "csm3", "csm4", "default"];

#[derive(Serialize)]
struct Row {
    config: String,
    cascades: u32,
    cached: bool,
    median_ms: f64,
    p95_ms: f64,
    mean_flip: f64,
    near_flip: f64,
    far_flip: f64,
    cascades_drawn_per_frame: f64,
    frame_ms: Vec<f64>,
}

/// Pixels within this distance of the eye count as near (metres).
const NEAR_M: u8 = 15;
/// Pixels beyond this distance count as far (metres).
const FAR_M: u8 = 120;

/// Runs `sylva bench shadows`.
pub fn shadows(a: &ShadowsArgs) -> Result<()> {
    a.walk.check()?;
    let loaded = LoadedScene::builtin(a.walk.plants)?;
    let gpu = Gpu::headless()?;
    let default = CascadeConfig::default();
    // (name, cascades, cached, map size); the truth first.
    let configs: Vec<(&str, CascadeConfig, bool, u32)> = vec![
        ("truth", default, false, a.truth_size),
        ("single", CascadeConfig::single(120.0), false, 2048),
        ("single cached", CascadeConfig::single(120.0), true, 2048),
        ("csm2", CascadeConfig { count: 2, ..default }, false, 2048),
        ("csm3", CascadeConfig { count: 3, ..default }, false, 2048),
        ("csm4", CascadeConfig { count: 4, ..default }, false, 2048),
        ("default", default, true, 2048),
    ];
    let configs: Vec<_> = configs
        .into_iter()
        .filter(|(name, ..)| *name == "truth" || a.configs.is_empty() || a.configs.iter().any(|c| c == name))
        .collect();
    let base = FramesConfig::new(a.walk.width, a.walk.height).cell_size(loaded.cell_size).hdr(false).ground(false);
    let mut frames: Vec<Frames> = configs
        .iter()
        .map(|&(_, c, cached, size)| {
            let mut f = base.cascades(c).shadow_cache(cached);
            f.renderer.shadow_size = size;
            Frames::new(&gpu, &loaded.scene, &f)
        })
        .collect::<Result<_>>()?;
    // The distance frame: the default renderer's geometry, each pixel's distance in red.
    let mut distance = Frames::new(&gpu, &loaded.scene, &base)?;
    let to_sun = FrameSettings::sun_direction(loaded.sun.0, loaded.sun.1);
    let settings = |round: usize| {
        let camera = a.walk.camera(&loaded, round.saturating_sub(1));
        FrameSettings { exposure: Some(BENCH_EXPOSURE), ..FrameSettings::daylight(camera, to_sun) }
    };
    let n = configs.len();
    let (mut flips, mut near, mut far) = (vec![Vec::new(); n], vec![Vec::new(); n], vec![Vec::new(); n]);
    let mut drawn = vec![0u32; n];
    let mut truth: Option<RgbaImage> = None;
    let mut mask: Vec<u8> = Vec::new();
    let bar = indicatif::ProgressBar::new((a.walk.frames * n) as u64);
    let step = |frames: &mut Vec<Frames>, round: usize, k: usize| {
        draw_frame(&gpu, &mut frames[k], &loaded.scene, &settings(round))
    };
    let after = |frames: &mut Vec<Frames>, round: usize, k: usize, stats: sylva_lighting::FrameStats| -> Result<()> {
        if round == 0 {
            return Ok(());
        }
        let img = frames[k].renderer().read_frame(&gpu)?;
        if k == 0 {
            let s = FrameSettings { view: DebugView::Distance, ..settings(round) };
            draw_frame(&gpu, &mut distance, &loaded.scene, &s)?;
            // Red is the distance in metres; the sky (green or blue set) is neither near nor far.
            mask = distance
                .renderer()
                .read_frame(&gpu)?
                .pixels()
                .map(|p| {
                    if p.0[1] > 0 || p.0[2] > 0 {
                        0
                    } else if p.0[0] <= NEAR_M {
                        1
                    } else if p.0[0] > FAR_M {
                        2
                    } else {
                        3
                    }
                })
                .collect();
            truth = Some(img);
            for v in [&mut flips[0], &mut near[0], &mut far[0]] {
                v.push(0.0);
            }
        } else if let Some(t) = &truth {
            let map = flip_map(t, &img);
            let part = |want: u8| {
                let v: Vec<f64> = map.iter().zip(&mask).filter(|(_, m)| **m == want).map(|(f, _)| *f as f64).collect();
                if v.is_empty() { 0.0 } else { mean(&v) }
            };
            flips[k].push(map.iter().map(|&f| f as f64).sum::<f64>() / map.len().max(1) as f64);
            near[k].push(part(1));
            far[k].push(part(2));
        }
        drawn[k] += stats.cascades_drawn;
        bar.inc(1);
        Ok(())
    };
    let times = interleaved(&gpu, &mut frames, n, (1, a.walk.frames), step, after)?;
    bar.finish_and_clear();
    let rows: Vec<Row> = configs
        .iter()
        .enumerate()
        .map(|(k, (name, c, cached, _))| Row {
            config: name.to_string(),
            cascades: c.count,
            cached: *cached,
            median_ms: median(&times[k]),
            p95_ms: percentile(&times[k], 95.0),
            mean_flip: mean(&flips[k]),
            near_flip: mean(&near[k]),
            far_flip: mean(&far[k]),
            cascades_drawn_per_frame: drawn[k] as f64 / a.walk.frames as f64,
            frame_ms: times[k].clone(),
        })
        .collect();
    for r in &rows {
        crate::outln!(
            "{:<8} median {:>7.1} ms, p95 {:>7.1}; FLIP mean {:.4}, near {:.4}, far {:.4}; {:.2} cascades drawn a frame",
            r.config,
            r.median_ms,
            r.p95_ms,
            r.mean_flip,
            r.near_flip,
            r.far_flip,
            r.cascades_drawn_per_frame
        )?;
    }
    let extra = serde_json::json!({
        "plants": a.walk.plants,
        "width": a.walk.width,
        "height": a.walk.height,
        "frames": a.walk.frames,
        "truth": format!("4 cascades of {}² drawn every frame", a.truth_size),
        "near_m": NEAR_M,
        "far_m": FAR_M,
        "timing": "draw_frame to device idle; configs interleaved frame by frame; one warm-up frame each; 8-bit path, no AA, no grass blades",
    });
    write_report(&a.json, &gpu.describe(), &rows, extra)
}
