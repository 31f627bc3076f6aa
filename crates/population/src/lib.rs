//! Plant populations for Sylva: the hecs world of plants, terrain, cameras and frustums,
//! visibility and the per-frame [`FrameDraws`] handed to the renderer. No GPU code.
//!
//! A population is plants (entities with a [`Transform`] and a [`SpeciesId`]) on a
//! [`Terrain`]; a [`PlantIndex`] (a BVH over their bounding spheres) culls them against a
//! camera, and [`Lod`] turns what is visible into the frame's [`FrameDraws`]:
//!
//! ```
//! use glam::{Vec2, Vec3};
//! use sylva_population::{Camera, PlantIndex, Population, SpeciesId, SpeciesInfo, Terrain, Transform};
//!
//! // A 200 m square of gentle hills and one species: a 10 m tree, its sphere 5 m up.
//! let terrain = Terrain::hills(200.0, 3.0, 1, Vec2::ZERO);
//! let oak = SpeciesInfo {
//!     name: "oak".into(),
//!     sphere_center: Vec3::new(0.0, 5.0, 0.0),
//!     sphere_radius: 5.0,
//!     weight: 1.0,
//!     scale_range: (0.8, 1.2),
//!     form: Default::default(),
//! };
//! let mut population = Population::new(vec![oak]);
//! population.scatter(&terrain, 5_000, 2.0, 7)?;
//! // One more, planted by hand at the centre.
//! let at = Vec3::new(0.0, terrain.height(0.0, 0.0), 0.0);
//! population.plant(SpeciesId(0), Transform::uniform(at, 0.0, 1.0))?;
//! assert_eq!(population.len(), 5_001);
//!
//! // What a walker at the south edge sees, looking north.
//! let eye = Vec3::new(0.0, terrain.height(0.0, 90.0) + 1.7, 90.0);
//! let camera = Camera { eye, target: Vec3::new(0.0, 2.0, 0.0), fov_y_deg: 60.0, aspect: 16.0 / 9.0, near: 0.1, far: 600.0 };
//! let index = PlantIndex::build(&population);
//! let mut seen = Vec::new();
//! index.cull(&camera.frustum(), &mut seen);
//! // The BVH finds exactly the plants the brute-force sphere test finds.
//! let mut brute = Vec::new();
//! index.cull_brute(&camera.frustum(), &mut brute);
//! seen.sort_unstable();
//! brute.sort_unstable();
//! assert_eq!(seen, brute);
//! assert!(!seen.is_empty() && seen.len() < population.len());
//! # Ok::<(), sylva_population::PopulationError>(())
//! ```
#![warn(missing_docs)]

mod camera;
mod corridor;
mod cull;
mod draws;
mod error;
pub mod ground;
mod heightfield;
mod lod;
mod path;
mod shape;
mod terrain;
mod terrain_tiles;
mod wind;
mod world;

pub use camera::{Camera, DEFAULT_FOV_DEG, DEFAULT_NEAR, EYE_HEIGHT, Frustum, WALKER_FAR, right_up, up_hint};
pub use corridor::Corridor;
pub use cull::PlantIndex;
pub use draws::{
    CellDraw, Foliage, FrameDraws, Instance, MIN_THINNED_POINTS, PrefixCounts, Representation, SpeciesDraws,
    collect_visible,
};
pub use error::PopulationError;
pub use heightfield::{Heightfield, MAX_SAMPLES};
pub use lod::{
    CHUNK_HIDDEN_BELOW, CHUNK_SLABS, COVERAGE_BINS, CROWN_OPACITY, CasterLight, Cells, CoverageGrid, CullMode,
    FAR_NODE, FAR_SIDE_PER_DISTANCE, FarField, FarFieldError, FarNode, FarPoint, HIDDEN_BELOW, Lod, LodSettings,
    LodSpecies, NdcRect, PointChunk, Projector, TRUNK_OPACITY, all_chunks, chunk_boxes, chunk_points, crown_core,
    is_far_node, merge_points, occlusion_bins_for_map, plant_box, trunk_core,
};
pub use path::CameraPath;
pub use shape::{SHAPE_FACTORS, Shape, Warper};
pub use terrain::{Terrain, TerrainMesh};
pub use terrain_tiles::{TILE_QUADS, TILE_VERTICES, TerrainTiles, TileId};
pub use wind::{MAX_WIND_SPEED, Wind};
pub use world::{Form, MAX_SPECIES_IDS, Population, SpeciesId, SpeciesInfo, Transform, WorldSphere};
