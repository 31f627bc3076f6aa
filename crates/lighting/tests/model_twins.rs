//! The WGSL twins of the lighting model, run on the GPU over thousands of random and hard
//! inputs, agree with the CPU reference to 1e-5.

use glam::{Vec3, Vec4};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sylva_lighting::model::{self, Effects, Falloff, ShadeInput, ShadeParams};
use sylva_lighting::{Gpu, shaders};
use wgpu::util::DeviceExt;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct EvalInput([[f32; 4]; 6]);

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuParams {
    effects: u32,
    two_sided: u32,
    falloff: u32,
    _pad0: u32,
    ambient: [f32; 3],
    shift: f32,
    sun: [f32; 3],
    specular: f32,
    shininess: f32,
    transmission: f32,
    _pad1: [f32; 2],
    fit: [f32; 4],
}

struct Case {
    p: Vec3,
    d: f32,
    c: Vec3,
    ndl: f32,
    l: Vec3,
    shift: f32,
    n: Vec3,
    shadow: f32,
    v: Vec3,
    lum: f32,
    col: Vec3,
    shin: f32,
}

fn cases() -> Vec<Case> {
    let mut rng = Pcg64Mcg::seed_from_u64(42);
    let v3 = |rng: &mut Pcg64Mcg, s: f32| {
        Vec3::new(rng.random_range(-s..s), rng.random_range(-s..s), rng.random_range(-s..s))
    };
    let hard_dirs = [
        Vec3::ZERO,
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::X,
        Vec3::new(1.0, 1e-7, 0.0),
        Vec3::new(0.0, 1e-3, 1.0),
        Vec3::splat(3.0),
    ];
    let hard_cols = [
        Vec3::ZERO,
        Vec3::ONE,
        Vec3::new(0.5, 0.5, 0.2),
        Vec3::new(0.3, 0.2, 0.3),
        Vec3::new(0.2, 0.4, 0.4),
        Vec3::new(1.2, -0.1, 0.5),
    ];
    let mut out = Vec::new();
    for i in 0..4096 {
        let hard = i % 4 == 0;
        let pick = |rng: &mut Pcg64Mcg, a: &[Vec3]| a[rng.random_range(0..a.len())];
        let (n, l, v) = if hard {
            (pick(&mut rng, &hard_dirs), pick(&mut rng, &hard_dirs), pick(&mut rng, &hard_dirs))
        } else {
            (v3(&mut rng, 1.0), v3(&mut rng, 1.0), v3(&mut rng, 1.0))
        };
        let c = v3(&mut rng, 5.0);
        let p = if hard && i % 8 == 0 { c } else { c + v3(&mut rng, 4.0) };
        let d = if hard { [0.0, -1.0, 1e-6, 8.0][i / 4 % 4] } else { rng.random_range(0.1..10.0) };
        out.push(Case {
            p,
            d,
            c,
            ndl: if hard { [-1.0, 0.0, 1.0, 1e-7][i / 4 % 4] } else { rng.random_range(-1.0..1.0) },
            l,
            shift: if hard { [0.0, 1.0, -0.5, 4.0][i / 4 % 4] } else { rng.random_range(0.0..2.0) },
            n,
            shadow: if hard { [0.0, 1.0, 0.5, 1.0][i / 4 % 4] } else { rng.random_range(0.0..1.0) },
            v,
            lum: if hard { [0.0, 1.0, 0.25, 0.5][i / 4 % 4] } else { rng.random_range(0.0..1.0) },
            col: if hard { pick(&mut rng, &hard_cols) } else { Vec3::new(rng.random(), rng.random(), rng.random()) },
            shin: if hard { [0.5, 1.0, 64.0, 200.0][i / 4 % 4] } else { rng.random_range(1.0..64.0) },
        });
    }
    out
}

#[test]
fn wgsl_model_matches_cpu_reference() {
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let cases = cases();
    let params = ShadeParams {
        effects: Effects::ALL,
        ambient: Vec3::new(0.3, 0.32, 0.4),
        sun: Vec3::new(1.0, 0.9, 0.8),
        shift: 1.0,
        specular: 0.3,
        shininess: 20.0,
        transmission: 0.6,
        falloff: Falloff::Sqrt,
        fit: None,
        two_sided: true,
    };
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
            ])
        })
        .collect();
    let gp = GpuParams {
        effects: params.effects.bits(),
        two_sided: 1,
        falloff: params.falloff.index(),
        _pad0: 0,
        ambient: params.ambient.to_array(),
        shift: params.shift,
        sun: params.sun.to_array(),
        specular: params.specular,
        shininess: params.shininess,
        transmission: params.transmission,
        _pad1: [0.0; 2],
        fit: [1.7, 0.9, 0.05, 0.0],
    };
    let dev = &gpu.device;
    let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("model_eval"),
        source: wgpu::ShaderSource::Wgsl(shaders::MODEL_EVAL.into()),
    });
    let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("model_eval"),
        layout: None,
        module: &module,
        entry_point: Some("eval_model"),
        compilation_options: Default::default(),
        cache: None,
    });
    let input_buf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&inputs),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let out_size = (cases.len() * 96) as u64;
    let out_buf = dev.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: out_size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let read_buf = dev.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: out_size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let param_buf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::bytes_of(&gp),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let sky = sylva_lighting::sky::SkyModel {
        zenith: Vec3::new(0.2, 0.4, 0.9),
        horizon: Vec3::new(0.7, 0.75, 0.85),
        ground: Vec3::new(0.1, 0.12, 0.05),
        to_sun: Vec3::new(0.3, 0.5, -0.2),
        glow: Vec3::splat(0.7),
    }
    .sh();
    let sh_data: Vec<[f32; 4]> = sky.c.iter().map(|c| c.extend(0.0).to_array()).collect();
    let sh_buf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&sh_data),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: input_buf.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: out_buf.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: param_buf.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 3, resource: sh_buf.as_entire_binding() },
        ],
    });
    let mut enc = dev.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups((cases.len() as u32).div_ceil(64), 1, 1);
    }
    enc.copy_buffer_to_buffer(&out_buf, 0, &read_buf, 0, out_size);
    gpu.queue.submit([enc.finish()]);
    let bytes = gpu.map_read(&read_buf).unwrap();
    let out: &[[f32; 24]] = bytemuck::cast_slice(&bytes);

    let mut worst = [0.0f32; 11];
    let names = [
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
    ];
    assert_eq!(names.len(), worst.len());
    for (c, o) in cases.iter().zip(out) {
        let g = |k: usize| Vec4::from_slice(&o[k * 4..k * 4 + 4]);
        let err3 = |a: Vec3, b: Vec3| (a - b).abs().max_element();
        let mut e = vec![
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
            err3(
                g(3).truncate(),
                model::shade(
                    &params,
                    &ShadeInput { albedo: c.col, normal: c.n, to_sun: c.l, to_eye: c.v, shadow: c.shadow, lum: c.lum },
                ),
            ),
            (g(4).x - model::fitted_falloff(c.lum, 1.7, 0.9, 0.05)).abs(),
            // Irradiance is up to ~π·radiance: compare relative to its size.
            err3(Vec3::new(g(4).y, g(4).z, g(4).w), sky.irradiance(c.n)) / sky.irradiance(c.n).max_element().max(1.0),
        ];
        e.push(err3(g(5).truncate(), model::aces_tonemap(c.col * 8.0)));
        for k in 0..11 {
            worst[k] = worst[k].max(e[k]);
        }
    }
    eprintln!("adapter {}; worst errors: {:?}", gpu.describe(), names.iter().zip(worst).collect::<Vec<_>>());
    for (name, w) in names.iter().zip(worst) {
        assert!(w <= 1e-5, "{name}: max abs error {w} > 1e-5");
    }
}
