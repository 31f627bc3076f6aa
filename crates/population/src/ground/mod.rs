//! Ground vegetation: grass blades made per ground tile from the tile's index and the seed,
//! never stored per blade, and drawn by distance as Deussen et al. drew meadows: polygons near
//! the eye, one line a blade further out (a random prefix of each tile's blades, thinned so
//! that the lines cover what the blades would), then nothing but the cover-tinted ground.
//!
//! [`GroundCover`] keeps the cover types, the field that says which cover grows where, the
//! trunks to keep clear and a cache of tile records; [`GroundCover::select`] picks the tiles a
//! frame needs into [`GroundDraws`] (part of [`crate::FrameDraws`]). The blades themselves are
//! made on the GPU from the records; [`blade`] and [`band`] are their CPU reference.

mod blade;
mod tile;

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

pub use blade::{Blade, CLUMP_RADIUS, CLUMPS_PER_TILE, blade, pcg, tile_seed, unit};
pub use tile::{COVER_GRID, GroundTile, HEIGHT_GRID, MAX_TRUNKS, TILE_SIZE, TileKey};

use crate::PopulationError;
use crate::camera::Camera;
use crate::terrain::Terrain;

/// Cover index of bare ground.
pub const NO_COVER: u8 = 0;
/// Most cover types of a scene, "none" included (the GPU table's size).
pub const MAX_COVERS: usize = 16;
/// Blade densities accepted, blades per m².
pub const DENSITY_RANGE: (f32, f32) = (1.0, 20_000.0);

/// A ground cover type: how its blades grow.
#[derive(Debug, Clone, PartialEq)]
pub struct CoverParams {
    /// Its name in scene files.
    pub name: String,
    /// Blades per m².
    pub density: f32,
    /// Blade heights (least, greatest), metres.
    pub height: (f32, f32),
    /// Mean blade width at the base, metres.
    pub width: f32,
    /// Mean horizontal reach of a tip as a share of its height.
    pub bend: f32,
    /// Linear RGB at the base of a blade and at its tip.
    pub base_color: [f32; 3],
    /// Linear RGB at the tip.
    pub tip_color: [f32; 3],
    /// How far a blade's colour varies (0: all alike, 1: ±50 % brightness).
    pub color_variation: f32,
    /// Share of blades drawn into clumps (0: uniform).
    pub clumping: f32,
    /// Distance between north–south rows, metres (0: no rows).
    pub row_spacing: f32,
    /// Share of a tile's candidates this cover keeps: its density over the table's largest
    /// (set by [`GroundCover::new`]).
    pub accept: f32,
}

impl CoverParams {
    /// Leaf area index of the sward: blade area per ground area (a blade tapers to a point,
    /// so it has half its base width times its height).
    pub fn leaf_area_index(&self) -> f32 {
        self.density * self.width * 0.5 * 0.5 * (self.height.0 + self.height.1)
    }

    /// Checks ranges; the error names the cover and the value.
    pub fn check(&self) -> Result<(), PopulationError> {
        let bad = |what: &str, v: f32| {
            Err(PopulationError::Invalid(format!("cover {:?}: {what} {v} is out of range", self.name)))
        };
        let (lo, hi) = DENSITY_RANGE;
        if !(self.density >= lo && self.density <= hi) {
            return bad(&format!("density (blades per m², {lo}..{hi})"), self.density);
        }
        if !(self.height.0 > 0.0 && self.height.1 >= self.height.0 && self.height.1 <= 5.0) {
            return bad("height (0 < least ≤ greatest ≤ 5 m)", self.height.1);
        }
        if !(self.width > 0.0 && self.width <= 0.1) {
            return bad("width (0 < w ≤ 0.1 m)", self.width);
        }
        for (what, v) in [
            ("bend (0..1)", self.bend),
            ("color_variation (0..1)", self.color_variation),
            ("clumping (0..1)", self.clumping),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(what, v);
            }
        }
        if !(self.row_spacing >= 0.0 && self.row_spacing <= 10.0) {
            return bad("row_spacing (0..10 m)", self.row_spacing);
        }
        for c in self.base_color.iter().chain(&self.tip_color) {
            if !(0.0..=1.0).contains(c) {
                return bad("colour component (0..1)", *c);
            }
        }
        Ok(())
    }
}

/// Which cover grows at a world (x, z): an index into the cover table ([`NO_COVER`]: none).
pub trait CoverField: Send + Sync {
    /// The cover at world (x, z).
    fn cover_at(&self, p: Vec2) -> u8;
}

/// One cover everywhere.
#[derive(Debug, Clone, Copy)]
pub struct UniformCover(pub u8);

impl CoverField for UniformCover {
    fn cover_at(&self, _: Vec2) -> u8 {
        self.0
    }
}

/// Trunks to keep clear of blades, by the tiles they reach into.
#[derive(Debug, Clone, Default)]
pub struct TrunkGrid {
    tiles: HashMap<TileKey, Vec<[f32; 3]>>,
}

impl TrunkGrid {
    /// Adds a trunk at world (x, z) of radius `r` metres.
    pub fn add(&mut self, at: Vec2, r: f32) {
        if r.is_nan() || r <= 0.0 || !at.is_finite() {
            return;
        }
        let r = r.min(TILE_SIZE);
        let lo = ((at - r) / TILE_SIZE).floor();
        let hi = ((at + r) / TILE_SIZE).floor();
        for iz in lo.y as i32..=hi.y as i32 {
            for ix in lo.x as i32..=hi.x as i32 {
                self.tiles.entry((ix, iz)).or_default().push([at.x, at.y, r]);
            }
        }
    }

    /// Trunks reaching into the tile whose corner is `origin` (world x, z, radius).
    pub fn near(&self, origin: Vec2, _size: f32) -> Vec<[f32; 3]> {
        let key = ((origin.x / TILE_SIZE).round() as i32, (origin.y / TILE_SIZE).round() as i32);
        self.tiles.get(&key).cloned().unwrap_or_default()
    }

    /// Trunks in the grid (each counted once per tile it reaches).
    pub fn len(&self) -> usize {
        self.tiles.values().map(Vec::len).sum()
    }

    /// Whether no trunk was added.
    pub fn is_empty(&self) -> bool {
        self.tiles.is_empty()
    }
}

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
        }
    }
}

impl GroundSettings {
    /// Every blade in range as a polygon: the reference the bands are measured against.
    pub fn all_polygons(mut self) -> Self {
        self.polygon_distance = self.line_distance;
        self.budget = self.budget.max(8_000_000);
        self
    }
}

/// A frame's band constants, shared by [`band`] and the GPU.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GroundFrame {
    /// See [`GroundSettings::polygon_distance`].
    pub polygon_distance: f32,
    /// See [`GroundSettings::line_distance`].
    pub line_distance: f32,
    /// Angle of one pixel, radians.
    pub pixel_angle: f32,
    /// Line width in pixels.
    pub line_px: f32,
    /// Share of blades kept by the budget (1: none thinned).
    pub thin: f32,
    /// Candidates per tile: the largest density times a tile's area.
    pub candidates: u32,
}

/// How a blade is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Band {
    /// A tapered, curved strip.
    Polygon,
    /// One line.
    Line,
    /// Not at all (thinned away, or beyond the lines).
    None,
}

/// Share of blades drawn as lines at distance `d` for blades `width` wide: the blade's width
/// in pixels over the line's (so lines cover what the blades would), faded out over the last
/// quarter of the line band.
pub fn line_fraction(d: f32, width: f32, f: &GroundFrame) -> f32 {
    let px = width / (d.max(1e-3) * f.pixel_angle * f.line_px);
    let fade = ((f.line_distance - d) / (0.25 * f.line_distance)).clamp(0.0, 1.0);
    px.clamp(0.0, 1.0) * fade * f.thin
}

/// The band of blade `rank` (of `f.candidates` in its tile) of a cover whose blades are
/// `width` wide on average, `d` metres from the eye. The twin of `band` in `grass_select.wgsl`.
pub fn band(d: f32, rank: u32, width: f32, f: &GroundFrame) -> Band {
    let n = f.candidates as f32;
    if d < f.polygon_distance {
        return if (rank as f32) < n * f.thin { Band::Polygon } else { Band::None };
    }
    if d >= f.line_distance {
        return Band::None;
    }
    if (rank as f32) < n * line_fraction(d, width, f) { Band::Line } else { Band::None }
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

/// Most tile records cached (about 1.2 KB each).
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
