//! `sylva bench farm`: a walk rendered whole by one `sylva fly`, then as shards run back to
//! back (each its own process, as a farm's tasks are), for each warm-up length: the wall
//! time against the one run's, and every shard frame's FLIP against the one run's frame.
//! This is how `fly --warmup`'s default is chosen.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, ensure};
use serde::Serialize;

use super::write_report;
use crate::farm::shard_ranges;
use crate::report::image_metrics::flip_mean;
use crate::report::stats::{max, mean, median};

/// Arguments of `sylva bench farm`.
#[derive(clap::Args, Debug)]
pub struct FarmArgs {
    /// Frames of the walk.
    #[arg(long, default_value_t = 240)]
    pub frames: usize,
    /// Shards the walk is split into.
    #[arg(long, default_value_t = 4)]
    pub shards: usize,
    /// Warm-up lengths measured (frames before each shard but the first).
    #[arg(long, value_delimiter = ',', default_value = "0,4,8,16")]
    pub warmups: Vec<usize>,
    /// Frame width.
    #[arg(long, default_value_t = 320)]
    pub width: u32,
    /// Frame height.
    #[arg(long, default_value_t = 180)]
    pub height: u32,
    /// More arguments for every `fly` (as one string, split as a shell would).
    #[arg(long, default_value = "", allow_hyphen_values = true)]
    pub fly_args: String,
    /// Folder for the runs' outputs (kept).
    #[arg(long, default_value = "bench_farm")]
    pub out: PathBuf,
    /// Report file.
    #[arg(long, default_value = "bench_farm.json")]
    pub json: PathBuf,
}

/// One row: the one run, or the shards at one warm-up length.
#[derive(Serialize)]
struct Row {
    config: &'static str,
    warmup: usize,
    /// Wall time of the run(s), process start to exit, in seconds.
    wall_s: f64,
    /// Wall time against the one run's.
    vs_one_run: f64,
    /// Median of the frames' `total_ms` (cull+LOD to device idle) in the runs' reports.
    median_ms: f64,
    /// Mean over frames of each frame's mean FLIP against the one run's frame.
    mean_flip: f64,
    /// The largest frame's mean FLIP.
    max_flip: f64,
    /// Frames identical to the one run's.
    identical_frames: usize,
    /// Frames drawn and discarded by the warm-ups.
    warmup_frames: usize,
}

/// Runs `sylva fly` with `args` into `out`; returns its wall time in seconds.
fn fly(args: &[String], out: &Path) -> Result<f64> {
    let exe = std::env::current_exe().context("finding the sylva binary")?;
    let start = Instant::now();
    let status = Command::new(&exe)
        .arg("fly")
        .args(args)
        .arg("--out")
        .arg(out)
        .stdout(std::process::Stdio::null())
        .status()
        .with_context(|| format!("running {} fly", exe.display()))?;
    ensure!(status.success(), "sylva fly {} --out {} failed: {status}", args.join(" "), out.display());
    Ok(start.elapsed().as_secs_f64())
}

/// The frames' `total_ms` in a fly's report.
fn frame_times(dir: &Path) -> Result<Vec<f64>> {
    let path = dir.join("report.json");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).with_context(|| path.display().to_string())?)
            .with_context(|| path.display().to_string())?;
    Ok(v["frames"].as_array().map_or(Vec::new(), |f| f.iter().filter_map(|r| r["total_ms"].as_f64()).collect()))
}

fn frame_png(dir: &Path, i: usize) -> Result<image::RgbaImage> {
    let p = dir.join("frames").join(format!("{i:04}.png"));
    Ok(image::open(&p).with_context(|| p.display().to_string())?.to_rgba8())
}

/// Runs `sylva bench farm`.
pub fn farm(a: &FarmArgs) -> Result<()> {
    ensure!(a.frames > 0 && a.shards > 0 && a.shards <= a.frames, "--shards must be in 1..=--frames");
    let extra = shlex::split(&a.fly_args).context("--fly-args: unbalanced quotes")?;
    let mut common: Vec<String> =
        ["--frames", &a.frames.to_string(), "--width", &a.width.to_string(), "--height", &a.height.to_string()]
            .iter()
            .map(|s| s.to_string())
            .collect();
    common.extend(extra);
    std::fs::create_dir_all(&a.out).with_context(|| a.out.display().to_string())?;
    let whole = a.out.join("one_run");
    let one_wall = fly(&common, &whole)?;
    let mut rows = vec![Row {
        config: "one_run",
        warmup: 0,
        wall_s: one_wall,
        vs_one_run: 1.0,
        median_ms: median(&frame_times(&whole)?),
        mean_flip: 0.0,
        max_flip: 0.0,
        identical_frames: a.frames,
        warmup_frames: 0,
    }];
    let ranges = shard_ranges(a.frames, a.shards);
    for &w in &a.warmups {
        let dir = a.out.join(format!("shards_warmup_{w}"));
        let (mut wall, mut times, mut flips, mut identical) = (0.0, Vec::new(), Vec::new(), 0);
        for (k, r) in ranges.iter().enumerate() {
            let mut args = common.clone();
            args.extend(["--range".into(), format!("{}..{}", r.start, r.end), "--warmup".into(), w.to_string()]);
            let shard = dir.join(format!("shard_{k}"));
            wall += fly(&args, &shard)?;
            times.extend(frame_times(&shard)?);
            for i in r.clone() {
                let (s, o) = (frame_png(&shard, i)?, frame_png(&whole, i)?);
                identical += usize::from(s == o);
                flips.push(flip_mean(&s, &o));
            }
        }
        let warmup_frames = ranges.iter().map(|r| r.start.min(w)).sum();
        rows.push(Row {
            config: "shards",
            warmup: w,
            wall_s: wall,
            vs_one_run: wall / one_wall,
            median_ms: median(&times),
            mean_flip: mean(&flips),
            max_flip: max(&flips),
            identical_frames: identical,
            warmup_frames,
        });
        let r = rows.last().map(|r| (r.vs_one_run, r.mean_flip, r.max_flip)).unwrap_or_default();
        eprintln!("warm-up {w}: {:.2}× the one run, mean FLIP {:.5}, worst frame {:.5}", r.0, r.1, r.2);
    }
    let adapter = sylva_lighting::Gpu::headless()?.describe();
    let note = serde_json::json!({
        "frames": a.frames,
        "shards": a.shards,
        "width": a.width,
        "height": a.height,
        "note": "Each shard is its own `sylva fly --range A..B --warmup N` process, run back to back; wall_s includes every process's start (scene, models, adapter, pipelines). FLIP is per frame against the one run's frame of the same index.",
    });
    write_report(&a.json, &adapter, &rows, note)?;
    crate::outln!("wrote {}", a.json.display())
}
