//! `sylva bench stream`: landscapes of millions of plants flown with their sources streamed
//! by cells. Each size is a generated landscape (a GeoPackage inventory with its R-tree and
//! a DEM), made by [`super::stream_landscape`] where it is missing (or beforehand by
//! `scripts/make_stream_landscape.py` with GDAL), run in a process of its own so that its
//! peak RSS is its own; the default scene, resident, is the reference row at the same frame
//! size and effects. A size of at most 2 M plants is also rendered resident in the same
//! process at a few views of the walk, and the streamed frames compared with those by FLIP.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::{Camera, DEFAULT_FOV_DEG};
use sylva_scene::{LoadedScene, StreamMode};

use super::{fixed_exposure, write_report};
use crate::report::memory::peak_rss_mb;
use crate::report::stats::{median, percentile};
use sylva_frames::{Frames, FramesConfig, draw_frame, draw_frame_timed, render_frame};

/// Arguments of `sylva bench stream`.
#[derive(clap::Args, Debug)]
pub struct StreamArgs {
    /// Plant counts: each the landscape DATA/N/scene.toml, made there when missing.
    #[arg(long, value_delimiter = ',', default_values_t = [1_000_000u64, 10_000_000, 100_000_000])]
    pub plants: Vec<u64>,
    /// Folder of the generated landscapes.
    #[arg(long, default_value = "target/stream")]
    pub data: PathBuf,
    /// Frames flown along each landscape's walk.
    #[arg(long, default_value_t = 120)]
    pub frames: usize,
    /// Frame width.
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Frame height.
    #[arg(long, default_value_t = 360)]
    pub height: u32,
    /// Views of the walk compared with the resident render (sizes up to 2 M plants).
    #[arg(long, default_value_t = 4)]
    pub compare_views: usize,
    /// Occlusion by coverage in every row (the reference's and the resident comparison's
    /// too, so that each row draws with the same settings).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub occlusion: crate::cli::Switch,
    /// The far field beyond the reach (its cache built first by `sylva scene pack`, timed as
    /// the row's `pack_s`; the comparison with the resident render leaves it out).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub far: crate::cli::Switch,
    /// Report file.
    #[arg(long, default_value = "bench_stream.json")]
    pub json: PathBuf,
    /// Runs one landscape (a scene file, or `reference`) in this process and prints its row.
    #[arg(long, hide = true)]
    pub one: Option<String>,
}

/// One landscape's row.
#[derive(Serialize, Deserialize, Debug, Clone)]
struct Row {
    config: String,
    plants: u64,
    reference: bool,
    /// `sylva scene pack` before the run, seconds (`None`: no far field); whether it built
    /// the cache (false: the cache matched the sources and was kept).
    pack_s: Option<f64>,
    pack_built: Option<bool>,
    /// Process start → first frame drawn (every cell within reach planted).
    start_s: f64,
    /// The process's peak resident set (VmHWM), MB.
    peak_rss_mb: f64,
    median_ms: f64,
    p99_ms: f64,
    cells_loaded: u64,
    cells_released: u64,
    /// Far-field nodes drawn a frame (median).
    far_nodes: f64,
    /// Plants resident at the end of the walk.
    resident: usize,
    /// Mean FLIP of streamed frames against the same views rendered resident (`None`: not
    /// compared).
    mean_flip: Option<f64>,
    /// Median ms of each stage of a frame (see [`Stages`]).
    #[serde(default)]
    stages: Stages,
    /// The slowest frames (those at or above the p99), each with its stages.
    #[serde(default)]
    slowest: Vec<(usize, Stages)>,
}

/// Where a frame's time goes, ms: the stream's update (cells planted and released), the
/// view's cull and LOD, the casters', far cells built, the upload, and the GPU's shadow,
/// lighting and ground passes (zero where the adapter has no timestamps).
#[derive(Serialize, Deserialize, Debug, Clone, Copy, Default)]
struct Stages {
    total: f64,
    stream_update: f64,
    cull_lod: f64,
    casters: f64,
    far_cells: f64,
    upload: f64,
    gpu_shadow: f64,
    gpu_lighting: f64,
    gpu_ground: f64,
    shadow_maps_drawn: f64,
    /// Drawn in the view: triangles, LOD points and lines (thousands).
    view_triangles_k: f64,
    view_points_k: f64,
    view_lines_k: f64,
    /// Drawn into the shadow maps: triangles and points (thousands).
    shadow_triangles_k: f64,
    shadow_points_k: f64,
}

impl Stages {
    /// The median of each field over `all`.
    fn median_of(all: &[Stages]) -> Stages {
        let m = |f: fn(&Stages) -> f64| median(&all.iter().map(f).collect::<Vec<_>>());
        Stages {
            total: m(|s| s.total),
            stream_update: m(|s| s.stream_update),
            cull_lod: m(|s| s.cull_lod),
            casters: m(|s| s.casters),
            far_cells: m(|s| s.far_cells),
            upload: m(|s| s.upload),
            gpu_shadow: m(|s| s.gpu_shadow),
            gpu_lighting: m(|s| s.gpu_lighting),
            gpu_ground: m(|s| s.gpu_ground),
            shadow_maps_drawn: m(|s| s.shadow_maps_drawn),
            view_triangles_k: m(|s| s.view_triangles_k),
            view_points_k: m(|s| s.view_points_k),
            view_lines_k: m(|s| s.view_lines_k),
            shadow_triangles_k: m(|s| s.shadow_triangles_k),
            shadow_points_k: m(|s| s.shadow_points_k),
        }
    }
}

/// Seconds since this process started (from /proc: its start time in clock ticks after boot).
fn process_age_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let uptime = std::fs::read_to_string("/proc/uptime").unwrap_or_default();
    // Field 22 (starttime) counted after the command's closing parenthesis.
    let after = stat.rsplit_once(')').map_or("", |s| s.1);
    let start_ticks: f64 = after.split_whitespace().nth(19).and_then(|v| v.parse().ok()).unwrap_or(0.0);
    let up: f64 = uptime.split_whitespace().next().and_then(|v| v.parse().ok()).unwrap_or(0.0);
    // The kernel's USER_HZ is 100 on every Linux that exports it to /proc.
    (up - start_ticks / 100.0).max(0.0)
}

/// Runs `sylva bench stream`.
pub fn stream(a: &StreamArgs) -> Result<()> {
    anyhow::ensure!(a.frames > 0, "--frames must be at least 1");
    if let Some(one) = &a.one {
        let row = run_one(a, one)?;
        crate::outln!("{}", serde_json::to_string(&row)?)?;
        return Ok(());
    }
    let mut scenes = vec!["reference".to_string()];
    for n in &a.plants {
        let p = a.data.join(n.to_string()).join("scene.toml");
        if !p.exists() {
            let dir = a.data.join(n.to_string());
            eprintln!("bench stream: {} is missing: making {n} trees there", p.display());
            super::stream_landscape::make(*n, &dir, 7)?;
        }
        scenes.push(p.display().to_string());
    }
    let exe = std::env::current_exe()?;
    let mut rows = Vec::new();
    for s in &scenes {
        eprintln!("bench stream: {s}");
        let pack = if a.far.on() && s != "reference" { Some(pack(&exe, s)?) } else { None };
        let on_off = |b: bool| if b { "on" } else { "off" };
        let (frames, width, height) = (a.frames.to_string(), a.width.to_string(), a.height.to_string());
        let views = a.compare_views.to_string();
        let text = child(
            &exe,
            &[
                "bench",
                "stream",
                "--one",
                s,
                "--frames",
                &frames,
                "--width",
                &width,
                "--height",
                &height,
                "--compare-views",
                &views,
                "--occlusion",
                on_off(a.occlusion.on()),
                "--far",
                on_off(a.far.on()),
            ],
        )
        .with_context(|| format!("{s}: the run in its own process"))?;
        let mut row: Row = serde_json::from_str(text.lines().last().unwrap_or("")).context("reading a run's row")?;
        (row.pack_s, row.pack_built) = (pack.map(|p| p.0), pack.map(|p| p.1));
        eprintln!(
            "  {} plants: start {:.2} s, peak RSS {:.0} MB, median {:.1} ms, p99 {:.1} ms, {} cells loaded, {} released",
            row.plants, row.start_s, row.peak_rss_mb, row.median_ms, row.p99_ms, row.cells_loaded, row.cells_released
        );
        rows.push(row);
    }
    let gpu = Gpu::headless()?;
    let extra = serde_json::json!({ "frames": a.frames, "occlusion": a.occlusion.on(), "far": a.far.on() });
    write_report(&a.json, &gpu.describe(), &rows, extra)?;
    eprintln!("wrote {}", a.json.display());
    Ok(())
}

/// Runs this program with `args` in a process of its own (its stderr shown); its stdout.
fn child(exe: &Path, args: &[&str]) -> Result<String> {
    let out = std::process::Command::new(exe)
        .args(args)
        .stderr(std::process::Stdio::inherit())
        .output()
        .context("starting it")?;
    if !out.status.success() {
        bail!("it failed ({})", out.status);
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// `sylva scene pack` on a landscape in a process of its own: seconds, and whether it built.
fn pack(exe: &Path, scene: &str) -> Result<(f64, bool)> {
    let t = Instant::now();
    let text = child(exe, &["scene", "pack", "--stream", "on", "--scene", scene])
        .with_context(|| format!("{scene}: sylva scene pack"))?;
    eprintln!("  {}", text.trim());
    Ok((t.elapsed().as_secs_f64(), !text.contains("not rebuilt")))
}

/// The camera of frame `i` of `frames` along the scene's walk (a streamed scene's view ends
/// at its far field's end with `far_field`, else at the stream's reach).
fn camera(loaded: &LoadedScene, a: &StreamArgs, i: usize, far_field: bool) -> Camera {
    let t = i as f32 / a.frames as f32;
    let c = loaded.path.camera(&loaded.scene.terrain, t, DEFAULT_FOV_DEG, a.width as f32 / a.height as f32);
    sylva_frames::stream::stream_camera(loaded, far_field, c)
}

fn config(loaded: &LoadedScene, a: &StreamArgs) -> FramesConfig {
    let lod = sylva_population::LodSettings { occlusion: a.occlusion.on(), ..Default::default() };
    FramesConfig::new(a.width, a.height)
        .lod(lod)
        .cell_size(loaded.cell_size)
        .shadows(&loaded.shadows)
        .shadow_cache(true)
}

/// One landscape in this process: loaded streamed (the reference resident), flown, measured.
fn run_one(a: &StreamArgs, which: &str) -> Result<Row> {
    let reference = which == "reference";
    let mut loaded = if reference {
        LoadedScene::builtin(4000)?
    } else {
        LoadedScene::load_with(Some(Path::new(which)), 0, StreamMode::On)?
    };
    eprintln!("  loaded after {:.2} s", process_age_s());
    let gpu = Gpu::headless()?;
    let cfg = config(&loaded, a);
    let mut frames = Frames::new(&gpu, &loaded.scene, &cfg)?;
    eprintln!("  renderer ready after {:.2} s (peak RSS {:.0} MB)", process_age_s(), peak_rss_mb());
    let to_sun = FrameSettings::sun_direction(loaded.sun.0, loaded.sun.1);
    let scene_file = (!reference).then(|| Path::new(which));
    let mut streamer = sylva_frames::stream::start_stream(&loaded, &mut frames, scene_file, a.far.on())?;
    let far_field = frames.far_field().is_some();
    let reach = loaded.stream.as_ref().map(|s| s.reach());
    let plants = match &loaded.stream {
        Some(s) => s.estimate,
        None => loaded.scene.population.len() as u64,
    };
    let eye = |c: &Camera| glam::Vec2::new(c.eye.x, c.eye.z);
    let first = camera(&loaded, a, 0, far_field);
    if let Some(s) = &mut streamer {
        s.fill(&mut frames, &mut loaded.scene.population, eye(&first))?;
        eprintln!("  cells within reach planted after {:.2} s (peak RSS {:.0} MB)", process_age_s(), peak_rss_mb());
    }
    draw_frame(&gpu, &mut frames, &loaded.scene, &fixed_exposure(first, to_sun))?;
    gpu.wait()?;
    let start_s = process_age_s();
    eprintln!(
        "  first frame after {start_s:.2} s ({} plants resident, peak RSS {:.0} MB)",
        frames.plants_resident(),
        peak_rss_mb()
    );
    let compare: Vec<usize> = if plants <= 2_000_000 && !reference && a.compare_views > 0 {
        (0..a.compare_views).map(|k| k * a.frames / a.compare_views).collect()
    } else {
        Vec::new()
    };
    let mut times = Vec::with_capacity(a.frames);
    let mut stages = Vec::with_capacity(a.frames);
    let mut far_nodes = Vec::with_capacity(a.frames);
    let mut streamed_views = Vec::new();
    for i in 0..a.frames {
        let cam = camera(&loaded, a, i, far_field);
        let t = Instant::now();
        if let Some(s) = &mut streamer {
            s.update(&mut frames, &mut loaded.scene.population, eye(&cam))?;
        }
        let stream_update = t.elapsed().as_secs_f64() * 1e3;
        let (stats, st) = draw_frame_timed(&gpu, &mut frames, &loaded.scene, &fixed_exposure(cam, to_sun))?;
        gpu.wait()?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
        let passes = frames.renderer().pass_times(&gpu)?.unwrap_or_default();
        stages.push(Stages {
            total: times[i],
            stream_update,
            cull_lod: st.cull_lod_ms,
            casters: st.casters_ms,
            far_cells: st.cells_ms,
            upload: st.upload_ms,
            gpu_shadow: passes.shadow_ms,
            gpu_lighting: passes.lighting_ms,
            gpu_ground: passes.ground_ms + passes.ground_select_ms,
            shadow_maps_drawn: stats.cascades_drawn as f64,
            view_triangles_k: stats.triangles as f64 / 1e3,
            view_points_k: stats.points as f64 / 1e3,
            view_lines_k: stats.lines as f64 / 1e3,
            shadow_triangles_k: stats.shadow_triangles as f64 / 1e3,
            shadow_points_k: stats.shadow_points as f64 / 1e3,
        });
        far_nodes.push(frames.visible().cells.iter().filter(|c| sylva_population::is_far_node(c.cell)).count() as f64);
        if i % 10 == 0 {
            eprintln!("  frame {i}: {:.1} ms, {} plants resident", times[i], frames.plants_resident());
        }
        if compare.contains(&i) {
            // Every cell within reach planted, so the view is the one the resident path draws.
            if let Some(s) = &mut streamer {
                s.fill(&mut frames, &mut loaded.scene.population, eye(&cam))?;
            }
            // Drawn as a fresh view, as the resident one is: shadows of every plant now
            // planted (a stream's arrivals leave the cached cascades as they were), no LOD
            // hysteresis from the walk.
            // The near field only, as far as the resident scene's plants are loaded.
            frames.touch_plants();
            frames.reset_lod_history();
            fresh_shadows(&mut frames);
            let far = frames.take_far_field();
            let cam = camera(&loaded, a, i, false);
            draw_frame(&gpu, &mut frames, &loaded.scene, &fixed_exposure(cam, to_sun))?;
            let (img, _) = render_frame(&gpu, &mut frames, &loaded.scene, &fixed_exposure(cam, to_sun))?;
            streamed_views.push((i, img));
            frames.restore_far_field(far);
        }
    }
    let p99 = percentile(&times, 99.0);
    let slowest: Vec<(usize, Stages)> = stages.iter().copied().enumerate().filter(|(_, s)| s.total >= p99).collect();
    let counts = streamer.as_ref().map(|s| s.counts()).unwrap_or_default();
    let peak = peak_rss_mb();
    drop(streamer);
    let mean_flip =
        if streamed_views.is_empty() { None } else { Some(compare_resident(a, which, &gpu, reach, &streamed_views)?) };
    Ok(Row {
        config: if reference { "reference".into() } else { format!("{plants}") },
        plants,
        reference,
        pack_s: None,
        pack_built: None,
        start_s,
        peak_rss_mb: peak,
        median_ms: median(&times),
        p99_ms: p99,
        cells_loaded: counts.cells_loaded,
        cells_released: counts.cells_released,
        far_nodes: median(&far_nodes),
        resident: frames.plants_resident(),
        mean_flip,
        stages: Stages::median_of(&stages),
        slowest,
    })
}

/// Mean FLIP of the streamed views against the same views of the scene loaded resident.
/// Forgets which cascades were crowded (as a fresh renderer knows none): a crowded cascade's
/// next map takes coarser texels, so the streamed view (after its walk) and the resident
/// one (after the views before it) would otherwise compare maps of different texels.
fn fresh_shadows(frames: &mut Frames) {
    for k in 0..sylva_lighting::cascades::MAX_CASCADES {
        frames.renderer_mut().set_crowded_casters(k, None);
    }
}

fn compare_resident(
    a: &StreamArgs,
    scene: &str,
    gpu: &Gpu,
    reach: Option<f64>,
    views: &[(usize, image::RgbaImage)],
) -> Result<f64> {
    let loaded = LoadedScene::load_with(Some(Path::new(scene)), 0, StreamMode::Off)?;
    let mut frames = Frames::new(gpu, &loaded.scene, &config(&loaded, a))?;
    sylva_frames::stream::regrid(&mut frames, &loaded.scene, loaded.cell_size);
    let to_sun = FrameSettings::sun_direction(loaded.sun.0, loaded.sun.1);
    let mut flips = Vec::new();
    for (i, img) in views {
        // The same view as the streamed walk's: ending at the stream's reach.
        let mut cam = camera(&loaded, a, *i, false);
        if let Some(r) = reach {
            cam.far = cam.far.min(r as f32);
        }
        // Two frames: the first draws the cached shadows, as the streamed walk had, both
        // from a fresh renderer's state.
        fresh_shadows(&mut frames);
        draw_frame(gpu, &mut frames, &loaded.scene, &fixed_exposure(cam, to_sun))?;
        let (resident, _) = render_frame(gpu, &mut frames, &loaded.scene, &fixed_exposure(cam, to_sun))?;
        let f = crate::report::image_metrics::flip_mean(img, &resident);
        eprintln!("  view {i}: FLIP {f:.4} streamed vs resident");
        flips.push(f);
    }
    Ok(crate::report::stats::mean(&flips))
}
