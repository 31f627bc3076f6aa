//! Hard cases of the CPU reference.

use super::*;

fn rgb8(r: u8, g: u8, b: u8) -> Vec3 {
    Vec3::new(r as f32, g as f32, b as f32) / 255.0
}

#[test]
fn translucency_table_of_the_paper() {
    let cases = [
        ((40, 110, 25), (185, 255, 25)),
        ((145, 30, 15), (255, 140, 15)),
        ((25, 35, 145), (80, 90, 255)),
        ((215, 220, 30), (250, 255, 30)),
    ];
    for ((r, g, b), want) in cases {
        let out = translucency(rgb8(r, g, b)) * 255.0;
        let got = (out.x.round() as u8, out.y.round() as u8, out.z.round() as u8);
        assert_eq!(got, want, "for ({r},{g},{b})");
    }
}

#[test]
fn translucency_edges() {
    assert_eq!(translucency(Vec3::ZERO), Vec3::new(1.0, 1.0, 0.0)); // tie → green
    assert_eq!(translucency(Vec3::ONE), Vec3::ONE);
    assert_eq!(translucency(Vec3::new(0.5, 0.2, 0.5)), Vec3::new(1.0, 0.7, 0.5)); // R/B tie → red
    assert_eq!(translucency(Vec3::new(f32::NAN, 2.0, -1.0)), Vec3::new(0.0, 1.0, 0.0));
}

#[test]
fn luminance_cases() {
    let c = Vec3::ZERO;
    let up = Vec3::Y;
    assert_eq!(luminance(c, c, 2.0, up), 0.5);
    assert!((luminance(Vec3::Y, c, 2.0, up) - 1.0).abs() < 1e-6);
    assert!((luminance(-Vec3::Y, c, 2.0, up) - 0.0).abs() < 1e-6);
    assert!((luminance(Vec3::new(0.0, 0.5, 0.0), c, 2.0, up * 7.0) - 0.75).abs() < 1e-6);
    assert!((luminance(Vec3::X, c, 2.0, up) - 0.5).abs() < 1e-6); // perpendicular
    assert_eq!(luminance(Vec3::new(0.0, 5.0, 0.0), c, 2.0, up), 1.0); // outside: clamped
    assert_eq!(luminance(Vec3::X, c, 0.0, up), 0.5);
    assert_eq!(luminance(Vec3::X, c, -1.0, up), 0.5);
    assert_eq!(luminance(Vec3::X, c, 2.0, Vec3::ZERO), 0.5);
    assert_eq!(luminance(Vec3::splat(f32::NAN), c, 2.0, up), 0.5);
}

#[test]
fn diffuse_and_visibility() {
    assert_eq!(wrap_diffuse(-1.0, 1.0), 0.0);
    assert_eq!(wrap_diffuse(0.0, 1.0), 0.5);
    assert_eq!(wrap_diffuse(1.0, 1.0), 1.0);
    assert_eq!(wrap_diffuse(-0.3, 0.0), 0.0);
    assert_eq!(wrap_diffuse(f32::NAN, 1.0), 0.0);
    assert_eq!(wrap_diffuse(0.5, -1.0), 0.5);
    assert_eq!(sun_visibility(1.0, 0.0), 1.0);
    assert_eq!(sun_visibility(0.0, 0.3), 0.3);
    assert!((sun_visibility(0.5, 0.5) - 0.75).abs() < 1e-7);
    assert_eq!(Falloff::Quadratic.apply(0.5), 0.25);
    assert_eq!(Falloff::Sqrt.apply(0.25), 0.5);
}

#[test]
fn alignment_and_specular() {
    assert_eq!(align_normal(Vec3::Z, Vec3::NEG_Z), Vec3::NEG_Z);
    assert_eq!(align_normal(Vec3::Z * 3.0, Vec3::Z), Vec3::Z);
    assert_eq!(align_normal(Vec3::ZERO, Vec3::Z), Vec3::Y);
    assert_eq!(phong_specular(Vec3::Y, Vec3::Y, Vec3::Y, 20.0), 1.0);
    assert_eq!(phong_specular(Vec3::Y, Vec3::NEG_Y, Vec3::Y, 20.0), 0.0);
    assert_eq!(phong_specular(Vec3::ZERO, Vec3::Y, Vec3::Y, 20.0), 0.0);
}

#[test]
fn shade_hard_cases_are_finite() {
    let p = ShadeParams {
        effects: Effects::ALL,
        ambient: Vec3::splat(0.3),
        sun: Vec3::ONE,
        shift: 1.0,
        specular: 0.3,
        shininess: 20.0,
        transmission: 0.6,
        falloff: Falloff::Sqrt,
        fit: None,
        two_sided: true,
    };
    let dirs = [Vec3::ZERO, Vec3::Y, Vec3::X, Vec3::NEG_Y, Vec3::new(1.0, 1e-8, 0.0), Vec3::splat(f32::NAN)];
    for &n in &dirs {
        for &l in &dirs {
            for &v in &dirs {
                let i = ShadeInput {
                    albedo: Vec3::new(0.2, 0.5, 0.1),
                    normal: n,
                    to_sun: l,
                    to_eye: v,
                    shadow: 0.0,
                    lum: 0.5,
                };
                let c = shade(&p, &i);
                assert!(c.is_finite() && c.min_element() >= 0.0, "{n:?} {l:?} {v:?} -> {c:?}");
                // Never black: ambient remains.
                assert!(c.max_element() > 0.0);
            }
        }
    }
    // Sun below the horizon: ambient only.
    let i = ShadeInput {
        albedo: Vec3::ONE,
        normal: Vec3::Y,
        to_sun: Vec3::new(1.0, -0.1, 0.0),
        to_eye: Vec3::Y,
        shadow: 1.0,
        lum: 1.0,
    };
    assert_eq!(shade(&p, &i), Vec3::splat(0.3));
}

#[test]
fn tone_curve_is_monotone_and_bounded() {
    let mut last = -1.0;
    for i in 0..2000 {
        let x = i as f32 * 0.01;
        let y = aces_tonemap(Vec3::splat(x)).x;
        assert!((0.0..=1.0).contains(&y) && y >= last);
        last = y;
    }
    assert_eq!(
        aces_tonemap(Vec3::new(f32::NAN, -1.0, f32::INFINITY)),
        Vec3::new(0.0, 0.0, aces_tonemap(Vec3::splat(6.0e4)).z)
    );
    assert!((aces_tonemap(Vec3::splat(0.18)).x - 0.267).abs() < 0.01);
}

#[test]
fn effects_parse() {
    assert_eq!(Effects::parse("all").unwrap(), Effects::ALL);
    assert_eq!(Effects::parse("ambient,diffuse,specular").unwrap(), Effects::PHONG);
    assert!(Effects::parse("ambient,glow").is_err());
    assert_eq!(Effects::ALL.bits(), 0x1ff);
}
