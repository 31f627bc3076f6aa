//! The Sylva application: scenes, frames, figures, benchmarks and output files, around the
//! crates that do the work.

pub mod bench;
pub mod bench_cull;
pub mod bench_lod;
pub mod figures;
pub mod fly;
pub mod frame;
pub mod inspect;
pub mod output;
pub mod plot;
pub mod scene;
pub mod scene_file;
pub mod view;
