//! The atmosphere's WGSL twins (`shaders/atmosphere.wgsl`): the optical-depth table, the
//! sky-view table and the aerial-perspective volume the GPU makes agree with the CPU
//! reference's (`atmosphere::reference`), under a day sun and a twilight one.

use glam::{DVec3, Vec3};
use sylva_lighting::Gpu;
use sylva_lighting::atmosphere::Atmosphere;
use sylva_lighting::atmosphere::gpu::{AtmosphereTables, ViewKey};
use sylva_lighting::atmosphere::reference::Tables;

/// Largest error of `gpu` against `cpu`, relative to each texel with a floor of `floor`
/// times the table's largest value (f16 storage and the sampler's 8-bit weights).
fn worst(gpu: &[[f32; 4]], cpu: &[DVec3], floor: f64) -> f64 {
    assert_eq!(gpu.len(), cpu.len());
    let top = cpu.iter().map(|v| v.max_element()).fold(0.0, f64::max);
    let mut w: f64 = 0.0;
    for (g, c) in gpu.iter().zip(cpu) {
        for k in 0..3 {
            let (a, b) = (f64::from(g[k]), c[k]);
            assert!(a.is_finite(), "a GPU texel is not finite");
            w = w.max((a - b).abs() / b.abs().max(floor * top));
        }
    }
    w
}

#[test]
fn atmosphere_tables_match_their_cpu_twins() {
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let air = Atmosphere::default();
    let cpu = Tables::shared(air.coefficients());
    let mut tables = AtmosphereTables::new(&gpu.device);
    // Below the horizon the sky is light that grazed the planet through an optical depth of
    // 15 or more, where f32 against f64 moves a few per cent: texels under 3 % of the
    // table's brightest are held to that share of it.
    for (elevation, altitude_km, reach_km, floor) in [(25.0f32, 0.05f32, 2.0f32, 0.01), (-3.0, 0.4, 6.0, 0.03)] {
        let (s, c) = elevation.to_radians().sin_cos();
        let to_sun = Vec3::new(0.32 * c, s, -0.95 * c);
        let key = ViewKey { air, to_sun, altitude_km, reach_km };
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        assert!(tables.update(&gpu, &mut enc, key));
        gpu.queue.submit([enc.finish()]);
        let [transmittance, sky, scatter, transmit] = tables.read(&gpu).expect("readback");
        let mu_s = f64::from(key.to_sun.y);
        let h = f64::from(altitude_km);
        let t = worst(&transmittance, &cpu.transmittance.texels, 1e-3);
        assert!(t < 0.01, "optical depth: worst {t}");
        let s = worst(&sky, &cpu.sky_view(h, mu_s).texels, floor);
        assert!(s < 0.03, "sky view at sun {elevation}°: worst {s}");
        let (cs, ct) = cpu.aerial(h, mu_s, f64::from(reach_km));
        let (a, b) = (worst(&scatter, &cs.texels, floor), worst(&transmit, &ct.texels, 1e-3));
        assert!(a < 0.03 && b < 0.01, "aerial at sun {elevation}°: in-scattering {a}, transmittance {b}");
    }
}
