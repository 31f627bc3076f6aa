//! glTF 2.0 in and out. Import goes through `Gltf::from_slice` on a GLB we split ourselves
//! and resolves every buffer and image with [`resolve::Resolver`], so untrusted files cannot
//! read outside their folder, panic the reader, or make us allocate what they merely claim.

mod checks;
mod export;
mod extensions;
mod import;
mod material;
mod mesh_ops;
mod placements;
mod primitive;
pub mod resolve;
mod scene_glb;

pub use export::{PART_PREFIX, to_glb, write_glb};
pub use extensions::{Extensions, IGNORED, SUPPORTED};
pub use import::{load_gltf, load_gltf_slice, load_gltf_with};
pub use material::check_part_map;
pub use placements::{Placement, read_placements};
pub use scene_glb::{Instances, MeshSource, PointCloud, SceneMesh, SharedMesh, instance_bytes, scene_glb};

use crate::model::PartKind;

/// Materials given a part by name (a scene's `[species.parts]`), overriding the guess.
pub type PartMap = std::collections::HashMap<String, PartKind>;

/// What a load read: the file's extensions, each material's part and why, what was ignored.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct LoadReport {
    /// Used, required and ignored extensions.
    pub extensions: Extensions,
    /// Per material, in the order first used.
    pub materials: Vec<MaterialReport>,
    /// Parts of the file that were skipped (cameras, skins, animations).
    pub notes: Vec<String>,
}

/// One material's part.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MaterialReport {
    /// The material's name.
    pub name: String,
    /// The part it was given.
    pub part: PartKind,
    /// Why: a tag, its name, its alpha mode, or the scene's mapping.
    pub why: String,
    /// `OPAQUE`, `MASK` or `BLEND`.
    pub alpha_mode: String,
    /// Whether it is double-sided.
    pub double_sided: bool,
}

/// Bounds on what a model file may make us read or allocate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadLimits {
    /// Largest model, buffer or image file, in bytes.
    pub max_file_bytes: u64,
    /// Largest image side, in pixels.
    pub max_image_side: u32,
    /// Largest decoded image, in bytes.
    pub max_image_bytes: u64,
    /// Most triangles in one model (all primitives, all instances of meshes in the scene).
    pub max_triangles: usize,
    /// Deepest node hierarchy.
    pub max_node_depth: usize,
    /// Most node visits in the walk through the scene graph (a node reached along several
    /// paths is visited once per path, so a small file can name a huge walk).
    pub max_node_visits: usize,
}

impl Default for LoadLimits {
    fn default() -> Self {
        Self {
            max_file_bytes: 256 << 20,
            max_image_side: 8192,
            max_image_bytes: 256 << 20,
            max_triangles: 4_000_000,
            max_node_depth: 64,
            max_node_visits: 100_000,
        }
    }
}
