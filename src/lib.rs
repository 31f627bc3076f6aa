//! The Sylva application: scenes, frames and the command-line tools around the crates.

pub mod frame;
pub mod scene;
