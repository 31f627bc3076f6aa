//! A plant-free corridor along a camera path: the ground within `clearance` of the walk,
//! found through a hash grid of points sampled along the path.

use std::collections::HashMap;

use glam::Vec2;

use crate::path::CameraPath;

/// Ground the walk needs clear of trunks.
#[derive(Debug, Clone)]
pub struct Corridor {
    clearance: f32,
    cells: HashMap<(i32, i32), Vec<Vec2>>,
}

impl Corridor {
    /// The corridor `clearance` metres either side of `path` (sampled every quarter of the
    /// clearance, so the gap between samples is covered).
    pub fn new(path: &CameraPath, clearance: f32) -> Self {
        let mut cells: HashMap<(i32, i32), Vec<Vec2>> = HashMap::new();
        let clearance = clearance.max(0.0);
        if clearance > 0.0 && !path.keys.is_empty() {
            // Path length from a coarse walk, then samples a quarter clearance apart.
            let coarse: f32 =
                (0..256).map(|i| (path.ground((i + 1) as f32 / 256.0) - path.ground(i as f32 / 256.0)).length()).sum();
            let n = ((coarse / (clearance * 0.25)).ceil() as usize).clamp(2, 2_000_000);
            for i in 0..=n {
                let p = path.ground(i as f32 / n as f32);
                cells.entry(Self::cell(p, clearance)).or_default().push(p);
            }
        }
        Self { clearance, cells }
    }

    fn cell(p: Vec2, size: f32) -> (i32, i32) {
        ((p.x / size).floor() as i32, (p.y / size).floor() as i32)
    }

    /// Clearance in metres.
    pub fn clearance(&self) -> f32 {
        self.clearance
    }

    /// Whether ground position `p` (world x, z) lies in the corridor.
    pub fn contains(&self, p: Vec2) -> bool {
        if self.cells.is_empty() {
            return false;
        }
        let (cx, cz) = Self::cell(p, self.clearance);
        let r2 = self.clearance * self.clearance;
        for dz in -1..=1 {
            for dx in -1..=1 {
                if let Some(v) = self.cells.get(&(cx + dx, cz + dz))
                    && v.iter().any(|q| (*q - p).length_squared() < r2)
                {
                    return true;
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_corridor_follows_the_path() {
        let path = CameraPath {
            keys: vec![Vec2::ZERO, Vec2::new(100.0, 0.0)],
            closed: false,
            eye_height: 1.7,
            look_ahead: 0.02,
        };
        let c = Corridor::new(&path, 2.5);
        assert!(c.contains(Vec2::new(50.0, 2.4)) && c.contains(Vec2::new(0.0, -2.0)));
        assert!(!c.contains(Vec2::new(50.0, 2.6)) && !c.contains(Vec2::new(-3.0, 0.0)));
        assert!(!Corridor::new(&path, 0.0).contains(Vec2::new(50.0, 0.0)));
    }
}
