//! `sylva bench frame`: where a fly-through frame's time goes, and what each speed-up buys.
//! Along the default walk, the baseline ([`FramePath::NO_SPEEDUPS`]: shadow map every frame,
//! no depth pre-pass, quads of 6 vertices, per-fragment point shading) and each speed-up
//! alone and all together render the same frames, interleaved frame by frame so that the
//! machine's drift hits all alike; each config's frames are compared with the baseline's
//! (mean FLIP).

use std::path::PathBuf;

use anyhow::Result;
use image::RgbaImage;
use serde::Serialize;
use sylva_lighting::{FrameSettings, Gpu};
use sylva_scene::LoadedScene;

use super::{interleaved, write_report};
use crate::output::write_png;
use crate::report::image_metrics::flip_mean;
use crate::report::plot::{Series, plot};
use crate::report::stats::{max, mean, median, percentile};
use sylva_frames::{Frames, FramesConfig, draw_frame};

/// Arguments of `sylva bench frame`.
#[derive(clap::Args, Debug)]
pub struct FrameArgs {
    /// The walk and the frame size.
    #[command(flatten)]
    pub walk: super::WalkArgs,
    /// Report file; the plot goes beside it.
    #[arg(long, default_value = "bench_frame.json")]
    pub json: PathBuf,
    /// Anti-aliasing of every row (see `bench aa` for the methods compared).
    #[arg(long, value_enum, default_value_t = crate::cli::Aa::None)]
    pub aa: crate::cli::Aa,
    /// Ground vegetation in every row (see `bench ground` for its own cost).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub ground: crate::cli::Switch,
}

/// One configuration of the frame's speed-ups.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FramePath {
    /// Shadow map cached and redrawn only when needed.
    pub shadow_cache: bool,
    /// Depth pre-pass of the view's polygons.
    pub depth_prepass: bool,
    /// LOD quads of 4 indexed vertices instead of 6.
    pub indexed_quads: bool,
    /// LOD points shaded once per point in the vertex stage.
    pub points_shaded_once: bool,
}

impl FramePath {
    /// No speed-up: the shadow map drawn every frame, no depth pre-pass, quads of 6
    /// vertices, points shaded per fragment (the baseline every row is compared with).
    pub const NO_SPEEDUPS: FramePath =
        FramePath { shadow_cache: false, depth_prepass: false, indexed_quads: false, points_shaded_once: false };
    /// Every speed-up that pays on this kind of machine (the depth pre-pass and points
    /// shaded once do not: see docs/PERFORMANCE.md).
    pub const ALL: FramePath =
        FramePath { shadow_cache: true, depth_prepass: false, indexed_quads: true, points_shaded_once: false };
}

#[derive(Serialize)]
struct Row {
    config: String,
    median_ms: f64,
    p95_ms: f64,
    max_ms: f64,
    speedup: f64,
    mean_flip: f64,
    max_flip: f64,
    shadow_redraws: usize,
    frame_ms: Vec<f64>,
    frame_flip: Vec<f64>,
}

/// Runs `sylva bench frame`.
pub fn frame(a: &FrameArgs) -> Result<()> {
    a.walk.check()?;
    let loaded = LoadedScene::builtin(a.walk.plants)?;
    let gpu = Gpu::headless()?;
    let base = FramePath::NO_SPEEDUPS;
    let configs: Vec<(&str, FramePath)> = vec![
        ("baseline", base),
        ("shadow cache", FramePath { shadow_cache: true, ..base }),
        ("depth pre-pass", FramePath { depth_prepass: true, ..base }),
        ("indexed quads", FramePath { indexed_quads: true, ..base }),
        ("points shaded once", FramePath { points_shaded_once: true, ..base }),
        ("all", FramePath::ALL),
    ];
    let mut frames: Vec<Frames> = configs
        .iter()
        .map(|(_, p)| {
            let c = FramesConfig::new(a.walk.width, a.walk.height)
                .cell_size(loaded.cell_size)
                .shadow_cache(p.shadow_cache)
                .depth_prepass(p.depth_prepass)
                .indexed_quads(p.indexed_quads)
                .points_shaded_once(p.points_shaded_once)
                .antialias(a.aa.samples(), a.aa.temporal())
                .ground(a.ground.on());
            Frames::new(&gpu, &loaded.scene, &c)
        })
        .collect::<Result<_>>()?;
    let to_sun = FrameSettings::sun_direction(loaded.sun.0, loaded.sun.1);
    let mut flips = vec![Vec::new(); configs.len()];
    let mut redraws = vec![0usize; configs.len()];
    let camera = |i: usize| a.walk.camera(&loaded, i);
    let stem = a.json.file_stem().map_or("bench_frame".into(), |s| s.to_string_lossy().into_owned());
    let bar = indicatif::ProgressBar::new((a.walk.frames * configs.len()) as u64);
    let mut base_image: Option<RgbaImage> = None;
    // Round 0 is one untimed warm-up frame per config (pipelines, first uploads) at the
    // walk's start; round i + 1 is frame i of the walk.
    let settings = |round: usize| FrameSettings::daylight(camera(round.saturating_sub(1)), to_sun);
    let step = |frames: &mut Vec<Frames>, round: usize, k: usize| {
        draw_frame(&gpu, &mut frames[k], &loaded.scene, &settings(round))
    };
    let compare = |frames: &mut Vec<Frames>, round: usize, k: usize, stats: sylva_lighting::FrameStats| -> Result<()> {
        if round == 0 {
            return Ok(());
        }
        let i = round - 1;
        redraws[k] += stats.shadow_drawn as usize;
        let img = frames[k].renderer().read_frame(&gpu)?;
        if k == 0 {
            base_image = None;
        }
        flips[k].push(base_image.as_ref().map_or(0.0, |b| flip_mean(b, &img)));
        if i == a.walk.frames / 2 || std::env::var("SYLVA_BENCH_FRAME_DUMP").is_ok_and(|v| v == i.to_string()) {
            let name = format!("{}_{}.png", stem, configs[k].0.replace(' ', "_"));
            write_png(&img, &a.json.with_file_name(name))?;
        }
        base_image.get_or_insert(img);
        bar.inc(1);
        Ok(())
    };
    let times = interleaved(&gpu, &mut frames, configs.len(), (1, a.walk.frames), step, compare)?;
    bar.finish_and_clear();
    let base_ms = median(&times[0]);
    let rows: Vec<Row> = configs
        .iter()
        .enumerate()
        .map(|(k, (name, _))| Row {
            config: name.to_string(),
            median_ms: median(&times[k]),
            p95_ms: percentile(&times[k], 95.0),
            max_ms: max(&times[k]),
            speedup: base_ms / median(&times[k]),
            mean_flip: mean(&flips[k]),
            max_flip: max(&flips[k]),
            shadow_redraws: redraws[k],
            frame_ms: times[k].clone(),
            frame_flip: flips[k].clone(),
        })
        .collect();
    for r in &rows {
        crate::outln!(
            "{:<16} median {:>7.1} ms (×{:.2}), p95 {:>7.1}, max {:>7.1}; mean FLIP {:.4} (max {:.4}); shadow drawn {}×",
            r.config,
            r.median_ms,
            r.speedup,
            r.p95_ms,
            r.max_ms,
            r.mean_flip,
            r.max_flip,
            r.shadow_redraws
        )?;
    }
    let extra = serde_json::json!({
        "plants": a.walk.plants,
        "width": a.walk.width,
        "height": a.walk.height,
        "frames": a.walk.frames,
        "timing": "draw_frame (cull, LOD, casters, upload, encode, submit) to device idle; configs interleaved frame by frame; one warm-up frame each",
    });
    write_report(&a.json, &gpu.describe(), &rows, extra)?;
    let series: Vec<Series> = rows
        .iter()
        .map(|r| Series {
            name: r.config.clone(),
            points: r.frame_ms.iter().enumerate().map(|(i, &v)| (i as f64, v)).collect(),
            markers: false,
        })
        .collect();
    let png = a.json.with_extension("png");
    plot(
        &png,
        &format!("Frame time along the walk ({}×{}, {} plants)", a.walk.width, a.walk.height, a.walk.plants),
        "frame",
        "milliseconds",
        &series,
        (1000, 600),
    )?;
    Ok(())
}
