//! `sylva bench …`: benchmarks with JSON reports. Timings are medians of interleaved runs,
//! so that the machine's drift hits every configuration alike.

use std::path::PathBuf;
use std::time::Instant;

use crate::frame::{Frames, FramesConfig};
use anyhow::Result;
use serde::Serialize;
use sylva_lighting::model::Effects;
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::Camera;
use sylva_population::collect_visible;

use crate::output::write_bytes;
use sylva_scene::Scene;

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
}

#[derive(Serialize)]
struct EffectTiming {
    name: String,
    effects: String,
    median_ms: f64,
    min_ms: f64,
    ratio_to_phong: f64,
    samples_ms: Vec<f64>,
}

#[derive(Serialize)]
struct EffectsReport {
    adapter: String,
    width: u32,
    height: u32,
    plants: usize,
    visible_plants: u64,
    triangles: u64,
    shadow_triangles: u64,
    timing: &'static str,
    configs: Vec<EffectTiming>,
    shadow_pass_ms: f64,
    model_vs_phong_plus_shadow_pass: f64,
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() { 0.0 } else { s[s.len() / 2] }
}

/// Runs `sylva bench effects`.
pub fn effects(a: &EffectsArgs) -> Result<()> {
    let scene = Scene::default_scene(a.plants, 1)?;
    let gpu = Gpu::headless()?;
    let eye = scene.eye_at(0.0, scene.terrain.size * 0.5 - 6.0, 1.7);
    let target = scene.eye_at(0.0, 0.0, 4.0);
    let camera =
        Camera { eye, target, fov_y_deg: 60.0, aspect: a.width as f32 / a.height as f32, near: 0.1, far: 600.0 };
    let base = FrameSettings::daylight(camera, FrameSettings::sun_direction(200.0, 28.0));
    // Full polygons for every plant: the lighting terms are compared on the same geometry.
    let full = sylva_population::LodSettings { enabled: false, ..Default::default() };
    let mut ldr = Frames::new(&gpu, &scene, &FramesConfig::new(a.width, a.height).lod(full).hdr(false))?;
    let mut hdr = Frames::new(&gpu, &scene, &FramesConfig::new(a.width, a.height).lod(full).hdr(true))?;
    let renderer = &mut ldr.renderer;
    let visible = collect_visible(&scene.population, Some(&camera.frustum()));
    let plan = renderer.plan_shadow(&base, 0);
    let casters = collect_visible(&scene.population, Some(&plan.fit.frustum));
    let p = Effects::PHONG;
    let no_sh = Effects { sky_sh: false, ..Effects::ALL };
    // The paper's model on the 8-bit constant-ambient path; then SH sky light and HDR.
    let configs: Vec<(&str, Effects)> = vec![
        ("phong", p),
        ("phong+shift", Effects { shift: true, ..p }),
        ("phong+align", Effects { align: true, ..p }),
        ("phong+translucency", Effects { translucency: true, ..p }),
        ("phong+shadows", Effects { shadows: true, ..p }),
        ("phong+shadows+luminance", Effects { shadows: true, luminance: true, ..p }),
        ("all-but-shadows", Effects { shadows: false, ..no_sh }),
        ("all", no_sh),
        ("all+sky_sh", Effects::ALL),
        ("hdr: all", no_sh),
        ("hdr: all+sky_sh", Effects::ALL),
    ];
    let mut samples = vec![Vec::new(); configs.len()];
    let mut stats = Default::default();
    for round in 0..a.frames + 2 {
        for (i, (_, e)) in configs.iter().enumerate() {
            let s = FrameSettings { effects: *e, ..base };
            gpu.wait()?;
            let t = Instant::now();
            let r = if i >= 9 { &mut hdr.renderer } else { &mut *renderer };
            let st = r.render(&gpu, &s, &visible, &casters, &plan)?;
            gpu.wait()?;
            let ms = t.elapsed().as_secs_f64() * 1e3;
            if round >= 2 {
                samples[i].push(ms);
            }
            if i == 7 {
                stats = st;
            }
        }
    }
    let phong = median(&samples[0]);
    let timings: Vec<EffectTiming> = configs
        .iter()
        .zip(&samples)
        .map(|((name, e), s)| EffectTiming {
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
    let all = median(&samples[7]);
    let report = EffectsReport {
        adapter: gpu.describe(),
        width: a.width,
        height: a.height,
        plants: a.plants,
        visible_plants: stats.instances,
        triangles: stats.triangles,
        shadow_triangles: stats.shadow_triangles,
        timing: "wall time of render+submit+device wait, median of interleaved rounds",
        configs: timings,
        shadow_pass_ms: shadows - phong,
        model_vs_phong_plus_shadow_pass: all / shadows,
    };
    let json = serde_json::to_string_pretty(&report)?;
    write_bytes(json.as_bytes(), &a.json)?;
    for t in &report.configs {
        println!("{:26} {:8.2} ms  ×{:.2}", t.name, t.median_ms, t.ratio_to_phong);
    }
    println!(
        "shadow pass {:.2} ms; whole model / (phong + shadow pass) = {:.2}",
        report.shadow_pass_ms, report.model_vs_phong_plus_shadow_pass
    );
    Ok(())
}
