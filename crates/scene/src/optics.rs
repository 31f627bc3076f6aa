//! The optics store: luminance falloffs fitted to the ray-traced reference, kept per species
//! in `plants/optics.toml` (embedded, or in `SYLVA_DATA`: see [`crate::shipped`]), read
//! whenever a built-in species is loaded.

use std::path::PathBuf;

use anyhow::Result;
use sylva_plants::LuminanceFit;

use crate::shipped::{optics_text, plants_dir};

/// Where `sylva reference --fit --write` stores fits: `SYLVA_DATA/plants/optics.toml`, else
/// `data/plants/optics.toml` under the current directory (a checkout's, embedded at the
/// next build).
pub fn optics_file() -> PathBuf {
    plants_dir().join("optics.toml")
}

/// Reads a stored fit for a species, if any.
pub fn stored_fit(species: &str) -> Result<Option<LuminanceFit>> {
    let Some((text, from)) = optics_text()? else { return Ok(None) };
    let path = std::path::Path::new(&from);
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
