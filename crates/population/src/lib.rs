//! Plant populations for Sylva: the hecs world of plants, terrain, cameras and frustums,
//! visibility and the per-frame [`FrameDraws`] handed to the renderer. No GPU code.
#![warn(missing_docs)]

mod camera;
mod corridor;
mod cull;
mod draws;
mod heightfield;
mod lod;
mod path;
mod terrain;
mod terrain_tiles;
mod world;

pub use camera::{Camera, DEFAULT_FOV_DEG, DEFAULT_NEAR, EYE_HEIGHT, Frustum, WALKER_FAR, right_up, up_hint};
pub use corridor::Corridor;
pub use cull::PlantIndex;
pub use draws::{CellDraw, FrameDraws, Instance, PrefixCounts, Representation, SpeciesDraws, collect_visible};
pub use heightfield::{Heightfield, MAX_SAMPLES};
pub use lod::{CasterLight, Cells, CullMode, Lod, LodSettings, LodSpecies};
pub use path::CameraPath;
pub use terrain::{Terrain, TerrainMesh};
pub use terrain_tiles::{TILE_QUADS, TILE_VERTICES, TerrainTiles, TileId};
pub use world::{Population, SpeciesId, SpeciesInfo, Transform, WorldSphere};

/// Errors of population building.
#[derive(Debug, thiserror::Error)]
pub enum PopulationError {
    /// A parameter is out of range.
    #[error("{0}")]
    Invalid(String),
}
