use super::reference::{Tables, sky_from_view};
use super::truth::Truth;
use super::*;

#[test]
#[ignore]
fn experiment_tables_against_truth() {
    let air = Atmosphere::default();
    let c = air.coefficients();
    let t0 = std::time::Instant::now();
    let tables = Tables::new(c);
    eprintln!("tables {:?}", t0.elapsed());
    let truth = Truth::new(c, 256);
    for el_s in [-4.0f64, -2.0, 0.0, 2.0, 5.0, 10.0, 20.0, 40.0, 60.0, 90.0] {
        let mu_s = el_s.to_radians().sin();
        let t1 = std::time::Instant::now();
        let view = tables.sky_view(0.0, mu_s);
        let tv = t1.elapsed();
        let t2 = std::time::Instant::now();
        let mut worst: f64 = 0.0;
        let mut sum = 0.0;
        let n = 24;
        for i in 0..n {
            let e = (i % 6) as f64 / 6.0 * 80f64.to_radians() + 0.02;
            let az = (i / 6) as f64 / 3.0 * std::f64::consts::PI;
            let a = sky_from_view(&view, &c, 0.0, mu_s, e, az);
            let b = truth.radiance(0.0, mu_s, e, az, i as u64);
            let err = ((a - b) / b).abs().max_element();
            worst = worst.max(err);
            sum += err;
            if err > 0.03 {
                eprintln!(
                    "  el {:.1} az {:.0}: table {:?} truth {:?} err {:.3}",
                    e.to_degrees(),
                    az.to_degrees(),
                    a,
                    b,
                    err
                );
            }
        }
        eprintln!(
            "sun {el_s}: mean {:.4} worst {:.4} (view {:?}, truth {:?})",
            sum / n as f64,
            worst,
            tv,
            t2.elapsed()
        );
    }
}

#[test]
#[ignore]
fn experiment_split() {
    let vis: f64 = std::env::var("VIS").map(|v| v.parse().unwrap()).unwrap_or(40.0);
    let c = Atmosphere::from_visibility_km(vis, 0.2).coefficients();
    let tables = Tables::new(c);
    let truth = Truth::new(c, 512);
    for el_s in [-2.0f64, 2.0, 5.0, 10.0] {
        let mu_s = el_s.to_radians().sin();
        for (e, az) in [(0.4f64, 2.0f64), (1.2, 3.0), (0.05, 1.0), (0.02, 0.2), (0.1, 3.1)] {
            let r = BOTTOM_RADIUS + 1e-4;
            let (mu, nu) = reference::direction_cosines(e, az, mu_s);
            let (len, ground) = ray_length(r, mu);
            let g = tables.gather(r, mu, mu_s, nu, len, ground, 64, tables.multiple.as_ref());
            let ss_table = g.rayleigh * rayleigh_phase(nu) + g.mie * mie_phase(c.mie_g, nu);
            let p = glam::DVec3::new(0.0, r, 0.0);
            let sun = glam::DVec3::new((1.0 - mu_s * mu_s).sqrt(), mu_s, 0.0);
            let d = glam::DVec3::new(e.cos() * az.cos(), e.sin(), e.cos() * az.sin());
            let (ss_truth, _) = truth.single(p, d, sun);
            let all = truth.radiance(0.0, mu_s, e, az, 3);
            let all2 = truth.radiance(0.0, mu_s, e, az, 4);
            eprintln!("noise {:?}", (all - all2) / all);
            eprintln!(
                "sun {el_s} e {e} az {az}: ss table {:?} truth {:?}; ms table {:?} truth {:?}",
                ss_table,
                ss_truth,
                g.multiple,
                all - ss_truth
            );
        }
    }
}

#[test]
#[ignore]
fn experiment_convergence() {
    use super::multiple::Grid;
    let c = Atmosphere::default().coefficients();
    let t0 = std::time::Instant::now();
    let tables = Tables::new(c);
    eprintln!("tables {:?}", t0.elapsed());
    let dims: Vec<usize> =
        std::env::var("FINE").unwrap_or("24,48,48,16".into()).split(',').map(|v| v.parse().unwrap()).collect();
    let orders: usize = std::env::var("ORDERS").map(|v| v.parse().unwrap()).unwrap_or(10);
    let grid = Grid { dims: [dims[0], dims[1], dims[2], dims[3]], orders, steps: 48 };
    let t0 = std::time::Instant::now();
    let fine = Tables::transmittance_only(c).with_multiple_on(grid);
    eprintln!("fine {:?}", t0.elapsed());
    let truth = Truth::new(c, 1);
    for el_s in [-4.0f64, -2.0, 0.0, 2.0, 5.0, 10.0, 20.0, 40.0, 60.0, 90.0] {
        let mu_s = el_s.to_radians().sin();
        let view = tables.sky_view(0.0, mu_s);
        let (mut worst, mut sum, mut n, mut within) = (0.0f64, 0.0, 0, 0);
        for i in 0..60 {
            let e = ((i % 10) as f64 + 0.5) / 10.0 * 88f64.to_radians() + 0.005;
            let az = ((i / 10) as f64 + 0.5) / 6.0 * std::f64::consts::PI;
            let a = sky_from_view(&view, &c, 0.0, mu_s, e, az);
            let r = BOTTOM_RADIUS + 1e-4;
            let (mu, nu) = reference::direction_cosines(e, az, mu_s);
            let (len, ground) = ray_length(r, mu);
            let g = fine.gather(r, mu, mu_s, nu, len, ground, 256, fine.multiple.as_ref());
            let p = glam::DVec3::new(0.0, r, 0.0);
            let sun = glam::DVec3::new((1.0 - mu_s * mu_s).sqrt(), mu_s, 0.0);
            let d = glam::DVec3::new(e.cos() * az.cos(), e.sin(), e.cos() * az.sin());
            let (ss, _) = truth.single(p, d, sun);
            let b = ss + g.multiple;
            let err = ((a - b) / b).abs().max_element();
            worst = worst.max(err);
            sum += err;
            n += 1;
            if err <= 0.03 {
                within += 1;
            }
            if err > 0.06 && std::env::var("SHOW").is_ok() {
                eprintln!(
                    "  el {:.1} az {:.0}: table {:?} fine {:?} err {:.3}",
                    e.to_degrees(),
                    az.to_degrees(),
                    a,
                    b,
                    err
                );
            }
        }
        eprintln!("sun {el_s}: mean {:.4} worst {:.4} within3% {within}/{n}", sum / n as f64, worst);
    }
}

#[test]
#[ignore]
fn experiment_mc_vs_fine() {
    use super::multiple::Grid;
    let c = Atmosphere::default().coefficients();
    let grid = Grid { dims: [24, 48, 48, 16], orders: 10, steps: 48 };
    let fine = Tables::transmittance_only(c).with_multiple_on(grid);
    let paths: u32 = std::env::var("PATHS").map(|v| v.parse().unwrap()).unwrap_or(4096);
    let truth = Truth::new(c, paths);
    for el_s in [2.0f64, 20.0] {
        let mu_s = el_s.to_radians().sin();
        for (e, az) in [(0.4f64, 2.0f64), (1.2, 3.0), (0.05, 1.0), (0.1, 3.1)] {
            let r = BOTTOM_RADIUS + 1e-4;
            let (mu, nu) = reference::direction_cosines(e, az, mu_s);
            let (len, ground) = ray_length(r, mu);
            let g = fine.gather(r, mu, mu_s, nu, len, ground, 256, fine.multiple.as_ref());
            let p = glam::DVec3::new(0.0, r, 0.0);
            let sun = glam::DVec3::new((1.0 - mu_s * mu_s).sqrt(), mu_s, 0.0);
            let d = glam::DVec3::new(e.cos() * az.cos(), e.sin(), e.cos() * az.sin());
            let (ss, _) = truth.single(p, d, sun);
            let a = truth.radiance(0.0, mu_s, e, az, 11) - ss;
            let b = truth.radiance(0.0, mu_s, e, az, 12) - ss;
            eprintln!(
                "sun {el_s} e {e} az {az}: fine ms {:?} mc {:?} mc2 {:?} rel {:?}",
                g.multiple,
                a,
                b,
                (g.multiple - 0.5 * (a + b)) / (ss + g.multiple)
            );
        }
    }
}
