//! Shadow fits against the slices they must hold, for hard cameras and suns.

use super::*;

#[test]
fn fitted_volume_contains_the_view_slice_and_reaches_toward_the_sun() {
    let cam = Camera {
        eye: Vec3::new(1.0e5, 2.0, -3.0e4),
        target: Vec3::new(1.0e5 + 10.0, 2.0, -3.0e4),
        fov_y_deg: 60.0,
        aspect: 16.0 / 9.0,
        near: 0.1,
        far: 500.0,
    };
    let l = Vec3::new(0.3, 0.5, 0.2).normalize();
    let (center, radius) = slice_sphere(&cam, cam.near, 80.0);
    let fit = fit_around(cam.eye, center, radius, l, 100.0, 2048);
    // A point 40 m ahead is inside; the same point lifted 60 m toward the sun too.
    let p = cam.eye + cam.forward() * 40.0;
    assert!(fit.frustum.intersects_sphere(p, 0.0));
    assert!(fit.frustum.intersects_sphere(p + l * 60.0, 0.0));
    // Behind the slice, away from the sun: outside.
    assert!(!fit.frustum.intersects_sphere(p - l * 200.0, 0.0));
    let clip = fit.view_proj_rel * (p - cam.eye).extend(1.0);
    assert!(clip.x.abs() <= 1.0 && clip.y.abs() <= 1.0 && (0.0..=1.0).contains(&clip.z));
    // Depth grows away from the sun (the casters' occlusion orders by it, nearest the
    // sun first), and the map is orthographic (w = 1).
    let lifted = fit.view_proj_rel * (p + l * 20.0 - cam.eye).extend(1.0);
    assert!(lifted.z < clip.z, "{} !< {}", lifted.z, clip.z);
    assert!((clip.w - 1.0).abs() < 1e-6);
}

fn camera() -> Camera {
    Camera {
        eye: Vec3::new(1.0e5, 2.0, -3.0e4),
        target: Vec3::new(1.0e5 + 10.0, 1.0, -3.0e4 + 4.0),
        fov_y_deg: 60.0,
        aspect: 16.0 / 9.0,
        near: 0.1,
        far: 600.0,
    }
}

/// Every cascade's fit holds the eight corners of its slice of the view (computed here
/// from the camera, not by the fit's own code) inside its clip volume.
#[test]
fn each_cascade_fit_contains_its_slice() {
    let cam = camera();
    let l = Vec3::new(-0.4, 0.35, 0.5).normalize();
    let c = crate::CascadeConfig::default();
    let (nears, fars) = (c.nears(cam.near), c.fars());
    let f = cam.forward();
    let (right, up) = right_up(f);
    let ty = (cam.fov_y_deg.to_radians() * 0.5).tan();
    for k in 0..4 {
        let (center, radius) = slice_sphere(&cam, nears[k], fars[k]);
        let fit = fit_around(cam.eye, center, radius, l, 100.0, 2048);
        for d in [nears[k], fars[k]] {
            for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                let p = f * d + right * (sx * ty * cam.aspect * d) + up * (sy * ty * d);
                let clip = fit.view_proj_rel * p.extend(1.0);
                assert!(
                    clip.x.abs() <= 1.0 && clip.y.abs() <= 1.0 && (0.0..=1.0).contains(&clip.z),
                    "cascade {k}: corner at depth {d} outside its map: {clip}"
                );
            }
        }
        assert!((fit.texel_world - 2.0 * radius / 2048.0).abs() < 1e-6);
    }
}

/// The receivers' sphere holds every point of the slice between the heights (sampled
/// here on a grid through the slice, not from the corners the fit uses), is smaller
/// than the whole slice's for a level walker, the same whichever way the walker faces,
/// and falls back to the whole slice's when the heights miss the slice.
#[test]
fn receiver_sphere_holds_the_slice_between_the_heights() {
    let cam = camera();
    let heights = (cam.eye.y - 25.0, cam.eye.y + 40.0);
    let f = cam.forward();
    let (right, up) = right_up(f);
    let ty = (cam.fov_y_deg.to_radians() * 0.5).tan();
    let tx = ty * cam.aspect;
    for (near, far) in [(0.1, 10.0), (10.0, 39.0), (39.0, 153.0), (153.0, 600.0)] {
        let (c, r) = receiver_sphere(&cam, near, far, heights);
        let (_, plain) = slice_sphere(&cam, near, far);
        assert!(r < plain * 0.97 || near < 1.0, "{near}–{far} m: {r} against {plain}");
        let mut held = 0;
        for i in 0..=8 {
            let d = near + (far - near) * i as f32 / 8.0;
            for (sx, sy) in (0..=10).flat_map(|a| (0..=10).map(move |b| (a as f32 / 5.0 - 1.0, b as f32 / 5.0 - 1.0))) {
                let p = f * d + right * (sx * tx * d) + up * (sy * ty * d);
                if (heights.0..=heights.1).contains(&(p.y + cam.eye.y)) {
                    assert!(p.distance(c) <= r * (1.0 + 1e-4), "{near}–{far} m: {p} outside ({c}, {r})");
                    held += 1;
                }
            }
        }
        assert!(held > 0);
        // Facing the other way along the ground: the same radius.
        let back = Camera { target: cam.eye * 2.0 - cam.target, ..cam };
        let back = Camera { target: Vec3::new(back.target.x, cam.target.y, back.target.z), ..back };
        assert!((receiver_sphere(&back, near, far, heights).1 - r).abs() < r * 1e-3);
    }
    // The eye-centred sphere holds the slice's part turned to any heading.
    for (near, far) in [(10.0, 39.0), (153.0, 600.0)] {
        let points = receiver_points(&cam, near, far, heights).unwrap();
        let (c, r) = turning_sphere(&points);
        assert!(r >= receiver_sphere(&cam, near, far, heights).1);
        for a in 0..16 {
            let turn = glam::Quat::from_rotation_y(a as f32 / 16.0 * std::f32::consts::TAU);
            assert!(points.iter().all(|&p| (turn * p).distance(c) <= r), "{near}–{far} m turned {a}/16");
        }
    }
    // The swept sphere holds the part at every heading of its turn (sampled finer than it
    // samples), is smaller than the eye-centred one for a short turn, and is it from
    // half a turn on.
    for (near, far) in [(10.0, 39.0), (153.0, 600.0)] {
        let points = receiver_points(&cam, near, far, heights).unwrap();
        for angle in [0.0f32, 0.3, -0.5, 1.2, 3.5] {
            let (c, r) = sweep_sphere(&points, angle);
            for a in 0..=97 {
                let turn = glam::Quat::from_rotation_y(angle * a as f32 / 97.0);
                assert!(
                    points.iter().all(|&p| (turn * p).distance(c) <= r),
                    "{near}–{far} m swept {angle} rad, {a}/97"
                );
            }
            let around = turning_sphere(&points).1;
            if angle.abs() <= 0.5 {
                assert!(r < around * 0.9, "{near}–{far} m swept {angle}: {r} against {around}");
            } else if angle.abs() >= std::f32::consts::PI {
                assert_eq!(r, around);
            }
        }
    }
    // Heights far above the view: the whole slice's sphere.
    let sky = (cam.eye.y + 5000.0, cam.eye.y + 6000.0);
    assert_eq!(receiver_sphere(&cam, 153.0, 600.0, sky), slice_sphere(&cam, 153.0, 600.0));
}

/// The rectangle a slice covers seen from the sun holds every corner of the slice in
/// a map fitted to it, in fewer texels than the square around the slice's sphere, on
/// the same texel grid as that square.
#[test]
fn a_rectangle_fit_holds_its_slice_in_fewer_texels() {
    let cam = camera();
    for l in [Vec3::new(0.3, 0.5, 0.2), Vec3::new(-0.57, 0.14, 0.81), Vec3::new(0.0, 1.0, 0.0)] {
        let l = l.normalize();
        let points = slice_points(&cam, 0.1, 10.0, Some((-5.0, 35.0)));
        let (sphere_center, radius) = receiver_sphere(&cam, 0.1, 10.0, (-5.0, 35.0));
        let (center, half) = light_rect(&points, l);
        let texel = 0.02;
        // Even sides: a map's edges then lie on the texel grid its centre snaps to.
        let even = |v: f32| (v * 0.5).ceil() * 2.0;
        let texels = UVec2::new(even(2.0 * half.x / texel) as u32, even(2.0 * half.y / texel) as u32) + 2;
        let fit = fit_rect(cam.eye, center, texel, texels, radius, l, 100.0);
        for p in &points {
            let c = fit.view_proj_rel.project_point3(*p);
            assert!(c.x.abs() <= 1.0 && c.y.abs() <= 1.0 && (0.0..=1.0).contains(&c.z), "{l}: {p} at {c}");
        }
        let square = even(2.0 * radius / texel);
        let share = (texels.x * texels.y) as f32 / (square * square);
        assert!(share < 0.85, "{l}: the rectangle takes {share:.2} of the square's texels");
        // Both grids snap to whole texels in the light's world-fixed axes.
        let sq = fit_texels(cam.eye, sphere_center, texel, square as u32, l, 100.0);
        let p = points[0];
        let grid = |f: &LightFit, n: Vec2| (f.view_proj_rel.project_point3(p).truncate() * 0.5 + 0.5) * n;
        let shift = grid(&fit, texels.as_vec2()) - grid(&sq, Vec2::splat(square));
        assert!((shift - shift.round()).abs().max_element() < 0.05, "{l}: grids {shift} texels apart");
    }
}

/// The map's texel grid is fixed in the world: wherever the eye moves (within a texel or
/// many), a world point falls at the same fraction of a texel, so a static scene's map
/// holds the same depths, shifted by whole texels, and its shadows do not shimmer.
#[test]
fn texel_snapping_holds_the_grid_while_the_eye_moves() {
    // Near the origin, so that sub-texel moves of the eye are representable in f32.
    let cam = Camera { eye: Vec3::new(12.5, 2.0, -30.0), target: Vec3::new(22.5, 1.0, -26.0), ..camera() };
    let l = Vec3::new(0.3, 0.6, -0.2).normalize();
    let size = 2048u32;
    let (center, radius) = slice_sphere(&cam, 0.1, 12.0);
    let texel = 2.0 * radius / size as f32;
    let at = |eye: Vec3| fit_texels(eye, center, texel, size, l, 50.0);
    let world = [cam.eye + Vec3::new(3.0, -1.0, 2.0), cam.eye + Vec3::new(-4.5, 0.5, 7.25)];
    let a = at(cam.eye);
    for delta in [
        Vec3::new(texel * 0.1, 0.0, 0.0),
        Vec3::new(0.0, texel * 0.3, texel * 0.2),
        Vec3::new(texel * 0.45, texel * 0.45, -texel * 0.45),
        Vec3::new(0.37, 0.0, -0.81),
    ] {
        let b = at(cam.eye + delta);
        for p in world {
            let uv = |fit: &LightFit, eye: Vec3| {
                let c = fit.view_proj_rel * (p - eye).extend(1.0);
                (c.truncate().truncate() * 0.5 + 0.5) * size as f32
            };
            let (ta, tb) = (uv(&a, cam.eye), uv(&b, cam.eye + delta));
            let shift = tb - ta;
            assert!(
                (shift - shift.round()).abs().max_element() < 2e-2,
                "moving {delta} shifts the grid by {shift} texels"
            );
            if delta.length() < texel * 0.5 {
                assert!(shift.abs().max_element() <= 1.0 + 2e-2, "a small move shifted {shift} texels");
            }
        }
    }
}
