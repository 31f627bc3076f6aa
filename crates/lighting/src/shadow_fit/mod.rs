//! Fitting the sun's orthographic shadow map to the part of the view that needs shadows.

use glam::{DVec3, Mat4, UVec2, Vec2, Vec3};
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

/// The eight corners (relative to the eye) of the view between depths `near` and `far`
/// (each clamped to the camera's own): near ones first, each face's in the order
/// (−x −y), (+x −y), (−x +y), (+x +y).
fn slice_corners(camera: &Camera, near: f32, far: f32) -> [Vec3; 8] {
    let near = near.max(camera.near);
    let far = camera.far.min(far).max(near * 1.001 + 1e-3);
    let f = camera.forward();
    let (right, up) = right_up(f);
    let ty = (camera.fov_y_deg.to_radians() * 0.5).tan();
    let tx = ty * camera.aspect;
    let mut corners = [Vec3::ZERO; 8];
    for (i, d) in [near, far].into_iter().enumerate() {
        for (j, (sx, sy)) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)].into_iter().enumerate() {
            corners[i * 4 + j] = f * d + right * (sx * tx * d) + up * (sy * ty * d);
        }
    }
    corners
}

/// The twelve edges of [`slice_corners`]' box, as corner index pairs.
const SLICE_EDGES: [(usize, usize); 12] =
    [(0, 1), (1, 3), (3, 2), (2, 0), (4, 5), (5, 7), (7, 6), (6, 4), (0, 4), (1, 5), (2, 6), (3, 7)];

/// The bounding sphere (centre relative to the eye, radius) of the view between depths
/// `near` and `far` (each clamped to the camera's own): one cascade's slice.
pub fn slice_sphere(camera: &Camera, near: f32, far: f32) -> (Vec3, f32) {
    let corners = slice_corners(camera, near, far);
    // A bounding sphere keeps the map's size fixed as the view turns (no shimmering).
    let center = corners.iter().copied().sum::<Vec3>() / 8.0;
    let radius = corners.iter().map(|c| c.distance(center)).fold(0.0, f32::max).max(1e-3);
    (center, radius)
}

/// [`slice_sphere`] of only the part of the slice between world heights `heights` (low,
/// high), where the scene has surfaces to shadow (its ground and plant tops): the view's
/// slice reaches hundreds of metres into the sky at its far end, which a map around the
/// whole slice spends a sixth of its texels a side on. The part's corners are bounded by a
/// vertical cylinder around their smallest enclosing circle seen from above, and the sphere
/// by that cylinder; never larger than [`slice_sphere`], which it is when the heights miss
/// the slice. It stays the same as the view turns about the vertical, not as it tilts.
pub fn receiver_sphere(camera: &Camera, near: f32, far: f32, heights: (f32, f32)) -> (Vec3, f32) {
    let plain = slice_sphere(camera, near, far);
    let Some(points) = receiver_points(camera, near, far, heights) else { return plain };
    let flat: Vec<glam::DVec2> = points.iter().map(|p| glam::DVec2::new(p.x as f64, p.z as f64)).collect();
    let (c, r) = enclosing_circle(&flat);
    let (y0, y1) = y_range(&points);
    let radius = (r * r + ((y1 - y0) as f64 * 0.5).powi(2)).sqrt() as f32 * (1.0 + 1e-5) + 1e-4;
    if radius >= plain.1 {
        return plain;
    }
    (Vec3::new(c.x as f32, (y0 + y1) * 0.5, c.y as f32), radius)
}

/// The corners (relative to the eye) of the slice's part between world heights `heights`:
/// the slice's corners between them and where its edges cross them; `None` when the
/// heights miss the slice. The part is their convex hull.
pub fn receiver_points(camera: &Camera, near: f32, far: f32, heights: (f32, f32)) -> Option<Vec<Vec3>> {
    let corners = slice_corners(camera, near, far);
    let (lo, hi) = (heights.0 - camera.eye.y, heights.1 - camera.eye.y);
    let mut points: Vec<Vec3> = corners.iter().copied().filter(|c| (lo..=hi).contains(&c.y)).collect();
    for (a, b) in SLICE_EDGES.map(|(i, j)| (corners[i], corners[j])) {
        for h in [lo, hi] {
            if (a.y - h) * (b.y - h) < 0.0 {
                points.push(a.lerp(b, (h - a.y) / (b.y - a.y)));
            }
        }
    }
    (!points.is_empty()).then_some(points)
}

/// The slice's corners (relative to the eye) as [`receiver_points`] has them, or all eight.
pub fn slice_points(camera: &Camera, near: f32, far: f32, heights: Option<(f32, f32)>) -> Vec<Vec3> {
    heights
        .and_then(|h| receiver_points(camera, near, far, h))
        .unwrap_or_else(|| slice_corners(camera, near, far).to_vec())
}

/// The sphere about the vertical through the eye that holds `points` (relative to the eye)
/// turned to any heading: a map around it outlives any turn of the view.
pub fn turning_sphere(points: &[Vec3]) -> (Vec3, f32) {
    let (y0, y1) = y_range(points);
    let mid = (y0 + y1) * 0.5;
    let radius = points.iter().map(|p| Vec3::new(p.x, p.y - mid, p.z).length()).fold(1e-3, f32::max);
    (Vec3::new(0.0, mid, 0.0), radius * (1.0 + 1e-5) + 1e-4)
}

/// The sphere holding `points` (relative to the eye) turned about the vertical through the
/// eye by every angle from 0 to `angle` (radians, either sign): a map around it outlives a
/// turn of the view through that angle with finer texels than [`turning_sphere`], which it
/// is from half a turn on. The turned points are taken every few degrees; the arcs between
/// them bulge out of their hull by at most the sagitta, which the radius adds.
pub fn sweep_sphere(points: &[Vec3], angle: f32) -> (Vec3, f32) {
    /// Largest step between the turned copies of the points.
    const STEP: f32 = 0.087; // 5°
    let around = turning_sphere(points);
    if !angle.is_finite() || angle.abs() >= std::f32::consts::PI || points.is_empty() {
        return around;
    }
    let steps = (angle.abs() / STEP).ceil().max(1.0) as usize;
    let step = angle / steps as f32;
    let flat: Vec<glam::DVec2> = (0..=steps)
        .flat_map(|i| {
            let turn = glam::Quat::from_rotation_y(step * i as f32);
            points.iter().map(move |&p| {
                let q = turn * p;
                glam::DVec2::new(q.x as f64, q.z as f64)
            })
        })
        .collect();
    let (c, r) = enclosing_circle(&flat);
    let widest = points.iter().map(|p| p.x.hypot(p.z)).fold(0.0, f32::max) as f64;
    let r = r + widest * (1.0 - (step.abs() as f64 * 0.5).cos());
    let (y0, y1) = y_range(points);
    let radius = (r * r + ((y1 - y0) as f64 * 0.5).powi(2)).sqrt() as f32 * (1.0 + 1e-5) + 1e-4;
    if radius >= around.1 {
        return around;
    }
    (Vec3::new(c.x as f32, (y0 + y1) * 0.5, c.y as f32), radius)
}

fn y_range(points: &[Vec3]) -> (f32, f32) {
    points.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| (a.min(p.y), b.max(p.y)))
}

/// The smallest circle holding `p` (not empty): the incremental algorithm, exact for the few
/// points of a slice.
fn enclosing_circle(p: &[glam::DVec2]) -> (glam::DVec2, f64) {
    let inside = |c: glam::DVec2, r: f64, q: glam::DVec2| q.distance(c) <= r * (1.0 + 1e-9) + 1e-9;
    let (mut c, mut r) = (p[0], 0.0);
    for i in 1..p.len() {
        if inside(c, r, p[i]) {
            continue;
        }
        (c, r) = (p[i], 0.0);
        for j in 0..i {
            if inside(c, r, p[j]) {
                continue;
            }
            (c, r) = ((p[i] + p[j]) * 0.5, p[i].distance(p[j]) * 0.5);
            for k in 0..j {
                if !inside(c, r, p[k]) {
                    (c, r) = circumcircle(p[i], p[j], p[k]);
                }
            }
        }
    }
    (c, r)
}

/// The circle through three points; for (nearly) collinear ones, the one on their widest pair.
fn circumcircle(a: glam::DVec2, b: glam::DVec2, c: glam::DVec2) -> (glam::DVec2, f64) {
    let d = 2.0 * (a.x * (b.y - c.y) + b.x * (c.y - a.y) + c.x * (a.y - b.y));
    let scale = (b - a).length_squared().max((c - a).length_squared());
    if d.abs() <= 1e-12 * scale.max(1e-30) {
        let pairs = [(a, b), (a, c), (b, c)];
        let (p, q) = pairs.into_iter().max_by(|x, y| x.0.distance(x.1).total_cmp(&y.0.distance(y.1))).unwrap_or((a, b));
        return ((p + q) * 0.5, p.distance(q) * 0.5);
    }
    let (a2, b2, c2) = (a.length_squared(), b.length_squared(), c.length_squared());
    let center = glam::DVec2::new(
        (a2 * (b.y - c.y) + b2 * (c.y - a.y) + c2 * (a.y - b.y)) / d,
        (a2 * (c.x - b.x) + b2 * (a.x - c.x) + c2 * (b.x - a.x)) / d,
    );
    (center, center.distance(a))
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
    let depth = texel * map_size.max(1) as f32 * 0.5;
    fit_rect(eye, center, texel, UVec2::splat(map_size), depth, l, reach)
}

/// [`fit_texels`] for a map of `texels.x` × `texels.y` texels (along the light's right and
/// up, [`light_axes`]) around `center` (relative to `eye`), holding depths within `depth`
/// metres of it, and `reach` further toward the sun.
pub fn fit_rect(eye: Vec3, center: Vec3, texel: f32, texels: UVec2, depth: f32, l: Vec3, reach: f32) -> LightFit {
    let camera_eye = eye;
    let half = texels.max(UVec2::ONE).as_vec2() * texel * 0.5;
    let rot = light_axes(l);
    // Snap the centre, in world-fixed light space, to whole texels (in f64: the eye may be far).
    let rot_d = glam::DMat4::from_cols_array(&rot.to_cols_array().map(f64::from));
    let world_center = rot_d.transform_point3(center.as_dvec3() + camera_eye.as_dvec3());
    let t = texel as f64;
    let snapped = DVec3::new((world_center.x / t).round() * t, (world_center.y / t).round() * t, world_center.z);
    let rel_center = (snapped - rot_d.transform_point3(camera_eye.as_dvec3())).as_vec3();
    let view = Mat4::from_translation(-rel_center) * rot;
    let proj = glam::camera::rh::proj::directx::orthographic(-half.x, half.x, -half.y, half.y, -(depth + reach), depth);
    let view_proj_rel = proj * view;
    let frustum = Frustum::from_view_projection(view_proj_rel).translated(camera_eye);
    LightFit { view_proj_rel, frustum, texel_world: texel }
}

/// World → the light's world-fixed axes (x right, y up, looking along −`l`): the rotation
/// every shadow map of the sun `l` (unit) shares, so their texel grids line up.
fn light_axes(l: Vec3) -> Mat4 {
    glam::camera::rh::view::look_at_mat4(Vec3::ZERO, -l, up_hint(-l))
}

/// The rectangle on the light's axes ([`light_axes`] of the sun `l`) that holds `points`
/// (relative to the eye, not empty): its centre (relative to the eye, at the points' middle
/// depth along the light) and its half-extents along the light's right and up. A slice seen
/// along the light is a wedge, not a disc: its rectangle holds it in about half the texels
/// of the square around its bounding sphere.
pub fn light_rect(points: &[Vec3], l: Vec3) -> (Vec3, Vec2) {
    let rot = light_axes(l);
    let (lo, hi) = points
        .iter()
        .map(|&p| rot.transform_vector3(p))
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), q| (lo.min(q), hi.max(q)));
    let mid = (lo + hi) * 0.5;
    (rot.inverse().transform_vector3(mid), ((hi - lo) * 0.5).truncate())
}

#[cfg(test)]
mod tests;
