//! A ground tile's record: everything its blades are made from (heights, covers, trunks,
//! seed), small and fixed in size, so the GPU can make the blades itself.

use glam::Vec2;

use super::grid::{TILE_SIZE, TileKey};
use super::hash::tile_seed;
use super::{CoverField, NO_COVER, TrunkGrid};
use crate::terrain::Terrain;

/// Height samples per side of a tile (every 0.5 m).
pub const HEIGHT_GRID: usize = 9;
/// Cover cells per side of a tile (25 cm cells).
pub const COVER_GRID: usize = 16;
/// Most trunks a tile keeps clear (the largest, when more stand in one 16 m² tile).
pub const MAX_TRUNKS: usize = 8;

/// A tile's record.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTile {
    /// Its index.
    pub key: TileKey,
    /// World (x, z) of its north-west corner (smallest x and z).
    pub origin: Vec2,
    /// Hash seed of its blades.
    pub seed: u32,
    /// Ground heights on a `HEIGHT_GRID`² grid, row-major from the origin (+x, then +z).
    pub heights: [f32; HEIGHT_GRID * HEIGHT_GRID],
    /// Lowest and highest height of the grid.
    pub y_range: (f32, f32),
    /// Cover index of each `COVER_GRID`² cell ([`NO_COVER`]: none).
    pub covers: [u8; COVER_GRID * COVER_GRID],
    /// Trunks to keep clear: tile-local (x, z) and radius.
    pub trunks: Vec<[f32; 3]>,
    /// Whether any cell has a cover.
    pub any_cover: bool,
}

impl GroundTile {
    /// The record of tile `key`: heights from the terrain, covers from the field, the
    /// trunks of the grid that stand in it (or reach into it).
    pub fn build(key: TileKey, seed: u32, terrain: &Terrain, field: &dyn CoverField, trunks: &TrunkGrid) -> Self {
        let origin = Vec2::new(key.0 as f32, key.1 as f32) * TILE_SIZE;
        let mut heights = [0.0; HEIGHT_GRID * HEIGHT_GRID];
        let step = TILE_SIZE / (HEIGHT_GRID - 1) as f32;
        for j in 0..HEIGHT_GRID {
            for i in 0..HEIGHT_GRID {
                let p = origin + Vec2::new(i as f32, j as f32) * step;
                heights[j * HEIGHT_GRID + i] = terrain.height(p.x, p.y);
            }
        }
        let y_range = heights.iter().fold((f32::MAX, f32::MIN), |(a, b), &h| (a.min(h), b.max(h)));
        let mut covers = [NO_COVER; COVER_GRID * COVER_GRID];
        let cell = TILE_SIZE / COVER_GRID as f32;
        for j in 0..COVER_GRID {
            for i in 0..COVER_GRID {
                let p = origin + (Vec2::new(i as f32, j as f32) + 0.5) * cell;
                covers[j * COVER_GRID + i] = if terrain.contains(p) { field.cover_at(p) } else { NO_COVER };
            }
        }
        let mut near = trunks.near(key);
        near.sort_by(|a, b| b[2].total_cmp(&a[2]));
        near.truncate(MAX_TRUNKS);
        let trunks = near.into_iter().map(|t| [t[0] - origin.x, t[1] - origin.y, t[2]]).collect();
        let any_cover = covers.iter().any(|&c| c != NO_COVER);
        Self { key, origin, seed: tile_seed(seed, key.0, key.1), heights, y_range, covers, trunks, any_cover }
    }

    /// Ground height at tile-local (x, z), bilinear on the tile's grid.
    pub fn height_at(&self, local: Vec2) -> f32 {
        bilinear(&self.heights, local)
    }
}

/// Heights of a tile's grid, bilinear: shared with the GPU twin (same order of operations).
pub(crate) fn bilinear(heights: &[f32], local: Vec2) -> f32 {
    let n = (HEIGHT_GRID - 1) as f32;
    let g = (local / TILE_SIZE * n).clamp(Vec2::ZERO, Vec2::splat(n));
    let (i, j) = ((g.x.floor() as usize).min(HEIGHT_GRID - 2), (g.y.floor() as usize).min(HEIGHT_GRID - 2));
    let (fx, fz) = (g.x - i as f32, g.y - j as f32);
    let h = |a: usize, b: usize| heights[b * HEIGHT_GRID + a];
    let top = h(i, j) + (h(i + 1, j) - h(i, j)) * fx;
    let bottom = h(i, j + 1) + (h(i + 1, j + 1) - h(i, j + 1)) * fx;
    top + (bottom - top) * fz
}
