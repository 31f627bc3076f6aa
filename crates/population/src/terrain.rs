//! The ground plants stand on (procedural hills or a DEM), and its grid mesh.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::heightfield::Heightfield;

/// Metres of ground per repeat of the ground texture.
pub(crate) const UV_METRES: f32 = 8.0;

/// The ground: procedural hills (a square of `size` metres) or a [`Heightfield`] (a DEM),
/// +Y up, x east, z south.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    /// Side length in metres (a heightfield: its larger extent).
    pub size: f32,
    /// Peak-to-valley relief in metres (about; a heightfield: its height range).
    pub relief: f32,
    /// Seed of the hills' phases.
    pub seed: u32,
    /// World (x, z) of the terrain's centre; the mesh is built around it in local
    /// coordinates so that a terrain 100 km from the origin keeps its precision.
    pub center: Vec2,
    /// Heights from a DEM (`None`: the procedural hills).
    pub heightfield: Option<Arc<Heightfield>>,
}

/// Triangle grid of the terrain, plain data for the renderer.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TerrainMesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit normals.
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates (one repeat per 8 m).
    pub uvs: Vec<[f32; 2]>,
    /// Triangle list.
    pub indices: Vec<u32>,
}

impl Terrain {
    /// Procedural hills: a square of `size` metres with about `relief` metres from valley to
    /// peak, centred on world (x, z) = `center`.
    pub fn hills(size: f32, relief: f32, seed: u32, center: Vec2) -> Self {
        Self { size, relief, seed, center, heightfield: None }
    }

    /// Ground from a heightfield whose centre lies at world (x, z) = `center`.
    pub fn from_heightfield(hf: Heightfield, center: Vec2) -> Self {
        let (e, r) = (hf.extent(), hf.range());
        Self { size: e.max_element(), relief: r.1 - r.0, seed: 0, center, heightfield: Some(Arc::new(hf)) }
    }

    /// Half the extent along x and z, metres.
    pub fn half_extent(&self) -> Vec2 {
        match &self.heightfield {
            Some(h) => h.extent() * 0.5,
            None => Vec2::splat(self.size * 0.5),
        }
    }

    fn phase(&self, k: u32) -> f32 {
        let h = self.seed.wrapping_mul(0x9E37_79B9).wrapping_add(k.wrapping_mul(0x85EB_CA6B));
        (h >> 8) as f32 / (1u32 << 24) as f32 * std::f32::consts::TAU
    }

    /// Height at world (x, z): the DEM's bilinear height, or a few long, low sine hills, so
    /// slopes stay walkable.
    pub fn height(&self, x: f32, z: f32) -> f32 {
        self.local_height(x - self.center.x, z - self.center.y)
    }

    fn local_height(&self, x: f32, z: f32) -> f32 {
        if let Some(h) = &self.heightfield {
            return h.height(x, z);
        }
        let waves = [(0.011, 0.007, 0.5), (-0.006, 0.016, 0.3), (0.031, 0.023, 0.12), (0.05, -0.043, 0.08)];
        let mut h = 0.0;
        for (k, (fx, fz, a)) in waves.iter().enumerate() {
            h += a * (x * fx + z * fz + self.phase(k as u32)).sin();
        }
        h * self.relief
    }

    /// Lowest and highest ground (world y): the heightfield's samples, or the hills' bound
    /// (their waves' amplitudes sum to 1).
    pub fn height_bounds(&self) -> (f32, f32) {
        match &self.heightfield {
            Some(h) => h.range(),
            None => (-self.relief.abs(), self.relief.abs()),
        }
    }

    /// Unit normal at world (x, z), by central differences.
    pub fn normal(&self, x: f32, z: f32) -> Vec3 {
        self.local_normal(x - self.center.x, z - self.center.y)
    }

    fn local_normal(&self, x: f32, z: f32) -> Vec3 {
        if let Some(h) = &self.heightfield {
            return h.normal(x, z);
        }
        let e = 0.25;
        let dx = self.local_height(x + e, z) - self.local_height(x - e, z);
        let dz = self.local_height(x, z + e) - self.local_height(x, z - e);
        Vec3::new(-dx, 2.0 * e, -dz).normalize()
    }

    /// Whether world (x, z) lies on the terrain.
    pub fn contains(&self, p: Vec2) -> bool {
        let (l, h) = (p - self.center, self.half_extent());
        l.x.abs() <= h.x && l.y.abs() <= h.y
    }

    /// A grid mesh with `cells` × `cells` quads, in coordinates local to [`Terrain::center`]
    /// (place it at `(center.x, 0, center.y)`).
    pub fn mesh(&self, cells: u32) -> TerrainMesh {
        let cells = cells.clamp(1, 2048);
        let mut m = TerrainMesh::default();
        let n = cells + 1;
        // Texture coordinates follow the world (one repeat per 8 m) but stay small and
        // continuous: only the phase of the centre matters to a repeating texture, so the
        // mesh's u, v are local ones plus that phase (taken in f64: the centre may be far).
        let phase = |c: f32| ((c as f64 / UV_METRES as f64).rem_euclid(1.0)) as f32;
        let (pu, pv) = (phase(self.center.x), phase(self.center.y));
        for j in 0..n {
            for i in 0..n {
                let side = self.half_extent() * 2.0;
                let x = (i as f32 / cells as f32 - 0.5) * side.x;
                let z = (j as f32 / cells as f32 - 0.5) * side.y;
                m.positions.push([x, self.local_height(x, z), z]);
                m.normals.push(self.local_normal(x, z).to_array());
                m.uvs.push([x / UV_METRES + pu, z / UV_METRES + pv]);
            }
        }
        for j in 0..cells {
            for i in 0..cells {
                let a = j * n + i;
                let (b, c, d) = (a + 1, a + n, a + n + 1);
                // Counter-clockwise seen from above (+Y).
                m.indices.extend_from_slice(&[a, c, b, b, c, d]);
            }
        }
        m
    }
}

impl Terrain {
    /// A grid mesh with `cells` × `cells` quads over the world rectangle `lo`..`hi` (x, z), in
    /// coordinates local to its centre (place it at `(centre.x, 0, centre.y)`), heights and
    /// normals the terrain's own: patches that share an edge share its vertices exactly, and
    /// their texture coordinates agree modulo the repeat.
    pub fn patch(&self, lo: Vec2, hi: Vec2, cells: u32) -> TerrainMesh {
        let cells = cells.clamp(1, 2048);
        let centre = (lo + hi) * 0.5;
        let phase = |c: f32| ((c as f64 / UV_METRES as f64).rem_euclid(1.0)) as f32;
        let (pu, pv) = (phase(centre.x), phase(centre.y));
        let mut m = TerrainMesh::default();
        let n = cells + 1;
        for j in 0..n {
            for i in 0..n {
                // Edges exactly at lo and hi, so neighbours meet.
                let at = |k: u32, a: f32, b: f32| if k == cells { b } else { a + (b - a) * k as f32 / cells as f32 };
                let (x, z) = (at(i, lo.x, hi.x), at(j, lo.y, hi.y));
                m.positions.push([x - centre.x, self.height(x, z), z - centre.y]);
                m.normals.push(self.normal(x, z).to_array());
                m.uvs.push([(x - centre.x) / UV_METRES + pu, (z - centre.y) / UV_METRES + pv]);
            }
        }
        for j in 0..cells {
            for i in 0..cells {
                let a = j * n + i;
                let (b, c, d) = (a + 1, a + n, a + n + 1);
                m.indices.extend_from_slice(&[a, c, b, b, c, d]);
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_point_up_and_winding_faces_up() {
        let t = Terrain::hills(200.0, 6.0, 1, Vec2::ZERO);
        let m = t.mesh(8);
        for tri in m.indices.chunks(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| Vec3::from(m.positions[i as usize]));
            assert!((b - a).cross(c - a).y > 0.0);
        }
        assert!(m.normals.iter().all(|n| n[1] > 0.7));
    }

    /// Texture coordinates are continuous inside every triangle (no wrap to mix 1023 with
    /// 0), follow the world's 8 m repeat, and stay small 100 km from the origin.
    #[test]
    fn uvs_are_continuous_small_and_world_aligned() {
        for center in [Vec2::ZERO, Vec2::new(1.0e5 + 3.0, -2.5e5)] {
            let t = Terrain::hills(240.0, 6.0, 1, center);
            let m = t.mesh(160);
            let step = 240.0 / 160.0 / UV_METRES;
            for tri in m.indices.chunks(3) {
                for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[0], tri[2])] {
                    let (ua, ub) = (m.uvs[a as usize], m.uvs[b as usize]);
                    assert!((ua[0] - ub[0]).abs() <= step * 1.01 && (ua[1] - ub[1]).abs() <= step * 1.01);
                }
            }
            assert!(m.uvs.iter().all(|uv| uv[0].abs() < 20.0 && uv[1].abs() < 20.0));
            // World-aligned: the fractional part of u is that of world x / 8.
            let (p, uv) = (m.positions[0], m.uvs[0]);
            let world_u = (p[0] as f64 + center.x as f64) / UV_METRES as f64;
            assert!(((uv[0] as f64 - world_u).rem_euclid(1.0) + 1e-4) % 1.0 < 2e-4, "{uv:?} vs {world_u}");
        }
    }
}
