//! The optics store: luminance falloffs fitted to the ray-traced reference, kept per species
//! in `data/plants/optics.toml` (written by `sylva reference --fit --write`, read whenever a
//! built-in species is loaded).

use anyhow::Result;
use sylva_plants::LuminanceFit;

use crate::output::write_bytes;
use sylva_scene::optics_file;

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
