//! glTF 2.0 in and out. Import goes through `Gltf::from_slice` on a GLB we split ourselves
//! and resolves every buffer and image with [`resolve::Resolver`], so untrusted files cannot
//! read outside their folder, panic the reader, or make us allocate what they merely claim.

mod checks;
mod export;
mod import;
pub mod resolve;

pub use export::{PART_PREFIX, to_glb, write_glb};
pub use import::{load_gltf, load_gltf_slice};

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
}

impl Default for LoadLimits {
    fn default() -> Self {
        Self {
            max_file_bytes: 256 << 20,
            max_image_side: 8192,
            max_image_bytes: 256 << 20,
            max_triangles: 4_000_000,
            max_node_depth: 64,
        }
    }
}
