//! The wind's WGSL twin (`shaders/wind.wgsl`) agrees with its CPU reference
//! (`sylva_lighting::wind`): the gust field, the speed, a plant's lean and frequency, its sway,
//! a vertex's displacement and flutter (leaves and stems, at the base, the top, beyond the
//! height, far from the origin) and a blade's lean, over calm, breezes, a storm and long times.

use glam::{Vec2, Vec3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sylva_lighting::gpu_types::FrameUniform;
use sylva_lighting::wind::{self, PlantSway, WindState};
use sylva_lighting::{Gpu, shaders};
use sylva_population::Wind;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct WindInput([[f32; 4]; 4]);

#[test]
fn wgsl_wind_matches_cpu_reference() {
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let module = shaders::WIND_EVAL.module(&gpu.device);
    let pipeline = gpu.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("wind_eval"),
        layout: None,
        module: &module,
        entry_point: Some("eval_wind"),
        compilation_options: Default::default(),
        cache: None,
    });
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    let mut cases = Vec::new();
    for i in 0..3000 {
        let height = if i % 7 == 0 { rng.random_range(0.2..1.0) } else { rng.random_range(2.0..35.0) };
        let stem = match i % 5 {
            0 => 0.0,
            1 => rng.random_range(0.005..0.05),
            _ => rng.random_range(0.05..1.2),
        };
        let base =
            Vec3::new(rng.random_range(-300.0..300.0), rng.random_range(-5.0..5.0), rng.random_range(-300.0..300.0));
        let crown = height * rng.random_range(0.2..0.8);
        let sphere = (base + Vec3::Y * (height - 0.5 * crown)).extend(crown);
        let a = base
            + Vec3::new(rng.random_range(-4.0..4.0), rng.random_range(0.0..1.4) * height, rng.random_range(-4.0..4.0));
        let p = match i % 4 {
            0 => a,
            1 => base,
            _ => a + Vec3::new(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1)),
        };
        let organ = i % 3 != 0;
        cases.push((p, a, sphere, base, stem, organ));
    }
    let inputs: Vec<WindInput> = cases
        .iter()
        .map(|(p, a, sphere, base, stem, organ)| {
            WindInput([
                p.extend(*organ as u32 as f32).to_array(),
                a.extend(*stem).to_array(),
                sphere.to_array(),
                base.extend(0.0).to_array(),
            ])
        })
        .collect();
    let mut worst = [0.0f32; 4];
    let eye = Vec3::new(1234.5, 80.0, -8765.25);
    for (speed, gustiness, time) in
        [(0.0, 0.5, 3.0), (2.0, 0.2, 0.0), (6.0, 0.5, 1.7), (6.0, 1.0, 600.3), (25.0, 0.8, 33.0)]
    {
        let w = WindState::new(Wind::with_gusts(speed, 240.0, gustiness).unwrap(), time);
        let mut frame: FrameUniform = bytemuck::Zeroable::zeroed();
        [frame.wind, frame.wind_clock] = w.rows(eye);
        let out = super::dispatch(
            &gpu,
            &pipeline,
            bytemuck::cast_slice(&inputs),
            inputs.len(),
            12,
            &[bytemuck::bytes_of(&frame)],
        );
        for ((p, a, sphere, base, stem, organ), g) in cases.iter().zip(out.chunks_exact(12)) {
            let plant = PlantSway {
                base: *base,
                world: Vec2::new(base.x + eye.x, base.z + eye.z),
                height: (sphere.y + 0.5 * sphere.w - base.y).max(0.05),
                stem: *stem,
                crown: sphere.w,
            };
            let (moved, angle) = wind::displace(&w, &plant, *p, *a, *organ);
            let s = wind::speed_at(&w, plant.world);
            let sway = wind::sway(&w, &plant);
            let lean = wind::blade_lean(&w, Vec2::new(p.x + eye.x, p.z + eye.z));
            let scale = (moved - *p).length().max(0.01);
            let errs = [
                (Vec3::new(g[0], g[1], g[2]) - moved).length() / scale,
                (g[3] - angle).abs(),
                ((g[4] - wind::gust(&w, plant.world)).abs()).max((g[5] - s).abs() / s.max(1.0)),
                ((g[6] - wind::lean(&plant, s)).abs() / wind::lean(&plant, s).max(0.01))
                    .max((g[7] - wind::frequency(&plant)).abs())
                    .max((Vec2::new(g[8], g[9]) - sway).length() / sway.length().max(0.01))
                    .max((Vec2::new(g[10], g[11]) - lean).length()),
            ];
            for (w, e) in worst.iter_mut().zip(errs) {
                assert!(e.is_finite(), "NaN at {p} (anchor {a}, stem {stem}): GPU {g:?}");
                *w = w.max(e);
            }
        }
    }
    eprintln!("wind: worst differences (displacement, flutter, field, plant) {worst:?}");
    assert!(worst[0] < 2e-2, "displacement {worst:?}");
    assert!(worst[1] < 2e-3 && worst[2] < 2e-3 && worst[3] < 2e-2, "{worst:?}");
}
