//! Camera and view frustum.

use glam::{Mat4, Vec3, Vec4};

/// Vertical field of view of every built-in view (renders, walks, benches), degrees.
pub const DEFAULT_FOV_DEG: f32 = 60.0;
/// Near plane of a walker's view, metres.
pub const DEFAULT_NEAR: f32 = 0.1;
/// Far plane of a walker's view on built-in terrain, metres (a DEM's walk reaches farther:
/// [`crate::CameraPath::camera`]).
pub const WALKER_FAR: f32 = 600.0;
/// A walker's eye above the ground, metres.
pub const EYE_HEIGHT: f32 = 1.7;

/// An up vector for looking along `dir`: +Y, or +Z where `dir` is (nearly) vertical.
pub fn up_hint(dir: Vec3) -> Vec3 {
    if dir.cross(Vec3::Y).length_squared() < 1e-8 { Vec3::Z } else { Vec3::Y }
}

/// Right and up unit vectors of a view along the unit vector `dir` (right-handed, up toward
/// [`up_hint`]).
pub fn right_up(dir: Vec3) -> (Vec3, Vec3) {
    let right = dir.cross(up_hint(dir)).normalize();
    (right, right.cross(dir))
}

/// A perspective camera, right-handed, +Y up, depth 0..1 (wgpu convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y_deg: f32,
    /// Width / height.
    pub aspect: f32,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance.
    pub far: f32,
}

impl Camera {
    /// Unit view direction.
    pub fn forward(&self) -> Vec3 {
        (self.target - self.eye).normalize_or(Vec3::NEG_Z)
    }

    /// An up vector that is never parallel to the view direction.
    fn up(&self) -> Vec3 {
        up_hint(self.forward())
    }

    /// View matrix with the eye at the origin: the renderer draws camera-relative so that far
    /// coordinates keep their precision.
    pub fn view_rotation(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(Vec3::ZERO, self.forward(), self.up())
    }

    /// Full view matrix.
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye, self.eye + self.forward(), self.up())
    }

    /// Projection matrix.
    pub fn projection(&self) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(self.fov_y_deg.to_radians(), self.aspect, self.near, self.far)
    }

    /// The view frustum in world space, built camera-relative and shifted in f64 so that far
    /// coordinates keep their precision.
    pub fn frustum(&self) -> Frustum {
        Frustum::from_view_projection(self.projection() * self.view_rotation()).translated(self.eye)
    }
}

/// Six planes with inward normals: a point p is inside when `n·p + d ≥ 0` for all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frustum {
    /// Left, right, bottom, top, near, far; (n, d) with |n| = 1.
    pub planes: [Vec4; 6],
}

impl Frustum {
    /// Extracts the planes of a view-projection matrix with clip depth 0..1 (Gribb–Hartmann).
    pub fn from_view_projection(m: Mat4) -> Self {
        let r = [m.row(0), m.row(1), m.row(2), m.row(3)];
        let raw = [r[3] + r[0], r[3] - r[0], r[3] + r[1], r[3] - r[1], r[2], r[3] - r[2]];
        let planes = raw.map(|p| {
            let l = p.truncate().length();
            if l > 0.0 { p / l } else { p }
        });
        Self { planes }
    }

    /// The same frustum for coordinates measured from the world origin instead of `origin`
    /// (planes built relative to `origin` are shifted; the offset is summed in f64).
    pub fn translated(&self, origin: Vec3) -> Frustum {
        let planes = self.planes.map(|p| {
            let d = p.w as f64 - p.truncate().as_dvec3().dot(origin.as_dvec3());
            Vec4::new(p.x, p.y, p.z, d as f32)
        });
        Frustum { planes }
    }

    /// The frustum with its side and far planes moved `margin` metres outward (the near plane
    /// stays): what may reach into the view when it moves up to `margin` (plants in a wind).
    pub fn widened(&self, margin: f32) -> Frustum {
        let mut planes = self.planes;
        if margin > 0.0 {
            for (k, p) in planes.iter_mut().enumerate() {
                if k != 4 {
                    p.w += margin;
                }
            }
        }
        Frustum { planes }
    }

    /// The exact test: false iff the sphere lies entirely outside some plane.
    #[inline]
    pub fn intersects_sphere(&self, center: Vec3, radius: f32) -> bool {
        self.planes.iter().all(|p| p.truncate().dot(center) + p.w >= -radius)
    }

    /// Conservative box test: false only when the box lies entirely outside some plane (a
    /// box outside the frustum near one of its edges may still pass).
    #[inline]
    pub fn intersects_aabb(&self, lo: Vec3, hi: Vec3) -> bool {
        self.planes.iter().all(|p| {
            let n = p.truncate();
            // The corner farthest along the plane's normal.
            let far = Vec3::select(n.cmpge(Vec3::ZERO), hi, lo);
            n.dot(far) + p.w >= 0.0
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sphere just outside a side plane is inside the widened frustum; one behind the
    /// near plane stays outside.
    #[test]
    fn a_widened_frustum_takes_what_may_move_into_it() {
        let c = Camera { eye: Vec3::ZERO, target: Vec3::NEG_Z, fov_y_deg: 90.0, aspect: 1.0, near: 1.0, far: 100.0 };
        let f = c.frustum();
        let beside = Vec3::new(11.0, 0.0, -10.0);
        assert!(!f.intersects_sphere(beside, 0.5));
        assert!(f.widened(1.0).intersects_sphere(beside, 0.5));
        assert!(!f.widened(1.0).intersects_sphere(Vec3::new(0.0, 0.0, -0.2), 0.1));
        assert_eq!(f.widened(0.0), f);
    }

    #[test]
    fn frustum_planes_match_the_camera() {
        let c = Camera { eye: Vec3::ZERO, target: Vec3::NEG_Z, fov_y_deg: 90.0, aspect: 1.0, near: 1.0, far: 100.0 };
        let f = c.frustum();
        assert!(f.intersects_sphere(Vec3::new(0.0, 0.0, -10.0), 0.1));
        assert!(!f.intersects_sphere(Vec3::new(0.0, 0.0, 10.0), 0.1));
        assert!(!f.intersects_sphere(Vec3::new(0.0, 0.0, -0.5), 0.1));
        assert!(!f.intersects_sphere(Vec3::new(0.0, 0.0, -101.0), 0.5));
        assert!(f.intersects_aabb(Vec3::new(-1.0, -1.0, -11.0), Vec3::new(1.0, 1.0, -9.0)));
        // Above the top plane (45° up at 10 m), behind the eye, straddling the left plane.
        assert!(!f.intersects_aabb(Vec3::new(-1.0, 11.5, -11.0), Vec3::new(1.0, 13.0, -9.0)));
        assert!(!f.intersects_aabb(Vec3::new(-1.0, -1.0, 2.0), Vec3::new(1.0, 1.0, 4.0)));
        assert!(f.intersects_aabb(Vec3::new(-12.0, -1.0, -11.0), Vec3::new(-9.5, 1.0, -9.0)));
        // At distance 10 with a 90° fov, the side plane passes through x = 10.
        assert!(f.intersects_sphere(Vec3::new(10.5, 0.0, -10.0), 0.4));
        assert!(!f.intersects_sphere(Vec3::new(10.7, 0.0, -10.0), 0.4));
    }
}
