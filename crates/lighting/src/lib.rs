//! The Sylva lighting model: [`model`] is the CPU reference of every shading formula; the
//! GPU side ([`Gpu`], [`Renderer`]) runs the shadow, lighting and tone-mapping passes with
//! their WGSL twins. `docs/ARCHITECTURE.md` shows the passes and who owns what.
#![warn(missing_docs)]

pub mod atmosphere;
pub mod cascades;
mod error;
mod gpu;
pub mod gpu_types;
mod instances;
mod layouts;
pub mod model;
mod passes;
pub mod reference;
mod renderer;
mod settings;
pub mod shaders;
mod shadow_fit;
pub mod sky;
mod species_gpu;
pub mod sun_map;
pub mod sward;
mod targets;
mod terrain_gpu;
mod textures;
mod timestamps;
pub mod wind;

pub use cascades::CascadeConfig;
pub use error::{LightingError, NO_ADAPTER_HELP};
pub use gpu::{Gpu, adapter_score};
pub use passes::tonemap::{EXPOSURE_KEY, EXPOSURE_WINDOW, exposure_from_window};
pub use renderer::{CascadePlan, Renderer, ShadowPlan, WIND_TEXELS};
pub use settings::{
    DebugView, FrameSettings, FrameStats, GroundCoverAsset, PassTimes, RenderTimings, RendererConfig, SceneAssets,
    SpeciesAsset, TerrainAsset,
};
pub use shadow_fit::LightFit;
pub use targets::{COLOR_FORMAT, DEPTH_FORMAT, HDR_FORMAT};
pub use textures::{linear_to_srgb8, srgb_to_linear};
