//! `sylva bench effects`: the frame time of each lighting effect against plain Phong on the
//! same geometry (full polygons, the default still), configurations interleaved.

use std::path::PathBuf;

use anyhow::Result;
use serde::Serialize;
use sylva_lighting::model::Effects;
use sylva_lighting::{FrameSettings, FrameStats, Gpu};
use sylva_population::collect_visible;
use sylva_scene::{STILL_SUN, Scene};

use super::{interleaved, write_report};
use crate::report::stats::median;
use sylva_frames::{Frames, FramesConfig};

/// Arguments of `sylva bench effects`.
#[derive(clap::Args, Debug)]
pub struct EffectsArgs {
    /// Plants in the default scene.
    #[arg(long, default_value_t = 2000)]
    pub plants: usize,
    /// Frame width.
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Frame height.
    #[arg(long, default_value_t = 360)]
    pub height: u32,
    /// Timed frames per configuration (after 2 warm-up frames).
    #[arg(long, default_value_t = 9)]
    pub frames: usize,
    /// Report file.
    #[arg(long, default_value = "bench_effects.json")]
    pub json: PathBuf,
    /// Ground vegetation in the frames (`off`, the default: this bench measures the plants;
    /// `bench ground` measures the grass).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::Off)]
    pub ground: crate::cli::Switch,
}

#[derive(Serialize)]
struct EffectTiming {
    config: String,
    /// The same as `config` (read by older tools).
    name: String,
    effects: String,
    median_ms: f64,
    min_ms: f64,
    ratio_to_phong: f64,
    samples_ms: Vec<f64>,
}

/// Untimed rounds before the measured ones (pipelines, first uploads).
const WARMUP_ROUNDS: usize = 2;

/// Runs `sylva bench effects`.
pub fn effects(a: &EffectsArgs) -> Result<()> {
    let mut scene = Scene::default_scene(a.plants, 1)?;
    if !a.ground.on() {
        scene.ground_cover = None;
    }
    let gpu = Gpu::headless()?;
    let camera = scene.default_view(a.width as f32 / a.height as f32);
    let base = FrameSettings::daylight(camera, FrameSettings::sun_direction(STILL_SUN.0, STILL_SUN.1));
    // Full polygons for every plant: the lighting terms are compared on the same geometry.
    let full = sylva_population::LodSettings { enabled: false, ..Default::default() };
    let mut ldr = Frames::new(&gpu, &scene, &FramesConfig::new(a.width, a.height).lod(full).hdr(false))?;
    let hdr = Frames::new(&gpu, &scene, &FramesConfig::new(a.width, a.height).lod(full).hdr(true))?;
    let visible = collect_visible(&scene.population, Some(&camera.frustum()));
    let plan = ldr.renderer_mut().plan_shadow(&base, 0);
    let casters: Vec<_> =
        plan.cascades.iter().map(|c| collect_visible(&scene.population, Some(&c.fit.frustum))).collect();
    let p = Effects::PHONG;
    let no_sh = Effects { sky_sh: false, ..Effects::ALL };
    // The paper's model on the 8-bit constant-ambient path; then SH sky light and HDR.
    let configs: Vec<(&str, Effects, bool)> = vec![
        ("phong", p, false),
        ("phong+shift", Effects { shift: true, ..p }, false),
        ("phong+align", Effects { align: true, ..p }, false),
        ("phong+translucency", Effects { translucency: true, ..p }, false),
        ("phong+shadows", Effects { shadows: true, ..p }, false),
        ("phong+shadows+luminance", Effects { shadows: true, luminance: true, ..p }, false),
        ("all-but-shadows", Effects { shadows: false, ..no_sh }, false),
        ("all", no_sh, false),
        ("all+sky_sh", Effects::ALL, false),
        ("hdr: all", no_sh, true),
        ("hdr: all+sky_sh", Effects::ALL, true),
    ];
    let all = configs.iter().position(|c| c.0 == "all").unwrap_or(0);
    let mut stats = FrameStats::default();
    let step = |(ldr, hdr): &mut (Frames, Frames), _, k: usize| {
        let (_, effects, on_hdr) = configs[k];
        let r = if on_hdr { hdr.renderer_mut() } else { ldr.renderer_mut() };
        Ok(r.render(&gpu, &FrameSettings { effects, ..base }, &visible, &casters, &plan)?)
    };
    let keep = |_: &mut (Frames, Frames), _, k, st| {
        if k == all {
            stats = st;
        }
        Ok(())
    };
    let mut both = (ldr, hdr);
    let samples = interleaved(&gpu, &mut both, configs.len(), (WARMUP_ROUNDS, a.frames), step, keep)?;
    let phong = median(&samples[0]);
    let rows: Vec<EffectTiming> = configs
        .iter()
        .zip(&samples)
        .map(|((name, e, _), s)| EffectTiming {
            config: name.to_string(),
            name: name.to_string(),
            effects: Effects::NAMES
                .iter()
                .enumerate()
                .filter(|(i, _)| e.bits() & (1 << i) != 0)
                .map(|(_, n)| *n)
                .collect::<Vec<_>>()
                .join(","),
            median_ms: median(s),
            min_ms: s.iter().copied().fold(f64::INFINITY, f64::min),
            ratio_to_phong: median(s) / phong,
            samples_ms: s.clone(),
        })
        .collect();
    let shadows = median(&samples[4]);
    let shadow_pass_ms = shadows - phong;
    let model_vs = median(&samples[all]) / shadows;
    for t in &rows {
        crate::outln!("{:26} {:8.2} ms  ×{:.2}", t.config, t.median_ms, t.ratio_to_phong)?;
    }
    crate::outln!("shadow pass {shadow_pass_ms:.2} ms; whole model / (phong + shadow pass) = {model_vs:.2}")?;
    let extra = serde_json::json!({
        "width": a.width,
        "height": a.height,
        "plants": a.plants,
        "visible_plants": stats.instances,
        "triangles": stats.triangles,
        "shadow_triangles": stats.shadow_triangles,
        "timing": "wall time of render+submit+device wait, median of interleaved rounds",
        "configs": &rows,
        "shadow_pass_ms": shadow_pass_ms,
        "model_vs_phong_plus_shadow_pass": model_vs,
    });
    write_report(&a.json, &gpu.describe(), &rows, extra)
}
