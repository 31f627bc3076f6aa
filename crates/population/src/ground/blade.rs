//! One blade of a ground tile, made from the tile's record and the blade's number alone: the
//! CPU reference of `shaders/grass_select.wgsl`, which makes the same blades on the GPU (the
//! same integer hash, the same float steps; `tests/frames/ground.rs` compares them).

use glam::{Vec2, Vec3};

use super::grid::TILE_SIZE;
use super::hash::{pcg, unit};
use super::tile::{COVER_GRID, GroundTile};
use super::{CoverParams, NO_COVER};

/// Clumps per tile when a cover clumps; blades of a clump lie within `CLUMP_RADIUS`.
pub const CLUMPS_PER_TILE: u32 = 12;
/// Radius of a clump, metres.
pub const CLUMP_RADIUS: f32 = 0.3;

/// A blade: where it stands and its shape. Positions are world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blade {
    /// Base of the blade on the ground (world).
    pub base: Vec3,
    /// Height above the base, metres (before bending).
    pub height: f32,
    /// Width at the base, metres.
    pub width: f32,
    /// Horizontal reach of the tip as a share of the height (0: upright).
    pub bend: f32,
    /// Direction the blade faces and bends toward, radians about +Y.
    pub yaw: f32,
    /// Colour variation in [0, 1) (0.5: the cover's own colours).
    pub tint: f32,
    /// Index of its cover in the table (never [`NO_COVER`]).
    pub cover: u8,
    /// Its number in the tile: blades are a random order, so any prefix is an even thinning.
    pub rank: u32,
}

/// Blade `k` of `tile` under cover table `covers` (index 0 is "none"), or `None` where the
/// cover is none, its density takes fewer blades than the tile's candidates, or a trunk
/// stands.
pub fn blade(tile: &GroundTile, covers: &[CoverParams], k: u32) -> Option<Blade> {
    let base = pcg(tile.seed ^ pcg(k));
    let r = |i: u32| pcg(base.wrapping_add(i));
    let mut local = Vec2::new(unit(r(0)), unit(r(1))) * TILE_SIZE;
    let cover_at = |p: Vec2| {
        let c = (p / TILE_SIZE * COVER_GRID as f32).floor();
        let (cx, cz) =
            (c.x.clamp(0.0, (COVER_GRID - 1) as f32) as usize, c.y.clamp(0.0, (COVER_GRID - 1) as f32) as usize);
        tile.covers[cz * COVER_GRID + cx]
    };
    let c0 = cover_at(local);
    if c0 == NO_COVER {
        return None;
    }
    let p0 = covers.get(c0 as usize)?;
    if unit(r(2)) < p0.clumping {
        // Drawn to one of the tile's clumps; wrapped inside the tile, so the tile keeps its
        // count and the density stays even at the scale of a tile.
        let c = r(3) % CLUMPS_PER_TILE;
        let cs = pcg(tile.seed.wrapping_add(0x2545_f491).wrapping_add(c));
        let center = Vec2::new(unit(cs), unit(pcg(cs))) * TILE_SIZE;
        let (rad, ang) = (CLUMP_RADIUS * unit(r(4)).sqrt(), unit(r(5)) * std::f32::consts::TAU);
        let p = center + Vec2::new(ang.cos(), ang.sin()) * rad;
        local = Vec2::new(p.x.rem_euclid(TILE_SIZE), p.y.rem_euclid(TILE_SIZE));
    }
    let ci = cover_at(local);
    if ci == NO_COVER {
        return None;
    }
    let p = covers.get(ci as usize)?;
    if p.row_spacing > 0.0 {
        // Rows run north–south on a world grid, so they continue across tiles.
        let s = p.row_spacing;
        let x = tile.origin.x + local.x;
        let row = (x / s + 0.5).floor() * s + (unit(r(6)) - 0.5) * 0.2 * s;
        local.x = (row - tile.origin.x).clamp(0.0, TILE_SIZE * 0.999_999);
        if cover_at(local) != ci {
            return None;
        }
    }
    if unit(r(7)) >= p.accept {
        return None;
    }
    for t in &tile.trunks {
        let d = local - Vec2::new(t[0], t[1]);
        if d.dot(d) < t[2] * t[2] {
            return None;
        }
    }
    let y = tile.height_at(local);
    Some(Blade {
        base: Vec3::new(tile.origin.x + local.x, y, tile.origin.y + local.y),
        height: p.height.0 + (p.height.1 - p.height.0) * unit(r(8)),
        width: p.width * (0.7 + 0.6 * unit(r(9))),
        bend: p.bend * (0.5 + unit(r(10))),
        yaw: unit(r(11)) * std::f32::consts::TAU,
        tint: unit(r(12)),
        cover: ci,
        rank: k,
    })
}
