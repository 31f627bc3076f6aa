//! The pre-integrated sward's WGSL twin (`sward_mean` with `grass_params`, through the frame
//! uniform's cover rows) agrees with the CPU reference over covers from sparse to dense,
//! ground normals tilted to 40°, blades leaning in the wind or not, views from overhead to grazing and from below the ground,
//! suns high, low and below the horizon, with and without the SH sky light.

use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sylva_lighting::gpu_types::{FrameUniform, sward_rows};
use sylva_lighting::model::{Effects, FrameLight};
use sylva_lighting::sward::{Sward, grass_params, sward_mean};
use sylva_lighting::{Gpu, shaders};
use sylva_population::ground::CoverParams;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct SwardInput([[f32; 4]; 3]);

fn covers() -> Vec<CoverParams> {
    let meadow = CoverParams {
        name: "meadow".into(),
        density: 3000.0,
        height: (0.2, 0.55),
        width: 0.006,
        bend: 0.35,
        base_color: [0.02, 0.05, 0.01],
        tip_color: [0.1, 0.2, 0.03],
        color_variation: 0.5,
        clumping: 0.0,
        row_spacing: 0.0,
        accept: 1.0,
    };
    vec![
        meadow.clone(),
        CoverParams { density: 40.0, height: (0.05, 0.1), bend: 0.0, ..meadow.clone() },
        CoverParams { density: 20000.0, width: 0.012, height: (0.6, 1.2), bend: 0.8, ..meadow },
    ]
}

fn run(gpu: &Gpu, pipeline: &wgpu::ComputePipeline, inputs: &[SwardInput], frame: &FrameUniform) -> Vec<[f32; 4]> {
    let out =
        super::dispatch(gpu, pipeline, bytemuck::cast_slice(inputs), inputs.len(), 4, &[bytemuck::bytes_of(frame)]);
    bytemuck::cast_slice(&out).to_vec()
}

#[test]
fn wgsl_sward_matches_cpu_reference() {
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let module = shaders::SWARD_EVAL.module(&gpu.device);
    let pipeline = gpu.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("sward_eval"),
        layout: None,
        module: &module,
        entry_point: Some("eval_sward"),
        compilation_options: Default::default(),
        cache: None,
    });
    let covers = covers();
    let light = FrameLight {
        ambient: Vec3::new(0.3, 0.32, 0.4),
        sun: Vec3::new(1.0, 0.9, 0.8),
        sky: super::sky(),
        sh_scale: 0.7,
    };
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    let unit = |rng: &mut Pcg64Mcg| loop {
        let v = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        if (0.01..=1.0).contains(&v.length_squared()) {
            return v.normalize();
        }
    };
    let mut cases = Vec::new();
    for i in 0..2000 {
        let tilt = Vec3::new(rng.random_range(-0.8..0.8), 1.0, rng.random_range(-0.8..0.8)).normalize();
        let up = if i % 4 == 0 { Vec3::Y } else { tilt };
        // Overhead, grazing (cos 0.02 and below, clamped), and random, some from below.
        let to_eye = match i % 5 {
            0 => (up * 0.015 + unit(&mut rng).reject_from(up).normalize_or(Vec3::X)).normalize(),
            1 => up,
            _ => unit(&mut rng),
        };
        let shadow = if i % 3 == 0 { 1.0 } else { rng.random_range(0.0..1.0) };
        let soil = Vec3::new(rng.random_range(0.0..0.6), rng.random_range(0.0..0.6), rng.random_range(0.0..0.4));
        let lean = if i % 3 == 1 { rng.random_range(0.0..0.9) } else { 0.0 };
        cases.push((up, to_eye, shadow, soil, i % covers.len(), lean));
    }
    let inputs: Vec<SwardInput> = cases
        .iter()
        .map(|(up, e, s, soil, k, lean)| {
            SwardInput([up.extend(*lean).to_array(), e.extend(*s).to_array(), soil.extend(*k as f32).to_array()])
        })
        .collect();
    let mut worst = 0.0f32;
    for (sun_el, effects) in [
        (60.0f32, Effects::ALL),
        (5.0, Effects::ALL),
        (-4.0, Effects::ALL),
        (30.0, Effects { sky_sh: false, ..Effects::ALL }),
    ] {
        let to_sun = Vec3::new(0.3, sun_el.to_radians().sin(), -0.8).normalize();
        let mut frame: FrameUniform = bytemuck::Zeroable::zeroed();
        frame.effects = effects.bits();
        frame.ambient = light.ambient.to_array();
        frame.sun_color = light.sun.to_array();
        frame.sh_scale = light.sh_scale;
        frame.sh = light.sky.c.map(|v| v.extend(0.0).to_array());
        frame.to_sun = to_sun.to_array();
        for (k, c) in covers.iter().enumerate() {
            frame.sward[3 * k..3 * k + 3].copy_from_slice(&sward_rows(c));
        }
        let out = run(&gpu, &pipeline, &inputs, &frame);
        for ((up, e, s, soil, k, lean), g) in cases.iter().zip(&out) {
            let sward = Sward { lean: glam::Vec2::new(*lean, 0.0), ..Sward::of(&covers[*k]) };
            let cpu = sward_mean(&sward, (*up, *e, to_sun), *s, *soil, |n| grass_params(&light, effects, n));
            let gpu_v = Vec3::new(g[0], g[1], g[2]);
            let err = (gpu_v - cpu).abs().max_element() / cpu.abs().max_element().max(1.0);
            assert!(err.is_finite(), "NaN at up {up}, eye {e}: GPU {gpu_v}, CPU {cpu}");
            worst = worst.max(err);
        }
    }
    eprintln!("sward_mean: worst relative difference {worst:e}");
    assert!(worst <= 1e-4, "sward_mean: GPU and CPU differ by {worst}");
}
