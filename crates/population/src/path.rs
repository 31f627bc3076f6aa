//! Camera paths: keyframes joined by a Catmull–Rom spline, walked at eye height.

use glam::{Vec2, Vec3};

use crate::camera::{Camera, DEFAULT_NEAR, EYE_HEIGHT, WALKER_FAR};
use crate::terrain::Terrain;

/// A closed or open path of ground positions (x, z) the walker passes through.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraPath {
    /// Keyframes on the ground plane (world x, z).
    pub keys: Vec<Vec2>,
    /// Whether the path returns to its first key.
    pub closed: bool,
    /// Eye height above the ground in metres.
    pub eye_height: f32,
    /// How far ahead on the path the walker looks (fraction of the whole path).
    pub look_ahead: f32,
}

fn catmull(p0: Vec2, p1: Vec2, p2: Vec2, p3: Vec2, t: f32) -> Vec2 {
    let t2 = t * t;
    let t3 = t2 * t;
    0.5 * ((2.0 * p1)
        + (-p0 + p2) * t
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2
        + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * t3)
}

impl CameraPath {
    /// The default walk: a wavy loop through the middle of the terrain.
    pub fn default_walk(terrain: &Terrain) -> Self {
        let r = (terrain.half_extent().min_element() - 10.0).clamp(5.0, 90.0) * 0.7;
        let keys = (0..8)
            .map(|i| {
                let a = i as f32 / 8.0 * std::f32::consts::TAU;
                let wobble = if i % 2 == 0 { 1.0 } else { 0.62 };
                terrain.center + Vec2::new(a.cos(), a.sin()) * r * wobble
            })
            .collect();
        Self { keys, closed: true, eye_height: EYE_HEIGHT, look_ahead: 0.02 }
    }

    /// Ground position at `t` in [0, 1].
    pub fn ground(&self, t: f32) -> Vec2 {
        let n = self.keys.len();
        match n {
            0 => return Vec2::ZERO,
            1 => return self.keys[0],
            _ => {}
        }
        let segs = if self.closed { n } else { n - 1 };
        let t = if self.closed { t.rem_euclid(1.0) } else { t.clamp(0.0, 1.0) };
        let x = t * segs as f32;
        let i = (x.floor() as usize).min(segs - 1);
        let f = x - i as f32;
        let key = |k: isize| -> Vec2 {
            if self.closed {
                self.keys[k.rem_euclid(n as isize) as usize]
            } else {
                self.keys[k.clamp(0, n as isize - 1) as usize]
            }
        };
        let i = i as isize;
        catmull(key(i - 1), key(i), key(i + 1), key(i + 2), f)
    }

    /// The camera at `t` in [0, 1], looking along the path at eye height.
    pub fn camera(&self, terrain: &Terrain, t: f32, fov_y_deg: f32, aspect: f32) -> Camera {
        let p = self.ground(t);
        let ahead = self.ground(if self.closed { t + self.look_ahead } else { (t + self.look_ahead).min(1.0) });
        let dir = if (ahead - p).length() > 1e-3 { (ahead - p).normalize() } else { Vec2::new(0.0, -1.0) };
        let eye = Vec3::new(p.x, terrain.height(p.x, p.y) + self.eye_height, p.y);
        let tp = p + dir * 10.0;
        let target = Vec3::new(tp.x, terrain.height(p.x, p.y) + self.eye_height * 0.9, tp.y);
        // A DEM's view reaches across it; procedural hills keep a walker's 600 m at any size
        // (a 5 km built-in forest would otherwise draw every plant in it).
        let far =
            if terrain.heightfield.is_some() { (terrain.size * 1.5).clamp(WALKER_FAR, 20_000.0) } else { WALKER_FAR };
        Camera { eye, target, fov_y_deg, aspect, near: DEFAULT_NEAR, far }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_passes_through_keys_and_stays_on_the_terrain() {
        let t = Terrain::hills(240.0, 6.0, 1, Vec2::ZERO);
        let p = CameraPath::default_walk(&t);
        assert!((p.ground(0.0) - p.keys[0]).length() < 1e-4);
        assert!((p.ground(0.125) - p.keys[1]).length() < 1e-3);
        for i in 0..100 {
            let c = p.camera(&t, i as f32 / 100.0, 60.0, 1.5);
            assert!(t.contains(Vec2::new(c.eye.x, c.eye.z)));
            assert!((c.eye.y - t.height(c.eye.x, c.eye.z) - 1.7).abs() < 1e-3);
        }
    }
}
