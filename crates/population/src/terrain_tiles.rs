//! A DEM's ground as a quadtree of tiles: every tile is a grid of [`TILE_QUADS`]² quads with a
//! skirt, at a sample stride that doubles per level, so near ground is drawn at the DEM's
//! resolution and far ground with few triangles. Tiles are culled against the view frustum
//! by their bounding spheres (the same test as plants) and chosen by distance.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::camera::Frustum;
use crate::heightfield::Heightfield;
use crate::terrain::{Terrain, TerrainMesh, UV_METRES};

/// Quads along a tile's side.
pub const TILE_QUADS: u32 = 64;
/// Vertices of a tile's grid side.
const SIDE: u32 = TILE_QUADS + 1;
/// Vertices of every tile mesh: the grid and four skirt edges.
pub const TILE_VERTICES: u32 = SIDE * SIDE + 4 * SIDE;

/// One tile: `level` 0 is the finest (stride 1 sample); (x, z) its position in that level's grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TileId {
    /// Level: the tile's sample stride is 2^level.
    pub level: u8,
    /// Column in the level's grid (west to east).
    pub x: u32,
    /// Row in the level's grid (north to south).
    pub z: u32,
}

/// One level of the quadtree: its grid size (x, z) and each tile's (min, max) height.
type Level = (u32, u32, Vec<(f32, f32)>);

/// The quadtree over a terrain's heightfield.
#[derive(Debug, Clone)]
pub struct TerrainTiles {
    hf: Arc<Heightfield>,
    center: Vec2,
    /// Per level (finest first): grid size and each tile's (min, max) height.
    levels: Vec<Level>,
    /// A tile is split while the eye is nearer than this many times its side.
    pub detail: f32,
}

impl TerrainTiles {
    /// The tiles of a terrain with a heightfield (`None` for the procedural hills).
    pub fn new(terrain: &Terrain) -> Option<Self> {
        let hf = terrain.heightfield.clone()?;
        let (cols, rows) = (hf.cols() - 1, hf.rows() - 1);
        let mut levels = Vec::new();
        let mut level = 0u32;
        loop {
            let span = TILE_QUADS << level;
            let (nx, nz) = (cols.div_ceil(span), rows.div_ceil(span));
            let ranges = if level == 0 {
                let mut r = Vec::with_capacity((nx * nz) as usize);
                for z in 0..nz {
                    for x in 0..nx {
                        r.push(hf.range_of((x * span, (x + 1) * span), (z * span, (z + 1) * span)));
                    }
                }
                r
            } else {
                let (px, pz, prev): &Level = levels.last().expect("level 0 exists");
                let mut r = Vec::with_capacity((nx * nz) as usize);
                for z in 0..nz {
                    for x in 0..nx {
                        let mut m = (f32::INFINITY, f32::NEG_INFINITY);
                        for (cx, cz) in [(2 * x, 2 * z), (2 * x + 1, 2 * z), (2 * x, 2 * z + 1), (2 * x + 1, 2 * z + 1)]
                        {
                            if cx < *px && cz < *pz {
                                let c = prev[(cz * px + cx) as usize];
                                m = (m.0.min(c.0), m.1.max(c.1));
                            }
                        }
                        r.push(m);
                    }
                }
                r
            };
            levels.push((nx, nz, ranges));
            if nx == 1 && nz == 1 {
                break;
            }
            level += 1;
        }
        Some(Self { hf, center: terrain.center, levels, detail: 2.0 })
    }

    /// World position of the tile meshes' local origin.
    pub fn origin(&self) -> Vec3 {
        Vec3::new(self.center.x, 0.0, self.center.y)
    }

    /// The smallest selection limit always kept: four tiles per level.
    pub fn min_limit(&self) -> usize {
        4 * self.levels.len()
    }

    /// Tiles in the whole tree.
    pub fn count(&self) -> usize {
        self.levels.iter().map(|l| l.2.len()).sum()
    }

    /// Side of a tile of `level`, metres (the larger of x and z).
    fn side(&self, level: u8) -> f32 {
        (TILE_QUADS << level) as f32 * self.hf.spacing().max_element()
    }

    /// Bounding sphere (world centre, radius) of a tile.
    pub fn sphere(&self, id: TileId) -> (Vec3, f32) {
        let (nx, _, ranges) = &self.levels[id.level as usize];
        let (lo, hi) = ranges[(id.z * nx + id.x) as usize];
        let span = (TILE_QUADS << id.level) as i64;
        let last = Vec2::new((self.hf.cols() - 1) as f32, (self.hf.rows() - 1) as f32);
        let clamp = |i: i64, j: i64| {
            let p = Vec2::new(i as f32, j as f32).min(last);
            p * self.hf.spacing() - self.hf.extent() * 0.5
        };
        let a = clamp(id.x as i64 * span, id.z as i64 * span);
        let b = clamp((id.x as i64 + 1) * span, (id.z as i64 + 1) * span);
        let mid = (a + b) * 0.5 + self.center;
        let half = Vec3::new((b.x - a.x) * 0.5, (hi - lo) * 0.5, (b.y - a.y) * 0.5);
        (Vec3::new(mid.x, (lo + hi) * 0.5, mid.y), half.length())
    }

    /// The tiles to draw for a view: in the frustum, split near the eye. At most
    /// `limit.max(self.min_limit())` tiles (splitting coarsens until the selection fits; the
    /// tiles around the eye are split to the finest level whatever the limit).
    pub fn select(&self, frustum: &Frustum, eye: Vec3, limit: usize, out: &mut Vec<TileId>) {
        let mut detail = self.detail;
        loop {
            out.clear();
            let top = (self.levels.len() - 1) as u8;
            self.visit(TileId { level: top, x: 0, z: 0 }, frustum, eye, detail, out);
            if out.len() <= limit.max(self.min_limit()) || detail < 1e-3 {
                return;
            }
            detail *= 0.7;
        }
    }

    fn visit(&self, id: TileId, frustum: &Frustum, eye: Vec3, detail: f32, out: &mut Vec<TileId>) {
        let (c, r) = self.sphere(id);
        if !frustum.intersects_sphere(c, r) {
            return;
        }
        let near = ((eye - c).length() - r).max(0.0) < detail * self.side(id.level);
        if id.level == 0 || !near {
            out.push(id);
            return;
        }
        let (nx, nz, _) = &self.levels[id.level as usize - 1];
        for (x, z) in
            [(2 * id.x, 2 * id.z), (2 * id.x + 1, 2 * id.z), (2 * id.x, 2 * id.z + 1), (2 * id.x + 1, 2 * id.z + 1)]
        {
            if x < *nx && z < *nz {
                self.visit(TileId { level: id.level - 1, x, z }, frustum, eye, detail, out);
            }
        }
    }

    /// A tile's mesh: [`TILE_VERTICES`] vertices local to [`TerrainTiles::origin`] (indices
    /// are [`TerrainTiles::indices`], the same for every tile). Vertices beyond the DEM's last
    /// sample collapse onto its edge.
    pub fn mesh(&self, id: TileId) -> TerrainMesh {
        let hf = &self.hf;
        let stride = 1i64 << id.level;
        let (i0, j0) = (id.x as i64 * TILE_QUADS as i64 * stride, id.z as i64 * TILE_QUADS as i64 * stride);
        let (ci, rj) = (hf.cols() as i64 - 1, hf.rows() as i64 - 1);
        let mut m = TerrainMesh::default();
        m.positions.reserve(TILE_VERTICES as usize);
        // Texture coordinates: world-aligned, small and continuous within the tile (the phase
        // of the tile's corner, taken in f64, plus local metres).
        let corner = hf.sample_position(i0, j0);
        let phase = |c: f64| (c / UV_METRES as f64).rem_euclid(1.0) as f32;
        let (pu, pv) = (phase(corner.x as f64 + self.center.x as f64), phase(corner.y as f64 + self.center.y as f64));
        let vertex = |m: &mut TerrainMesh, a: u32, b: u32, drop: f32| {
            let (i, j) = ((i0 + a as i64 * stride).min(ci), (j0 + b as i64 * stride).min(rj));
            let p = hf.sample_position(i, j);
            m.positions.push([p.x, hf.sample(i, j) - drop, p.y]);
            m.normals.push(hf.sample_normal(i, j, stride).to_array());
            m.uvs.push([(p.x - corner.x) / UV_METRES + pu, (p.y - corner.y) / UV_METRES + pv]);
        };
        for b in 0..SIDE {
            for a in 0..SIDE {
                vertex(&mut m, a, b, 0.0);
            }
        }
        // Skirts hang below the edges and hide the cracks where a neighbour has another stride.
        let (lo, hi) = self.levels[id.level as usize].2[(id.z * self.levels[id.level as usize].0 + id.x) as usize];
        let drop = (2.0 * stride as f32 * hf.spacing().max_element()).min(hi - lo) + 0.2;
        for k in 0..SIDE {
            vertex(&mut m, k, 0, drop);
        }
        for k in 0..SIDE {
            vertex(&mut m, TILE_QUADS, k, drop);
        }
        for k in 0..SIDE {
            vertex(&mut m, k, TILE_QUADS, drop);
        }
        for k in 0..SIDE {
            vertex(&mut m, 0, k, drop);
        }
        m.indices = Self::indices();
        m
    }

    /// The index list every tile mesh uses: the grid counter-clockwise from above, then the
    /// skirts facing outward.
    pub fn indices() -> Vec<u32> {
        let mut ix = Vec::with_capacity((TILE_QUADS * TILE_QUADS * 6 + 4 * TILE_QUADS * 6) as usize);
        for j in 0..TILE_QUADS {
            for i in 0..TILE_QUADS {
                let a = j * SIDE + i;
                let (b, c, d) = (a + 1, a + SIDE, a + SIDE + 1);
                ix.extend_from_slice(&[a, c, b, b, c, d]);
            }
        }
        let grid = |a: u32, b: u32| b * SIDE + a;
        let skirt = SIDE * SIDE;
        // (edge vertex of step k, whether the quad (e_k, e_k+1, s_k+1, s_k) faces outward when
        // wound e_k → s_k → e_k+1).
        // North (−z) and south (+z) edges run east, east (+x) and west (−x) edges run south.
        let edge_vertex = |e: usize, k: u32| match e {
            0 => grid(k, 0),
            1 => grid(TILE_QUADS, k),
            2 => grid(k, TILE_QUADS),
            _ => grid(0, k),
        };
        for (e, forward) in [true, true, false, false].iter().enumerate() {
            let edge = |k: u32| edge_vertex(e, k);
            let s = |k: u32| skirt + e as u32 * SIDE + k;
            for k in 0..TILE_QUADS {
                let (e0, e1, s0, s1) = (edge(k), edge(k + 1), s(k), s(k + 1));
                if *forward {
                    ix.extend_from_slice(&[e0, e1, s0, e1, s1, s0]);
                } else {
                    ix.extend_from_slice(&[e0, s0, e1, e1, s0, s1]);
                }
            }
        }
        ix
    }

    /// The heightfield.
    pub fn heightfield(&self) -> &Heightfield {
        &self.hf
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;

    fn terrain(cols: u32, rows: u32) -> Terrain {
        let mut h = Vec::new();
        for j in 0..rows {
            for i in 0..cols {
                h.push(((i as f32) * 0.05).sin() * 8.0 + (j as f32 * 0.031).cos() * 5.0);
            }
        }
        Terrain::from_heightfield(Heightfield::new(cols, rows, Vec2::new(2.0, 2.0), h).unwrap(), Vec2::new(10.0, -4.0))
    }

    /// Grid faces up; every skirt quad faces away from its tile's centre.
    #[test]
    fn winding_faces_up_and_out() {
        let t = terrain(300, 200);
        let tiles = TerrainTiles::new(&t).unwrap();
        let m = tiles.mesh(TileId { level: 0, x: 1, z: 1 });
        assert_eq!(m.positions.len(), TILE_VERTICES as usize);
        let grid_tris = (TILE_QUADS * TILE_QUADS * 2) as usize;
        let mid = m.positions[(SIDE * SIDE / 2) as usize];
        for (n, tri) in m.indices.chunks(3).enumerate() {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| Vec3::from(m.positions[i as usize]));
            let normal = (b - a).cross(c - a);
            if n < grid_tris {
                assert!(normal.y > 0.0, "grid triangle {n}");
            } else {
                let out = ((a + b + c) / 3.0 - Vec3::from(mid)) * Vec3::new(1.0, 0.0, 1.0);
                assert!(normal.dot(out) > 0.0, "skirt triangle {n}");
            }
        }
    }

    /// Tile vertices lie on the heightfield; neighbouring tiles share their edge vertices;
    /// the levels nest up to one root.
    #[test]
    fn tiles_cover_the_heightfield() {
        let t = terrain(300, 200);
        let tiles = TerrainTiles::new(&t).unwrap();
        let hf = t.heightfield.as_ref().unwrap();
        assert_eq!(tiles.levels.last().map(|l| (l.0, l.1)), Some((1, 1)));
        assert_eq!((tiles.levels[0].0, tiles.levels[0].1), (5, 4));
        let a = tiles.mesh(TileId { level: 0, x: 0, z: 0 });
        let b = tiles.mesh(TileId { level: 0, x: 1, z: 0 });
        for k in 0..SIDE as usize {
            assert_eq!(a.positions[k * SIDE as usize + TILE_QUADS as usize], b.positions[k * SIDE as usize]);
        }
        for p in a.positions.iter().take((SIDE * SIDE) as usize) {
            assert!((hf.height(p[0], p[2]) - p[1]).abs() < 1e-4);
        }
        // A tile past the DEM's last column collapses onto the edge, never beyond it.
        let edge = tiles.mesh(TileId { level: 0, x: 4, z: 3 });
        let half = hf.extent() * 0.5;
        assert!(edge.positions.iter().all(|p| p[0] <= half.x + 1e-3 && p[2] <= half.y + 1e-3));
    }

    /// Texture coordinates stay small and continuous within every tile (no jump between
    /// neighbouring vertices beyond one grid step) and follow the world's 8 m repeat, also at
    /// survey-sized offsets of the terrain's centre.
    #[test]
    fn tile_uvs_are_small_continuous_and_world_aligned() {
        for center in [Vec2::ZERO, Vec2::new(512_150.5, -5_400_149.5)] {
            let mut t = terrain(300, 200);
            t.center = center;
            let tiles = TerrainTiles::new(&t).unwrap();
            for id in [TileId { level: 0, x: 2, z: 1 }, TileId { level: 2, x: 0, z: 0 }] {
                let m = tiles.mesh(id);
                let step = (2.0 * (1 << id.level) as f32) / UV_METRES * 1.01;
                for tri in m.indices.chunks(3).take((TILE_QUADS * TILE_QUADS * 2) as usize) {
                    for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[0], tri[2])] {
                        let (ua, ub) = (m.uvs[a as usize], m.uvs[b as usize]);
                        assert!((ua[0] - ub[0]).abs() <= step && (ua[1] - ub[1]).abs() <= step, "{ua:?} {ub:?}");
                    }
                }
                // Small: the tile's own extent in repeats plus a phase below one.
                let bound = tiles.side(id.level) / UV_METRES + 1.0;
                assert!(m.uvs.iter().all(|uv| uv[0].abs() <= bound && uv[1].abs() <= bound), "beyond {bound}");
                // World-aligned: u's fraction is that of world x / 8 m.
                let (p, uv) = (m.positions[0], m.uvs[0]);
                let world_u = (p[0] as f64 + center.x as f64) / UV_METRES as f64;
                assert!(((uv[0] as f64 - world_u).rem_euclid(1.0) + 1e-3) % 1.0 < 2e-3, "{uv:?} vs {world_u}");
            }
        }
    }

    /// From the ground, near tiles are fine and far ones coarse; every selected tile is
    /// visible; the limit is kept.
    #[test]
    fn selection_is_fine_near_coarse_far_and_culled() {
        let t = terrain(2049, 2049);
        let tiles = TerrainTiles::new(&t).unwrap();
        let eye = Vec3::new(t.center.x, t.height(t.center.x, t.center.y) + 2.0, t.center.y);
        let cam = Camera {
            eye,
            target: eye + Vec3::new(1.0, -0.1, 0.3),
            fov_y_deg: 60.0,
            aspect: 16.0 / 9.0,
            near: 0.1,
            far: 5000.0,
        };
        let mut out = Vec::new();
        tiles.select(&cam.frustum(), eye, 10_000, &mut out);
        assert!(out.iter().any(|t| t.level == 0) && out.iter().any(|t| t.level >= 2), "{out:?}");
        for id in &out {
            let (c, r) = tiles.sphere(*id);
            assert!(cam.frustum().intersects_sphere(c, r));
        }
        let all: usize = tiles.levels[0].2.len();
        assert!(out.len() < all / 4, "{} of {all}", out.len());
        let mut few = Vec::new();
        tiles.select(&cam.frustum(), eye, 12, &mut few);
        assert!(few.len() <= tiles.min_limit(), "{} > {}", few.len(), tiles.min_limit());
    }
}
