//! The grid of ground tiles: their side and their keys.

/// Side of a ground tile, metres.
pub const TILE_SIZE: f32 = 4.0;

/// Index of a tile: world (x, z) of its corner is `(ix, iz) × TILE_SIZE`.
pub type TileKey = (i32, i32);
