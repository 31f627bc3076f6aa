//! Plant populations for Sylva: the hecs world of plants, terrain, cameras and frustums,
//! visibility and the per-frame [`draws::FrameDraws`] handed to the renderer. No GPU code.

pub mod camera;
pub mod cull;
pub mod draws;
pub mod lod;
pub mod path;
pub mod terrain;
pub mod world;

pub use camera::{Camera, Frustum};
pub use cull::PlantIndex;
pub use draws::{CellDraw, FrameDraws, Instance, PrefixCounts, Representation, SpeciesDraws};
pub use lod::{Cells, CullMode, Lod, LodSettings, LodSpecies};
pub use path::CameraPath;
pub use terrain::{Terrain, TerrainMesh};
pub use world::{Population, SpeciesId, SpeciesInfo, Transform, WorldSphere};

/// Errors of population building.
#[derive(Debug, thiserror::Error)]
pub enum PopulationError {
    /// A parameter is out of range.
    #[error("{0}")]
    Invalid(String),
}
