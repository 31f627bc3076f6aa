//! The shipped plant models and optics store, embedded in every binary, so that an
//! installed or moved `sylva` needs no source tree. `SYLVA_DATA` names a data directory
//! that replaces them (its `plants/NAME.glb` and `plants/optics.toml`, laid out as the
//! checkout's `data/`): what `sylva species export --out DIR/plants` and `sylva reference
//! --fit --write` write.

use std::borrow::Cow;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};

/// The environment variable naming a data directory in place of the embedded data.
pub const DATA_ENV: &str = "SYLVA_DATA";

/// Each built-in species' model as shipped in `data/plants/NAME.glb`.
const MODELS: &[(&str, &[u8])] = &[
    ("beech", include_bytes!("../../../data/plants/beech.glb")),
    ("birch", include_bytes!("../../../data/plants/birch.glb")),
    ("broadleaf", include_bytes!("../../../data/plants/broadleaf.glb")),
    ("bush", include_bytes!("../../../data/plants/bush.glb")),
    ("buttercup", include_bytes!("../../../data/plants/buttercup.glb")),
    ("conifer", include_bytes!("../../../data/plants/conifer.glb")),
    ("cornflower", include_bytes!("../../../data/plants/cornflower.glb")),
    ("douglas_fir", include_bytes!("../../../data/plants/douglas_fir.glb")),
    ("oak", include_bytes!("../../../data/plants/oak.glb")),
    ("pine", include_bytes!("../../../data/plants/pine.glb")),
    ("poppy", include_bytes!("../../../data/plants/poppy.glb")),
    ("spruce", include_bytes!("../../../data/plants/spruce.glb")),
];

/// The shipped optics store (`data/plants/optics.toml`).
const OPTICS: &str = include_str!("../../../data/plants/optics.toml");

/// The data directory `SYLVA_DATA` names, if set (and not empty).
pub fn data_dir() -> Option<PathBuf> {
    std::env::var_os(DATA_ENV).filter(|v| !v.is_empty()).map(PathBuf::from)
}

/// Where the shipped models' folder is when read from a data directory: `SYLVA_DATA/plants`,
/// else `data/plants` under the current directory (a checkout's, for `species export`).
pub fn plants_dir() -> PathBuf {
    data_dir().unwrap_or_else(|| PathBuf::from("data")).join("plants")
}

/// The names of the embedded models.
pub fn shipped_models() -> impl Iterator<Item = &'static str> {
    MODELS.iter().map(|(n, _)| *n)
}

/// A built-in species' model bytes and where they came from: `SYLVA_DATA/plants/NAME.glb`
/// when `SYLVA_DATA` is set, else the embedded copy.
pub fn model_bytes(name: &str) -> Result<(Cow<'static, [u8]>, String)> {
    if let Some(dir) = data_dir() {
        let path = dir.join("plants").join(format!("{name}.glb"));
        if !path.exists() {
            bail!(
                "{}: missing ({DATA_ENV} is set; `sylva species export --out {}` writes the built-in models there)",
                path.display(),
                dir.join("plants").display()
            );
        }
        let bytes = std::fs::read(&path).with_context(|| path.display().to_string())?;
        return Ok((Cow::Owned(bytes), path.display().to_string()));
    }
    match MODELS.iter().find(|(n, _)| *n == name) {
        Some((_, bytes)) => Ok((Cow::Borrowed(bytes), format!("{name}.glb (built in)"))),
        None => bail!("no shipped model for `{name}`"),
    }
}

/// The optics store's text and where it came from: `SYLVA_DATA/plants/optics.toml` when
/// `SYLVA_DATA` is set (`None` where that file does not exist), else the embedded copy.
pub fn optics_text() -> Result<Option<(Cow<'static, str>, String)>> {
    match data_dir() {
        Some(dir) => {
            let path = dir.join("plants").join("optics.toml");
            if !path.exists() {
                return Ok(None);
            }
            let text = std::fs::read_to_string(&path).with_context(|| path.display().to_string())?;
            Ok(Some((Cow::Owned(text), path.display().to_string())))
        }
        None => Ok(Some((Cow::Borrowed(OPTICS), "optics.toml (built in)".to_string()))),
    }
}

#[cfg(test)]
mod tests {
    /// Every embedded model is a GLB, and every built-in species has one.
    #[test]
    fn every_built_in_species_has_an_embedded_model() {
        for r in sylva_plants::species::builtin() {
            let (bytes, from) = super::model_bytes(r.name).unwrap();
            assert!(bytes.starts_with(b"glTF"), "{from}");
        }
        assert_eq!(super::shipped_models().count(), sylva_plants::species::builtin().len());
    }
}
