//! `sylva fly`: walk a camera path through a scene, headless, and profile every frame.
//! Writes the frames, a CSV and a JSON report of CPU stage and GPU pass times with summary
//! rows, a plot of stage times along the path, and a Chrome/Perfetto trace of the CPU spans.
//! SIGINT and SIGTERM stop after the current frame; what is kept on faults is described in
//! [`crate::fly::output`].

mod args;
pub mod output;
mod rows;
pub mod sun;
pub mod video;

use std::path::Path;

pub use args::{DEFAULT_WARMUP, FlyArgs, parse_range};
use std::time::Instant;

use anyhow::{Result, bail};
use sylva_lighting::model::Effects;
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::LodSettings;
use tracing_subscriber::layer::SubscriberExt;

use crate::fly::output::{FlyFiles, Interrupted, SharedBuf, Signals};
use crate::fly::rows::{FrameRow, column, csv_header, csv_row, csv_summary, summary};
use crate::output::write_png;
use crate::report::plot::{Series, plot};
use crate::report::stats::percentile_sorted as percentile;
use sylva_frames::{Frames, FramesConfig, draw_frame_timed};
use sylva_scene::LoadedScene;

/// Runs `sylva fly`. Everything that can fail (arguments, scene, models, adapter, frame
/// size) is checked before the output folder is touched.
pub fn fly(a: &FlyArgs) -> Result<()> {
    let effects = Effects::parse(&a.effects).map_err(|e| anyhow::anyhow!("--effects: {e}"))?;
    if a.frames == 0 || a.frames > 1_000_000 {
        bail!("--frames {}: must be in 1..=1000000", a.frames);
    }
    if !(a.quality > 0.0 && a.quality.is_finite()) {
        bail!("--quality {}: must be a positive number", a.quality);
    }
    if let Some(r) = a.range.as_ref().filter(|r| r.end > a.frames) {
        bail!("--range {}..{}: the walk has {} frames (--frames)", r.start, r.end, a.frames);
    }
    if a.warmup > 1_000_000 {
        bail!("--warmup {}: must be at most 1000000", a.warmup);
    }
    if let Some(v) = &a.video {
        crate::fly::video::check(v, a.width, a.height, a.fps)?;
    }
    crate::cli::check_year_flag(a.year, a.scene.is_some())?;
    let mut loaded = LoadedScene::load_at(a.scene.as_deref(), a.plants, a.stream.mode(), a.year)?;
    if let Some(d) = &a.date {
        loaded.sun = crate::cli::sun_of_date(&loaded.place, d, a.scene.is_some())?;
        loaded.day = Some(crate::cli::day_of(d)?);
    }
    let gpu = Gpu::headless()?;
    let lod = LodSettings {
        quality: a.quality,
        viewport_height: a.height as f32,
        occlusion: a.occlusion.resolve(loaded.stream.is_some()),
        caster_occlusion: a.occlusion.casters(),
        ..Default::default()
    };
    let config = FramesConfig::new(a.width, a.height)
        .lod(lod)
        .hdr(a.hdr.on())
        .cell_size(loaded.cell_size)
        .shadows(&loaded.shadows)
        .shadow_cache(a.shadow_cache.on())
        .antialias(a.aa.samples(), a.aa.temporal())
        .ground(a.ground.on());
    let mut frames = Frames::new(&gpu, &loaded.scene, &config)?;
    frames.set_day(loaded.day, &loaded.scene);
    let mut streamer = sylva_frames::stream::start_stream(&loaded, &mut frames, a.scene.as_deref(), a.far.on())?;
    let signals = Signals::install()?;
    let mut files = FlyFiles::create(&a.out, &csv_header(), !a.no_frames)?;
    // The trace goes to memory and is written whole at the end: complete or absent.
    let trace = SharedBuf::default();
    let (chrome, guard) = tracing_chrome::ChromeLayerBuilder::new().writer(trace.clone()).include_args(true).build();
    let subscriber = tracing_subscriber::registry().with(chrome);
    let mut video =
        a.video.as_deref().map(|v| crate::fly::video::Video::start(v, a.width, a.height, a.fps)).transpose()?;
    let walk = Walk { a, gpu: &gpu, effects, signals: &signals };
    let result = tracing::subscriber::with_default(subscriber, || {
        walk.run(&mut loaded, (&mut frames, streamer.as_mut()), &mut files, video.as_mut())
    });
    drop(guard);
    let (rows, interrupted) = result?;
    // The frames rendered (all, or up to an interrupt) make a complete video.
    if let Some(v) = video.take() {
        let n = v.frames();
        let path = v.finish()?;
        eprintln!("wrote {} ({n} frames at {} fps)", path.display(), a.fps);
    }
    files.append_csv(&csv_summary(&rows))?;
    write_report(a, &gpu, &rows, frames.renderer().has_timestamps(), &mut files)?;
    write_plot(a, &rows, frames.renderer().has_timestamps(), &mut files)?;
    files.write("trace.json", &trace.take())?;
    files.finish(interrupted)?;
    print_summary(a, &gpu, &rows)?;
    match interrupted {
        Some(i) => Err(i.into()),
        None => Ok(()),
    }
}

fn aspect_of(a: &FlyArgs) -> f32 {
    a.width as f32 / a.height as f32
}

/// What a walk needs besides the scene, the frames and files.
struct Walk<'a> {
    a: &'a FlyArgs,
    gpu: &'a Gpu,
    effects: Effects,
    signals: &'a Signals,
}

impl Walk<'_> {
    /// Renders the frames; returns their rows and the signal that stopped the walk, if any.
    fn run(
        &self,
        loaded: &mut LoadedScene,
        (frames, mut streamer): (&mut Frames, Option<&mut sylva_frames::stream::Streamer>),
        files: &mut FlyFiles,
        mut video: Option<&mut crate::fly::video::Video>,
    ) -> Result<(Vec<FrameRow>, Option<Interrupted>)> {
        let (a, gpu) = (self.a, self.gpu);
        let walk_sun = crate::fly::sun::WalkSun::new(a, loaded)?;
        if walk_sun.moves() {
            eprintln!(
                "time-lapse: the sun moves every frame, so every frame draws its shadow cascades again (gpu_shadow_ms in the report) and, with the atmosphere, remakes its sky tables (bench sky's \"new sun\" row: about 0.1 s on lavapipe)"
            );
        }
        let wind = a.wind.resolve(loaded.wind)?;
        // A frame's settings: its camera, the sun of its index, the wind at its time.
        let settings = |cam: sylva_population::Camera, i: usize| -> Result<FrameSettings> {
            let (to_sun, colour) = walk_sun.at(i, a.frames)?;
            let mut s = FrameSettings::daylight(cam, to_sun);
            if let Some(c) = colour {
                s.sun_color = c;
            }
            s.effects = self.effects;
            s.atmosphere = crate::cli::atmosphere_of(&loaded.air, a.atmosphere);
            s.wind = wind;
            s.time = i as f32 / a.fps.max(1) as f32;
            Ok(s)
        };
        let far_field = frames.far_field().is_some();
        // With --hold the camera stays at the walk's start while time runs on.
        let camera = |loaded: &LoadedScene, t: f32| {
            let t = if a.hold { 0.0 } else { t };
            let c = loaded.path.camera(&loaded.scene.terrain, t, sylva_population::DEFAULT_FOV_DEG, aspect_of(a));
            sylva_frames::stream::stream_camera(loaded, far_field, c)
        };
        let eye = |c: &sylva_population::Camera| glam::Vec2::new(c.eye.x, c.eye.z);
        let range = a.frame_range();
        // A shard's warm-up: the walk's frames before its range, drawn and discarded. One
        // that reaches the walk's start begins as a whole fly does.
        let first = range.start.saturating_sub(a.warmup);
        let still = if first == 0 { a.aa.still_frames() - 1 } else { 0 };
        // Frame i of the walk gets the jitter a whole fly gives it, after its still frames
        // (which, where drawn, take the cycle's first offsets).
        frames.renderer_mut().set_jitter_index((a.aa.still_frames() - 1 - still + first) as u32);
        if let Some(s) = streamer.as_mut() {
            // The first frame drawn finds every cell within reach planted.
            let c = camera(loaded, first as f32 / a.frames as f32);
            s.fill(frames, &mut loaded.scene.population, eye(&c))?;
        }
        let bar = indicatif::ProgressBar::new((range.end - first) as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} flying [{bar:40}] {pos}/{len} frames, {per_sec}, eta {eta} {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        let mut rows = Vec::new();
        let mut interrupted = None;
        // TAA: the walk's first frame gets a history like every later one (not timed or
        // written).
        for _ in 0..still {
            let s = settings(camera(loaded, 0.0), 0)?;
            draw_frame_timed(gpu, frames, &loaded.scene, &s)?;
        }
        for i in first..range.end {
            if let Some(sig) = self.signals.caught() {
                interrupted = Some(Interrupted { done: rows.len(), requested: range.len(), ..sig });
                break;
            }
            if i < range.start {
                let _span = tracing::info_span!("warm-up frame", i).entered();
                let cam = camera(loaded, i as f32 / a.frames as f32);
                if let Some(st) = streamer.as_mut() {
                    st.update(frames, &mut loaded.scene.population, eye(&cam))?;
                }
                let s = settings(cam, i)?;
                if walk_sun.moves() {
                    frames.renderer().reset_exposure(gpu);
                }
                draw_frame_timed(gpu, frames, &loaded.scene, &s)?;
                gpu.wait()?;
                bar.set_message("warming up");
                bar.inc(1);
                continue;
            }
            let _span = tracing::info_span!("frame", i).entered();
            let cam = camera(loaded, i as f32 / a.frames as f32);
            let s = settings(cam, i)?;
            // A time-lapse's frames lie minutes to hours apart: each is exposed for itself
            // (the smoothed exposure would carry a dark dawn into the bright morning).
            if walk_sun.moves() {
                frames.renderer().reset_exposure(gpu);
            }
            let t0 = Instant::now();
            if let Some(st) = streamer.as_mut() {
                let _s = tracing::info_span!("stream").entered();
                st.update(frames, &mut loaded.scene.population, eye(&cam))?;
            }
            let (stats, st) = draw_frame_timed(gpu, frames, &loaded.scene, &s)?;
            let tw = Instant::now();
            {
                let _w = tracing::info_span!("submit/wait").entered();
                gpu.wait()?;
            }
            let wait_ms = tw.elapsed().as_secs_f64() * 1e3;
            let total_ms = t0.elapsed().as_secs_f64() * 1e3;
            let passes = frames.renderer().pass_times(gpu)?;
            let (blade_polygons, blade_lines) = frames.renderer().ground_blades(gpu)?;
            let tr = Instant::now();
            if !a.no_frames || video.is_some() {
                let _r = tracing::info_span!("readback+png").entered();
                let img = frames.renderer().read_frame(gpu)?;
                if !a.no_frames {
                    write_png(&img, &files.path("frames").join(format!("{i:04}.png")))?;
                    files.frame_written();
                }
                if let Some(v) = video.as_mut() {
                    v.push(&img)?;
                }
            }
            rows.push(FrameRow {
                frame: i,
                total_ms,
                cull_lod_ms: st.cull_lod_ms,
                casters_ms: st.casters_ms,
                cells_ms: st.cells_ms,
                upload_ms: st.upload_ms,
                encode_ms: st.encode_ms,
                submit_ms: st.submit_ms,
                wait_ms,
                gpu_shadow_ms: passes.map(|p| p.shadow_ms),
                gpu_lighting_ms: passes.map(|p| p.lighting_ms),
                gpu_ground_ms: passes.map(|p| p.ground_ms),
                readback_ms: tr.elapsed().as_secs_f64() * 1e3,
                visible_plants: stats.instances,
                hidden_plants: frames.visible().hidden as u64,
                hidden_cells: frames.visible().hidden_cells as u64,
                far_nodes: frames.visible().cells.iter().filter(|c| sylva_population::is_far_node(c.cell)).count()
                    as u64,
                triangles: stats.triangles,
                points: stats.points,
                lines: stats.lines,
                ground_blades: blade_polygons + blade_lines,
                shadow_triangles: stats.shadow_triangles,
                shadow_points: stats.shadow_points,
                shadow_lines: stats.shadow_lines,
                draw_calls: stats.draw_calls,
                cascade_mask: stats.cascade_mask,
                caster_share: crate::fly::rows::caster_share(frames.casters(), stats.cascade_mask),
            });
            if let Some(r) = rows.last() {
                files.append_csv(&csv_row(r))?;
            }
            // A killed run keeps a report at most this many frames old.
            if rows.len() % REPORT_EVERY == 0 {
                write_report(a, gpu, &rows, frames.renderer().has_timestamps(), files)?;
            }
            let encoding = video.as_ref().map_or(String::new(), |v| format!(", encoding {} frames", v.frames()));
            bar.set_message(format!("{total_ms:.0} ms/frame{encoding}"));
            bar.inc(1);
        }
        bar.finish_and_clear();
        Ok((rows, interrupted))
    }
}

/// Frames between rewrites of `report.json` during a run.
const REPORT_EVERY: usize = 8;

fn write_report(a: &FlyArgs, gpu: &Gpu, rows: &[FrameRow], timestamps: bool, files: &mut FlyFiles) -> Result<()> {
    let report = serde_json::json!({
        "adapter": gpu.describe(),
        "width": a.width,
        "height": a.height,
        "walk_frames": a.frames,
        "range": [a.frame_range().start, a.frame_range().end],
        "warmup": if a.range.is_some() { a.warmup } else { 0 },
        "host": gethostname::gethostname().to_string_lossy(),
        "frames_requested": a.frame_range().len(),
        "frames_done": rows.len(),
        "gpu_timestamps": timestamps,
        "peak_rss_mb": crate::report::memory::peak_rss_mb(),
        "note": "total_ms is cull+LOD to device idle; readback and PNG writing are outside it. peak_rss_mb is the process's peak resident set when the report was written. GPU pass times come from timestamp queries at pass boundaries (shadow; lighting = sky, terrain, polygons, lines and points together).",
        "summary": summary(rows),
        "frames": rows,
    });
    files.write("report.json", serde_json::to_string_pretty(&report)?.as_bytes())
}

fn write_plot(a: &FlyArgs, rows: &[FrameRow], timestamps: bool, files: &mut FlyFiles) -> Result<()> {
    let stage = |c: &str| Series {
        name: c.trim_end_matches("_ms").to_string(),
        points: rows.iter().filter_map(|r| column(r, c).map(|v| (r.frame as f64, v))).collect(),
        markers: false,
    };
    let mut series: Vec<Series> = ["total_ms", "wait_ms", "cull_lod_ms", "casters_ms", "upload_ms", "encode_ms"]
        .iter()
        .map(|c| stage(c))
        .collect();
    if timestamps {
        series.push(stage("gpu_shadow_ms"));
        series.push(stage("gpu_lighting_ms"));
    }
    let png = files.path("frame_times.png");
    plot(
        &png,
        &format!("Frame times along the walk ({}×{})", a.width, a.height),
        "frame",
        "milliseconds",
        &series,
        (1000, 600),
    )?;
    files.record("frame_times.png");
    Ok(())
}

fn print_summary(a: &FlyArgs, gpu: &Gpu, rows: &[FrameRow]) -> Result<()> {
    let mut total: Vec<f64> = rows.iter().map(|r| r.total_ms).collect();
    total.sort_by(f64::total_cmp);
    crate::outln!(
        "{} frames to {}: median {:.1} ms, p95 {:.1} ms, max {:.1} ms per frame on {}",
        rows.len(),
        Path::new(&a.out).display(),
        percentile(&total, 50.0),
        percentile(&total, 95.0),
        total.last().copied().unwrap_or(f64::NAN),
        gpu.describe()
    )
}
