//! `sylva scene pack`: builds a streamed scene's far-field cache ahead of a walk and says
//! what it holds.

use std::path::Path;

use anyhow::Result;

use crate::cli::StreamChoice;

/// Builds the cache beside `scene_file` when stale (always with `force`) and prints a line.
pub fn pack(scene_file: &Path, force: bool, stream: StreamChoice) -> Result<()> {
    let t = std::time::Instant::now();
    let p = sylva_frames::far_pack::pack(scene_file, force, stream.mode())?;
    crate::outln!(
        "{}: {} nodes, {} plants, {:.1} MB{} in {:.1} s",
        p.path.display(),
        p.nodes,
        p.plants,
        p.bytes as f64 / 1e6,
        if p.built { "" } else { " (up to date, not rebuilt)" },
        t.elapsed().as_secs_f64()
    )?;
    Ok(())
}
