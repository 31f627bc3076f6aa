//! Sylva's frame engine: a scene and a camera in, frames out. [`Frames`] holds a scene's
//! renderer with its plant index, level-of-detail, shadow-caster and ground state; each
//! frame is culled, its level of detail chosen for the view and the sun's cascades, far
//! cells built when first seen, then drawn and read back ([`render_frame`],
//! [`draw_frame`]). A streamed scene loads and releases cells around the eye ([`stream`])
//! and reads its far field from a cache file ([`far_pack`]). Files are written through one
//! writer ([`output`]).
#![warn(missing_docs)]

mod config;
mod draw;
pub mod far_pack;
mod frames;
pub mod ground;
pub mod output;
pub mod progress;
pub mod shadow_policy;
pub mod stream;

pub use config::FramesConfig;
pub use draw::{StageTimes, cell_points, draw_frame, draw_frame_timed, render_frame};
pub use frames::Frames;
pub use shadow_policy::{caster_generation, receiver_heights};

/// Threads loading stream cells (in a fly, the benches and the far field's build): one
/// core is the frame loop's and the software rasteriser's.
pub fn stream_threads() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get().saturating_sub(1).clamp(2, 8))
}
