//! The optics store: luminance falloffs fitted to the ray-traced reference, kept per species
//! in `data/plants/optics.toml` (read whenever a built-in species is loaded).

use std::path::PathBuf;

use anyhow::{Context, Result};
use sylva_plants::LuminanceFit;

use crate::plants_dir;

/// The optics overrides file the renderer reads.
pub fn optics_file() -> PathBuf {
    plants_dir().join("optics.toml")
}

/// Reads a stored fit for a species, if any.
pub fn stored_fit(species: &str) -> Result<Option<LuminanceFit>> {
    let path = optics_file();
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).with_context(|| path.display().to_string())?;
    let table: toml::Table = text.parse().map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let Some(entry) = table.get(species) else { return Ok(None) };
    let fit: LuminanceFit =
        entry.clone().try_into().map_err(|e| anyhow::anyhow!("{}: [{species}]: {e}", path.display()))?;
    for (k, v) in [("gamma", fit.gamma), ("scale", fit.scale), ("offset", fit.offset)] {
        if !v.is_finite() {
            anyhow::bail!("{}: [{species}].{k} is not finite", path.display());
        }
    }
    Ok(Some(fit))
}
