//! The WGSL twins of the lighting model, run on the GPU over thousands of random and hard
//! inputs, agree with the CPU reference to 1e-5. `shade` goes through `shade_params` with the
//! frame and material uniforms the passes use, under many configurations: every effect
//! alone, random effect subsets, every falloff (the fitted one too), one- and two-sided
//! parts, materials without a crown, and constant against SH sky ambient. The shape warp
//! (`shape_warp`, twin of `sylva_population::Shape::warp`) runs over the same cases, and the
//! choice and blend of shadow cascades (each map's weight at and around its edges and blend
//! bands, each cascade's weight by depth at and around every split, and the shares they
//! make), for one to four cascades and several overlaps, and whether a leaf of a rank is kept
//! at a leaf share (`organ_kept`). The inputs are in `model_twins/cases.rs`, the
//! pre-integrated sward's twin in `model_twins/sward_twin.rs`, the wind's in
//! `model_twins/wind_twin.rs`.

use cases::cases;
use glam::{Vec3, Vec4};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sylva_lighting::cascades::{CascadeConfig, cascade_shares, depth_weight, map_weight};
use sylva_lighting::gpu_types::{FrameUniform, MaterialUniform};
use sylva_lighting::model::{self, Effects, Falloff, FrameLight, LuminanceFit, MaterialParams, ShadeInput};
use sylva_lighting::sky::{Sh9, SkyModel};
use sylva_lighting::{Gpu, shaders};
use wgpu::util::DeviceExt;

#[path = "model_twins/atmosphere_twin.rs"]
mod atmosphere_twin;
#[path = "model_twins/cases.rs"]
mod cases;
#[path = "model_twins/sward_twin.rs"]
mod sward_twin;
#[path = "model_twins/wind_twin.rs"]
mod wind_twin;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct EvalInput([[f32; 4]; 9]);

/// One configuration of the uniforms and its CPU twin.
struct Config {
    name: String,
    effects: Effects,
    material: MaterialParams,
}

const FIT: LuminanceFit = LuminanceFit { gamma: 1.7, scale: 0.9, offset: 0.05 };

fn configs() -> Vec<Config> {
    let base = MaterialParams {
        two_sided: true,
        luminance_on: true,
        falloff: Falloff::Sqrt,
        fit: None,
        shift: 1.0,
        specular: 0.3,
        shininess: 20.0,
        transmission: 0.6,
    };
    let mut out = vec![Config { name: "all, two-sided, sqrt".into(), effects: Effects::ALL, material: base }];
    for (name, falloff, fit) in [
        ("linear", Falloff::Linear, None),
        ("quadratic", Falloff::Quadratic, None),
        ("fitted", Falloff::Linear, Some(FIT)),
    ] {
        out.push(Config {
            name: format!("all, {name}"),
            effects: Effects::ALL,
            material: MaterialParams { falloff, fit, ..base },
        });
    }
    let one_sided = MaterialParams { two_sided: false, ..base };
    out.push(Config { name: "all, one-sided".into(), effects: Effects::ALL, material: one_sided });
    let ground = MaterialParams { luminance_on: false, two_sided: false, ..base };
    out.push(Config { name: "all, no crown".into(), effects: Effects::ALL, material: ground });
    let no_sh = Effects { sky_sh: false, ..Effects::ALL };
    out.push(Config { name: "constant ambient".into(), effects: no_sh, material: base });
    for i in 0..Effects::NAMES.len() {
        let mut e = Effects::NONE;
        e.toggle(i);
        out.push(Config { name: format!("{} alone", Effects::NAMES[i]), effects: e, material: base });
    }
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    for k in 0..10 {
        let mut e = Effects::NONE;
        for i in 0..Effects::NAMES.len() {
            if rng.random_bool(0.5) {
                e.toggle(i);
            }
        }
        let material = MaterialParams { two_sided: k % 2 == 0, fit: (k % 3 == 0).then_some(FIT), ..base };
        out.push(Config { name: format!("random effects {:#05x}", e.bits()), effects: e, material });
    }
    out
}

fn sky() -> Sh9 {
    SkyModel {
        zenith: Vec3::new(0.2, 0.4, 0.9),
        horizon: Vec3::new(0.7, 0.75, 0.85),
        ground: Vec3::new(0.1, 0.12, 0.05),
        to_sun: Vec3::new(0.3, 0.5, -0.2),
        glow: Vec3::splat(0.7),
    }
    .sh()
}

fn uniforms(c: &Config, light: &FrameLight) -> (FrameUniform, MaterialUniform) {
    let m = &c.material;
    let mut frame: FrameUniform = bytemuck::Zeroable::zeroed();
    frame.effects = c.effects.bits();
    frame.ambient = light.ambient.to_array();
    frame.sun_color = light.sun.to_array();
    frame.sh_scale = light.sh_scale;
    frame.sh = light.sky.c.map(|v| v.extend(0.0).to_array());
    // Cascades: one to four, overlaps from none to the most allowed.
    let cascades = cascade_config(c);
    frame.cascade_count = cascades.count;
    frame.cascade_overlap = cascades.overlap;
    frame.cascade_far = cascades.fars();
    let (falloff, fit) = match m.fit {
        Some(f) => (3, [f.gamma, f.scale, f.offset]),
        None => (m.falloff.index(), [1.0, 1.0, 0.0]),
    };
    let material = MaterialUniform {
        alpha_cutoff: 0.0,
        two_sided: m.two_sided as u32,
        luminance_on: m.luminance_on as u32,
        falloff,
        shift: m.shift,
        specular: m.specular,
        shininess: m.shininess,
        transmission: m.transmission,
        fit,
        cover_tint: 0.0,
        knee: KNEE,
        organ: 0,
        repeat: 0,
        stem: 0.0,
    };
    (frame, material)
}

/// The cascades a configuration's frame uniform holds (by its name, so each config differs).
fn cascade_config(c: &Config) -> CascadeConfig {
    let h = c.name.bytes().fold(0usize, |a, b| a.wrapping_mul(31).wrapping_add(b as usize));
    CascadeConfig { count: 1 + (h % 4) as u32, overlap: [0.0, 0.1, 0.2, 0.5][h / 4 % 4], ..Default::default() }
}

/// Runs the harness over `inputs` with one configuration's uniforms.
fn evaluate(
    gpu: &Gpu,
    pipeline: &wgpu::ComputePipeline,
    inputs: &[EvalInput],
    frame: &FrameUniform,
    material: &MaterialUniform,
) -> Vec<[f32; 48]> {
    let uniforms = [bytemuck::bytes_of(frame), bytemuck::bytes_of(material)];
    bytemuck::cast_slice(&dispatch(gpu, pipeline, bytemuck::cast_slice(inputs), inputs.len(), 48, &uniforms)).to_vec()
}

/// Runs a compute harness: `inputs` (`count` items) at binding 0, an output of `floats`
/// f32 a item at binding 1, then one uniform buffer a binding from 2; one invocation a
/// item in workgroups of 64. Returns the output.
pub(crate) fn dispatch(
    gpu: &Gpu,
    pipeline: &wgpu::ComputePipeline,
    inputs: &[u8],
    count: usize,
    floats: usize,
    uniforms: &[&[u8]],
) -> Vec<f32> {
    let dev = &gpu.device;
    let init = |contents: &[u8], usage| {
        dev.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents, usage })
    };
    let input_buf = init(inputs, wgpu::BufferUsages::STORAGE);
    let uniform_bufs: Vec<wgpu::Buffer> = uniforms.iter().map(|u| init(u, wgpu::BufferUsages::UNIFORM)).collect();
    let out_size = (count * floats * 4) as u64;
    let out_buf = dev.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: out_size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let mut entries = vec![
        wgpu::BindGroupEntry { binding: 0, resource: input_buf.as_entire_binding() },
        wgpu::BindGroupEntry { binding: 1, resource: out_buf.as_entire_binding() },
    ];
    for (k, b) in uniform_bufs.iter().enumerate() {
        entries.push(wgpu::BindGroupEntry { binding: 2 + k as u32, resource: b.as_entire_binding() });
    }
    let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut enc = dev.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups((count as u32).div_ceil(64), 1, 1);
    }
    gpu.queue.submit([enc.finish()]);
    let bytes = gpu.read_buffer(&out_buf, out_size).unwrap();
    bytemuck::cast_slice(&bytes).to_vec()
}

/// The crown base of the shape twin's cases (model space).
const KNEE: f32 = 2.0;

const NAMES: [&str; 18] = [
    "translucency",
    "luminance",
    "align_normal",
    "wrap_diffuse",
    "sun_visibility",
    "phong_specular",
    "falloff",
    "shade",
    "fitted_falloff",
    "sh_irradiance",
    "aces_tonemap",
    "falloff_select",
    "sward_light",
    "organ_kept",
    "shape_warp",
    "cascade_map_weight",
    "cascade_depth_weight",
    "cascade_shares",
];

#[test]
fn wgsl_model_matches_cpu_reference() {
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let cases = cases();
    let inputs: Vec<EvalInput> = cases
        .iter()
        .map(|c| {
            EvalInput([
                c.p.extend(c.d).to_array(),
                c.c.extend(c.ndl).to_array(),
                c.l.extend(c.shift).to_array(),
                c.n.extend(c.shadow).to_array(),
                c.v.extend(c.lum).to_array(),
                c.col.extend(c.shin).to_array(),
                c.shape.factors(),
                c.clip.extend(c.depth).to_array(),
                c.weights,
            ])
        })
        .collect();
    let module = shaders::MODEL_EVAL.module(&gpu.device);
    let pipeline = gpu.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("model_eval"),
        layout: None,
        module: &module,
        entry_point: Some("eval_model"),
        compilation_options: Default::default(),
        cache: None,
    });
    let light =
        FrameLight { ambient: Vec3::new(0.3, 0.32, 0.4), sun: Vec3::new(1.0, 0.9, 0.8), sky: sky(), sh_scale: 0.7 };
    let mut failures = Vec::new();
    let configs = configs();
    for config in &configs {
        let (frame, material) = uniforms(config, &light);
        let out = evaluate(&gpu, &pipeline, &inputs, &frame, &material);
        let m = &config.material;
        let mut worst = [0.0f32; NAMES.len()];
        for (ci, (c, o)) in cases.iter().zip(&out).enumerate() {
            let g = |k: usize| Vec4::from_slice(&o[k * 4..k * 4 + 4]);
            let err3 = |a: Vec3, b: Vec3| (a - b).abs().max_element();
            let params = model::shade_params(m, &light, config.effects, c.n);
            let input =
                ShadeInput { albedo: c.col, normal: c.n, to_sun: c.l, to_eye: c.v, shadow: c.shadow, lum: c.lum };
            let f = m.fit.unwrap_or(LuminanceFit { gamma: 1.0, scale: 1.0, offset: 0.0 });
            let selected = match m.fit {
                Some(f) => model::fitted_falloff(c.lum, f.gamma, f.scale, f.offset),
                None => m.falloff.apply(c.lum),
            };
            let irradiance = light.sky.irradiance(c.n);
            let e = [
                err3(g(0).truncate(), model::translucency(c.col)),
                (g(0).w - model::luminance(c.p, c.c, c.d, c.l)).abs(),
                err3(g(1).truncate(), model::align_normal(c.n, c.v)),
                (g(1).w - model::wrap_diffuse(c.ndl, c.shift)).abs(),
                (g(2).x - model::sun_visibility(c.shadow, c.lum)).abs(),
                (g(2).y - model::phong_specular(c.n, c.l, c.v, c.shin)).abs(),
                (g(2).z - Falloff::Linear.apply(c.lum))
                    .abs()
                    .max((g(2).w - Falloff::Quadratic.apply(c.lum)).abs())
                    .max((g(3).w - Falloff::Sqrt.apply(c.lum)).abs()),
                // Shaded colour reaches a few units with the SH ambient: relative above 1.
                err3(g(3).truncate(), model::shade(&params, &input))
                    / model::shade(&params, &input).max_element().max(1.0),
                (g(4).x - model::fitted_falloff(c.lum, f.gamma, f.scale, f.offset)).abs(),
                // Irradiance is up to ~π·radiance: compare relative to its size.
                err3(Vec3::new(g(4).y, g(4).z, g(4).w), irradiance) / irradiance.max_element().max(1.0),
                err3(g(5).truncate(), model::aces_tonemap(c.col * 8.0)),
                (g(5).w - selected).abs(),
                (g(6).x - model::sward_light(c.lum, c.d)).abs(),
                {
                    let kept = sylva_plants::phenology::organ_kept((ci % 256) as u8, c.lum);
                    (g(6).y - kept as u8 as f32).abs()
                },
                // Relative to the size of the shaped point (factors reach 1e3).
                [false, true]
                    .map(|organ| {
                        let w = c.shape.warp(KNEE, c.p, c.n * 0.3, organ);
                        err3(g(7 + organ as usize).truncate(), w) / w.abs().max_element().max(1.0)
                    })
                    .into_iter()
                    .fold((g(8).w - c.shape.organ_scale()).abs() / c.shape.organ_scale().max(1.0), f32::max),
                {
                    let cc = cascade_config(config);
                    (g(9).x - map_weight(c.clip, cc.overlap)).abs()
                },
                {
                    let (cc, gd) = (cascade_config(config), g(10));
                    let far = cc.fars();
                    (0..4).map(|k| (gd[k] - depth_weight(c.depth, far[k], cc.overlap)).abs()).fold(0.0, f32::max)
                },
                {
                    let (gs, cpu) = (g(11), cascade_shares(c.weights));
                    (0..4).map(|k| (gs[k] - cpu[k]).abs()).fold(0.0, f32::max)
                },
            ];
            for (w, e) in worst.iter_mut().zip(e) {
                *w = w.max(e);
            }
        }
        eprintln!(
            "{}: worst {:?}",
            config.name,
            NAMES.iter().zip(worst).filter(|(n, _)| ["shade", "falloff_select"].contains(n)).collect::<Vec<_>>()
        );
        for (name, w) in NAMES.iter().zip(worst) {
            if w.is_nan() || w > 1e-5 {
                failures.push(format!("{}: {name}: max error {w} > 1e-5", config.name));
            }
        }
    }
    eprintln!("adapter {}; {} configurations × {} inputs", gpu.describe(), configs.len(), cases.len());
    assert!(configs.len() >= 25);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
