//! Fitting the sun's orthographic shadow map to the part of the view that needs shadows.

use glam::{DVec3, Mat4, Vec3};
use sylva_population::{Camera, Frustum, right_up, up_hint};

/// The sun's shadow projection for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightFit {
    /// Camera-relative world position → shadow clip space.
    pub view_proj_rel: Mat4,
    /// The same volume in world space, for culling shadow casters.
    pub frustum: Frustum,
    /// Size of one shadow-map texel in metres.
    pub texel_world: f32,
}

impl LightFit {
    /// The same map seen from another eye (`delta` = new eye − the eye it was fitted at):
    /// positions relative to the new eye map to the same shadow-map texels.
    pub fn moved(&self, delta: Vec3) -> LightFit {
        LightFit { view_proj_rel: self.view_proj_rel * Mat4::from_translation(delta), ..*self }
    }
}

/// Fits a shadow map of `map_size`² texels around the view slice from the near plane to
/// `distance` metres; the volume reaches `reach` metres further toward the sun so that casters
/// outside the view still shadow it. The centre snaps to whole texels in world space, so the
/// shadows do not shimmer as the camera moves.
pub fn fit(camera: &Camera, to_sun: Vec3, distance: f32, reach: f32, map_size: u32) -> LightFit {
    let l = to_sun.normalize_or(Vec3::Y);
    let (center, radius) = view_slice_sphere(camera, distance);
    fit_around(camera.eye, center, radius, l, reach, map_size)
}

/// The bounding sphere (centre relative to the eye, radius) of the view slice from the near
/// plane to `distance` metres: what a map fitted to the view covers.
pub fn view_slice_sphere(camera: &Camera, distance: f32) -> (Vec3, f32) {
    let far = camera.far.min(distance).max(camera.near * 2.0);
    let f = camera.forward();
    let (right, up) = right_up(f);
    let ty = (camera.fov_y_deg.to_radians() * 0.5).tan();
    let tx = ty * camera.aspect;
    let mut corners = Vec::with_capacity(8);
    for d in [camera.near, far] {
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
            corners.push(f * d + right * (sx * tx * d) + up * (sy * ty * d));
        }
    }
    // A bounding sphere keeps the map's size fixed as the view turns (no shimmering).
    let center = corners.iter().copied().sum::<Vec3>() / 8.0;
    let radius = corners.iter().map(|c| c.distance(center)).fold(0.0, f32::max).max(1e-3);
    (center, radius)
}

/// Fits a shadow map of `map_size`² texels around the sphere (`center`, relative to `eye`;
/// `radius`), reaching `reach` metres further toward the sun `l` (unit). The centre snaps
/// to whole texels in world-fixed light space.
pub fn fit_around(eye: Vec3, center: Vec3, radius: f32, l: Vec3, reach: f32, map_size: u32) -> LightFit {
    fit_texels(eye, center, 2.0 * radius / map_size.max(1) as f32, map_size, l, reach)
}

/// [`fit_around`] with texels of `texel` metres: the map covers `map_size` of them, so two
/// maps of the same texel size share one world-fixed texel grid whatever their extent.
pub fn fit_texels(eye: Vec3, center: Vec3, texel: f32, map_size: u32, l: Vec3, reach: f32) -> LightFit {
    let camera_eye = eye;
    let radius = texel * map_size.max(1) as f32 * 0.5;
    let rot = glam::camera::rh::view::look_at_mat4(Vec3::ZERO, -l, up_hint(-l));
    // Snap the centre, in world-fixed light space, to whole texels (in f64: the eye may be far).
    let rot_d = glam::DMat4::from_cols_array(&rot.to_cols_array().map(f64::from));
    let world_center = rot_d.transform_point3(center.as_dvec3() + camera_eye.as_dvec3());
    let t = texel as f64;
    let snapped = DVec3::new((world_center.x / t).round() * t, (world_center.y / t).round() * t, world_center.z);
    let rel_center = (snapped - rot_d.transform_point3(camera_eye.as_dvec3())).as_vec3();
    let view = Mat4::from_translation(-rel_center) * rot;
    let proj =
        glam::camera::rh::proj::directx::orthographic(-radius, radius, -radius, radius, -(radius + reach), radius);
    let view_proj_rel = proj * view;
    let frustum = Frustum::from_view_projection(view_proj_rel).translated(camera_eye);
    LightFit { view_proj_rel, frustum, texel_world: texel }
}

#[cfg(test)]
mod tests {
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
        let fit = fit(&cam, l, 80.0, 100.0, 2048);
        // A point 40 m ahead is inside; the same point lifted 60 m toward the sun too.
        let p = cam.eye + cam.forward() * 40.0;
        assert!(fit.frustum.intersects_sphere(p, 0.0));
        assert!(fit.frustum.intersects_sphere(p + l * 60.0, 0.0));
        // Behind the slice, away from the sun: outside.
        assert!(!fit.frustum.intersects_sphere(p - l * 200.0, 0.0));
        let clip = fit.view_proj_rel * (p - cam.eye).extend(1.0);
        assert!(clip.x.abs() <= 1.0 && clip.y.abs() <= 1.0 && (0.0..=1.0).contains(&clip.z));
    }
}
