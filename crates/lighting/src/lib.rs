//! The Sylva lighting model: [`model`] is the CPU reference of every shading formula; the
//! GPU side ([`gpu`], [`renderer`]) runs the shadow and lighting passes with their WGSL twins.

pub mod gpu;
pub mod hdr;
pub mod lod_draw;
pub mod model;
mod pipelines;
pub use pipelines::fullscreen_pipeline;
pub mod reference;
pub mod renderer;
pub mod settings;
pub mod shaders;
pub mod shadow_fit;
pub mod sky;
mod textures;

pub use gpu::Gpu;
pub use renderer::{DebugView, FrameSettings, FrameStats, PassTimes, RenderTimings, Renderer, SpeciesAsset};

/// Errors of the GPU side.
#[derive(Debug, thiserror::Error)]
pub enum LightingError {
    /// No adapter at all.
    #[error("{}", gpu::NO_ADAPTER_HELP)]
    NoAdapter,
    /// Device creation, loss, mapping or validation.
    #[error("GPU: {0}")]
    Device(String),
    /// Bad input to the renderer.
    #[error("{0}")]
    Invalid(String),
}
