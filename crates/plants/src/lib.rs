//! Plant models for Sylva: bracketed L-systems and their turtle, meshes of tapered
//! cylinders and textured leaf quads, generated textures, built-in species, glTF export and
//! a glTF import that is safe for untrusted files. No GPU code.
//!
//! A plant grows from an L-system: derive the string, interpret it with the turtle into a
//! skeleton of segments and organs, and build its meshes; a built-in species does all of it
//! in one call, and its model goes out as a GLB that the safe import reads back:
//!
//! ```
//! use sylva_plants::lsystem::LSystem;
//! use sylva_plants::turtle::{TurtleParams, interpret};
//! use sylva_plants::{PartKind, gltf_io, species};
//!
//! // A bracketed L-system: each branch ends in a leaf.
//! let mut grammar = LSystem::new("F");
//! grammar.add_rule("F=F[+FL]F[-FL]F")?;
//! let text = grammar.derive(3)?;
//! let skeleton = interpret(&text, &TurtleParams { angle_deg: 25.7, ..Default::default() })?;
//! // Every F is rewritten into five and adds two leaves, three times over.
//! assert_eq!(skeleton.segments.len(), 125);
//! assert_eq!(skeleton.organs.len(), 2 + 10 + 50);
//!
//! // A built-in species, to a GLB in memory and back through the import.
//! let (bush, _stats) = species::recipe("bush").expect("a built-in species").build()?;
//! let glb = gltf_io::to_glb(&bush)?;
//! let back = gltf_io::load_gltf_slice(&glb, "bush", &gltf_io::LoadLimits::default())?;
//! assert_eq!(back.triangle_counts().total(), bush.triangle_counts().total());
//! assert!(back.primitives.iter().any(|p| p.kind() == PartKind::Leaf));
//! # Ok::<(), sylva_plants::PlantError>(())
//! ```
#![warn(missing_docs)]

pub mod anchors;
pub mod files;
pub mod gltf_io;
pub mod lod_sets;
pub mod lsystem;
pub mod mesh;
mod model;
mod optics;
pub mod species;
mod split;
pub mod texture;
pub mod turtle;

pub use model::{BoundingSphere, Material, PartCounts, PartKind, PlantModel, Primitive};
pub use optics::{Falloff, LuminanceFit, Optics};
pub use split::{split_at, split_parts};

/// Errors from building, reading or writing plant models.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// The axiom is malformed.
    #[error("axiom `{axiom}`: {why}")]
    Axiom {
        /// The axiom as written.
        axiom: String,
        /// What is wrong.
        why: String,
    },
    /// A production could not be parsed.
    #[error("rule `{rule}`: {why}")]
    Rule {
        /// The production as written.
        rule: String,
        /// What is wrong.
        why: String,
    },
    /// The turtle met a malformed symbol.
    #[error("turtle string at byte {at}: {why}")]
    Turtle {
        /// Byte offset.
        at: usize,
        /// What is wrong.
        why: String,
    },
    /// A size limit was hit.
    #[error("{what} exceeds the limit of {limit}")]
    TooLarge {
        /// What grew too large.
        what: &'static str,
        /// The limit.
        limit: usize,
    },
    /// A glTF file could not be read or is invalid.
    #[error("{file}: {why}")]
    Gltf {
        /// The file.
        file: String,
        /// What is wrong.
        why: String,
    },
    /// Input/output failed.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
}
