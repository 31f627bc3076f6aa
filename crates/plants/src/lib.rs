//! Plant models for Sylva: bracketed L-systems and their turtle, meshes of tapered
//! cylinders and textured leaf quads, generated textures, built-in species, glTF export and
//! a glTF import that is safe for untrusted files. No GPU code.
#![warn(missing_docs)]

pub mod files;
pub mod gltf_io;
pub mod lod_sets;
pub mod lsystem;
pub mod mesh;
mod model;
mod optics;
pub mod species;
pub mod texture;
pub mod turtle;

pub use model::{BoundingSphere, Material, PartCounts, PartKind, PlantModel, Primitive};
pub use optics::{Falloff, LuminanceFit, Optics};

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
