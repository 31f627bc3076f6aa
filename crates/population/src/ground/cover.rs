//! Cover types, the field of which grows where, and the trunks blades keep clear of.

use std::collections::HashMap;

use glam::Vec2;

use super::DENSITY_RANGE;
use super::grid::{TILE_SIZE, TileKey};
use crate::error::PopulationError;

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

    /// Trunks reaching into tile `key` (world x, z, radius).
    pub fn near(&self, key: TileKey) -> Vec<[f32; 3]> {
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
