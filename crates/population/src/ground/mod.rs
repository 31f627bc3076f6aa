//! Ground vegetation: grass blades made per ground tile from the tile's index and the seed,
//! never stored per blade, and drawn by distance as Deussen et al. drew meadows: polygons near
//! the eye, one line a blade further out (a random prefix of each tile's blades, thinned so
//! that the lines cover what the blades would), then nothing but the cover-tinted ground.
//!
//! [`GroundCover`] keeps the cover types, the field that says which cover grows where, the
//! trunks to keep clear and a cache of tile records; [`GroundCover::select`] picks the tiles a
//! frame needs into [`GroundDraws`] (part of [`crate::FrameDraws`]). The blades themselves are
//! made on the GPU from the records; [`blade`] and [`band`] are their CPU reference.

mod bands;
mod blade;
mod cover;
mod grid;
mod hash;
mod tile;

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

pub use bands::{Band, GroundFrame, band, line_fraction};
pub use blade::{Blade, CLUMP_RADIUS, CLUMPS_PER_TILE, blade};
pub use cover::{CoverField, CoverParams, TrunkGrid, UniformCover};
pub use grid::{TILE_SIZE, TileKey};
pub use hash::{pcg, tile_seed, unit};
pub use tile::{COVER_GRID, GroundTile, HEIGHT_GRID, MAX_TRUNKS};

use crate::camera::Camera;
use crate::error::PopulationError;
use crate::terrain::Terrain;

/// Cover index of bare ground.
pub const NO_COVER: u8 = 0;
/// Most cover types of a scene, "none" included (the GPU table's size).
pub const MAX_COVERS: usize = 16;
/// Blade densities accepted, blades per m².
pub const DENSITY_RANGE: (f32, f32) = (1.0, 20_000.0);

/// How far each band reaches and how many blades a frame may draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundSettings {
    /// Whether ground vegetation is drawn at all.
    pub enabled: bool,
    /// Blades nearer than this (metres) are polygons.
    pub polygon_distance: f32,
    /// Lines end here (metres); beyond, the ground is tinted to the cover.
    pub line_distance: f32,
    /// Width of a line in pixels; a line stands for `line_px` / the blade's pixel width
    /// blades, so a random prefix of that share is drawn.
    pub line_px: f32,
    /// Most blades evaluated per frame (polygons and lines); more are thinned evenly.
    pub budget: u32,
    /// Frame height in pixels (for blade widths in pixels).
    pub viewport_height: f32,
    /// Whether blades carry their coverage: strips and lines narrower than a pixel are
    /// widened to one and blended with the share of it they cover, back to front, so that
    /// many thin blades in a pixel give their mean colour. Off (the default: the blades are
    /// appended by racing workgroups, so blended frames are not bit-identical from run to
    /// run), every blade is drawn opaque at its true width, as the brute-force truth is.
    pub coverage: bool,
}

impl Default for GroundSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            polygon_distance: 4.0,
            line_distance: 50.0,
            line_px: 1.0,
            budget: 2_500_000,
            viewport_height: 360.0,
            coverage: false,
        }
    }
}

impl GroundSettings {
    /// Every blade in range as an opaque polygon at its true width: the brute-force
    /// reference the bands are measured against.
    pub fn all_polygons(mut self) -> Self {
        self.polygon_distance = self.line_distance;
        self.coverage = false;
        self.budget = self.budget.max(8_000_000);
        self
    }
}

/// A tile of a frame and how many of its candidates to evaluate (a prefix).
#[derive(Debug, Clone, PartialEq)]
pub struct TileDraw {
    /// Its record.
    pub tile: Arc<GroundTile>,
    /// Candidates to evaluate: every blade that any point of the tile could draw.
    pub evaluate: u32,
    /// Whether some of its blades may be polygons (its nearest point is in that band).
    pub polygons: bool,
    /// Whether some may be lines (its farthest point is past the polygon band).
    pub lines: bool,
}

/// What a frame draws of the ground cover.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GroundDraws {
    /// Tiles in the view and in range.
    pub tiles: Vec<TileDraw>,
    /// Band constants.
    pub frame: GroundFrame,
    /// Whether the budget thinned this frame's blades.
    pub clamped: bool,
}

impl GroundDraws {
    /// Candidates evaluated over all tiles.
    pub fn evaluated(&self) -> u64 {
        self.tiles.iter().map(|t| t.evaluate as u64).sum()
    }

    /// Most blades that can be polygons, and most that can be lines (the lists' room).
    pub fn bounds(&self) -> (u64, u64) {
        let sum = |f: fn(&TileDraw) -> bool| self.tiles.iter().filter(|t| f(t)).map(|t| t.evaluate as u64).sum();
        (sum(|t| t.polygons), sum(|t| t.lines))
    }
}

/// Most tile records cached (about 0.7 KB each: heights, cover cells, trunks).
const CACHE_TILES: usize = 8192;

/// The scene's ground cover: cover types, where they grow, trunks, and cached tile records.
pub struct GroundCover {
    covers: Vec<CoverParams>,
    field: Arc<dyn CoverField>,
    trunks: TrunkGrid,
    seed: u32,
    cache: HashMap<TileKey, (Arc<GroundTile>, u64)>,
    frame: u64,
    /// Band distances and budget.
    pub settings: GroundSettings,
}

impl std::fmt::Debug for GroundCover {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GroundCover").field("covers", &self.covers).field("seed", &self.seed).finish_non_exhaustive()
    }
}

impl GroundCover {
    /// A ground cover from its types (index 0 must be "none": it grows nothing), the field
    /// of indices into them, trunks to keep clear and the seed of the blades.
    pub fn new(
        mut covers: Vec<CoverParams>,
        field: Arc<dyn CoverField>,
        trunks: TrunkGrid,
        seed: u32,
    ) -> Result<Self, PopulationError> {
        if covers.len() < 2 || covers.len() > MAX_COVERS {
            return Err(PopulationError::Invalid(format!(
                "ground cover: {} cover types (1 to {} besides none)",
                covers.len().saturating_sub(1),
                MAX_COVERS - 1
            )));
        }
        for c in &covers[1..] {
            c.check()?;
        }
        let max = covers[1..].iter().map(|c| c.density).fold(0.0, f32::max);
        covers[0].accept = 0.0;
        for c in &mut covers[1..] {
            c.accept = c.density / max;
        }
        Ok(Self { covers, field, trunks, seed, cache: HashMap::new(), frame: 0, settings: GroundSettings::default() })
    }

    /// The cover types (index 0: none).
    pub fn covers(&self) -> &[CoverParams] {
        &self.covers
    }

    /// The cover at world (x, z).
    pub fn cover_at(&self, p: Vec2) -> u8 {
        self.field.cover_at(p)
    }

    /// Candidates per tile: the largest density times the tile's area.
    pub fn candidates(&self) -> u32 {
        let max = self.covers[1..].iter().map(|c| c.density).fold(0.0, f32::max);
        (max * TILE_SIZE * TILE_SIZE).round() as u32
    }

    /// The record of tile `key` (built now, or from the cache).
    pub fn tile(&mut self, terrain: &Terrain, key: TileKey) -> Arc<GroundTile> {
        if let Some((t, stamp)) = self.cache.get_mut(&key) {
            *stamp = self.frame;
            return t.clone();
        }
        let t = Arc::new(GroundTile::build(key, self.seed, terrain, self.field.as_ref(), &self.trunks));
        self.cache.insert(key, (t.clone(), self.frame));
        t
    }

    /// Every blade of tile `key` in rank order (the CPU reference; the GPU makes the same).
    pub fn blades(&mut self, terrain: &Terrain, key: TileKey) -> Vec<Blade> {
        let t = self.tile(terrain, key);
        (0..self.candidates()).filter_map(|k| blade(&t, &self.covers, k)).collect()
    }

    /// The band constants of a frame seen by `camera`.
    pub fn frame(&self, camera: &Camera) -> GroundFrame {
        let s = &self.settings;
        GroundFrame {
            polygon_distance: s.polygon_distance,
            line_distance: s.line_distance,
            pixel_angle: 2.0 * (camera.fov_y_deg.to_radians() * 0.5).tan() / s.viewport_height.max(1.0),
            line_px: s.line_px.max(0.1),
            thin: 1.0,
            candidates: self.candidates(),
            coverage: s.coverage,
        }
    }

    /// The tiles `camera` sees within the line band, each with the prefix of candidates that
    /// its nearest point could draw; thinned evenly when over the budget.
    pub fn select(&mut self, terrain: &Terrain, camera: &Camera, out: &mut GroundDraws) {
        out.tiles.clear();
        out.clamped = false;
        out.frame = self.frame(camera);
        if !self.settings.enabled {
            return;
        }
        self.frame += 1;
        let f = out.frame;
        let frustum = camera.frustum();
        let eye = camera.eye;
        let reach = f.line_distance;
        let tallest = self.covers[1..].iter().map(|c| c.height.1).fold(0.0, f32::max);
        let widest = self.covers[1..].iter().map(|c| c.width).fold(0.0, f32::max);
        let lo = ((Vec2::new(eye.x, eye.z) - reach) / TILE_SIZE).floor();
        let hi = ((Vec2::new(eye.x, eye.z) + reach) / TILE_SIZE).floor();
        let mut keys = Vec::new();
        for iz in lo.y as i32..=hi.y as i32 {
            for ix in lo.x as i32..=hi.x as i32 {
                let o = Vec2::new(ix as f32, iz as f32) * TILE_SIZE;
                let near = Vec2::new(eye.x.clamp(o.x, o.x + TILE_SIZE), eye.z.clamp(o.y, o.y + TILE_SIZE));
                if near.distance(Vec2::new(eye.x, eye.z)) < reach && terrain_overlaps(terrain, o) {
                    keys.push((ix, iz));
                }
            }
        }
        // Records missing from the cache are built in parallel, so entering new ground costs a
        // fraction of a frame.
        let missing: Vec<TileKey> = keys.iter().copied().filter(|k| !self.cache.contains_key(k)).collect();
        let built: Vec<GroundTile> = missing
            .par_iter()
            .map(|&k| GroundTile::build(k, self.seed, terrain, self.field.as_ref(), &self.trunks))
            .collect();
        for t in built {
            self.cache.insert(t.key, (Arc::new(t), self.frame));
        }
        let mut needed = 0u64;
        for key in keys {
            let t = self.tile(terrain, key);
            if !t.any_cover {
                continue;
            }
            let c = Vec3::new(
                t.origin.x + TILE_SIZE * 0.5,
                0.5 * (t.y_range.0 + t.y_range.1 + tallest),
                t.origin.y + TILE_SIZE * 0.5,
            );
            let half = Vec3::new(TILE_SIZE * 0.5, 0.5 * (t.y_range.1 + tallest - t.y_range.0), TILE_SIZE * 0.5);
            if !frustum.intersects_sphere(c, half.length()) {
                continue;
            }
            let d = (eye - eye.clamp(c - half, c + half)).length();
            let evaluate = if d < f.polygon_distance {
                f.candidates
            } else {
                (f.candidates as f32 * line_fraction(d, widest, &f)).ceil().min(f.candidates as f32) as u32
            };
            if evaluate > 0 {
                needed += evaluate as u64;
                let far = (eye - (c + (eye - c).signum().map(|s| if s == 0.0 { 1.0 } else { s }) * -half)).length();
                let (polygons, lines) = (d < f.polygon_distance, far >= f.polygon_distance);
                out.tiles.push(TileDraw { tile: t, evaluate, polygons, lines });
            }
        }
        if needed > self.settings.budget as u64 {
            let thin = self.settings.budget as f32 / needed as f32;
            out.frame.thin = thin;
            out.clamped = true;
            for t in &mut out.tiles {
                t.evaluate = (t.evaluate as f32 * thin).ceil() as u32;
            }
        }
        self.evict();
    }

    /// Drops the least recently used records beyond the cache's size.
    fn evict(&mut self) {
        if self.cache.len() <= CACHE_TILES {
            return;
        }
        let mut stamps: Vec<u64> = self.cache.values().map(|v| v.1).collect();
        stamps.sort_unstable();
        let cut = stamps[self.cache.len() - CACHE_TILES];
        self.cache.retain(|_, v| v.1 >= cut);
    }

    /// Tile records cached.
    pub fn cached_tiles(&self) -> usize {
        self.cache.len()
    }
}

/// Whether a tile with corner `o` overlaps the terrain.
fn terrain_overlaps(terrain: &Terrain, o: Vec2) -> bool {
    let (c, h) = (terrain.center, terrain.half_extent());
    o.x < c.x + h.x && o.x + TILE_SIZE > c.x - h.x && o.y < c.y + h.y && o.y + TILE_SIZE > c.y - h.y
}

#[cfg(test)]
mod tests;
