//! The optics store: luminance falloffs fitted to the ray-traced reference, kept per species
//! in `data/plants/optics.toml` (written by `sylva reference --fit --write`, read whenever a
//! built-in species is loaded).

use std::path::PathBuf;

use anyhow::{Context, Result};
use sylva_plants::LuminanceFit;

use crate::output::write_bytes;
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

/// Stores a fit for a species, keeping the other species' entries.
pub fn write_fit(species: &str, f: &LuminanceFit) -> Result<()> {
    let path = optics_file();
    let mut table: toml::Table = match std::fs::read_to_string(&path) {
        Ok(t) => t.parse().map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?,
        Err(_) => toml::Table::new(),
    };
    table.insert(species.to_string(), toml::Value::try_from(f)?);
    let text = format!(
        "# Luminance falloffs fitted to the ray-traced reference by `sylva reference --fit --write`:\n# f(x) = clamp(scale * x^gamma + offset, 0, 1). The renderer uses them as each species' default.\n{}",
        toml::to_string(&table)?
    );
    write_bytes(text.as_bytes(), &path)
}
