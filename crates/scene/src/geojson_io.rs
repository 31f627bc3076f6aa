//! GeoJSON files: read bounded, features' positions placed in the scene's CRS (WGS84 by
//! RFC 7946, or the scene's own CRS where the file carries a legacy `crs` member naming it).

use std::path::Path;

use anyhow::{Context, Result, bail};
use geojson::{FeatureCollection, GeoJson, Position};

use crate::crs::{SceneFrame, epsg_code};

/// Largest GeoJSON file read, bytes.
const MAX_GEOJSON_BYTES: u64 = 1 << 30;

/// A feature collection and how to place its positions.
pub struct GeoFile {
    /// The features.
    pub collection: FeatureCollection,
    /// Positions are already in the scene's CRS (a legacy `crs` member equal to the scene's).
    native: bool,
}

/// Reads a GeoJSON FeatureCollection (a lone Feature counts as a collection of one).
pub fn read_geojson(path: &Path, frame: &SceneFrame) -> Result<GeoFile> {
    let bytes = sylva_plants::files::read_limited(path, MAX_GEOJSON_BYTES)?;
    let text = std::str::from_utf8(&bytes).context("not UTF-8 text")?;
    let gj: GeoJson = text.parse().context("GeoJSON")?;
    let collection = match gj {
        GeoJson::FeatureCollection(c) => c,
        GeoJson::Feature(f) => FeatureCollection { bbox: None, features: vec![f], foreign_members: None },
        GeoJson::Geometry(_) => bail!("a bare geometry: wrap it in a Feature with properties"),
    };
    let legacy = collection
        .foreign_members
        .as_ref()
        .and_then(|m| m.get("crs"))
        .and_then(|c| c.pointer("/properties/name"))
        .and_then(|n| n.as_str())
        .map(|s| s.to_string());
    let native = match legacy.as_deref() {
        None => false,
        Some(name) => {
            let code = epsg_code(name);
            let scene = frame.crs.as_deref().and_then(epsg_code);
            if code == Some(4326) || name.contains("CRS84") {
                false
            } else if code.is_some() && code == scene {
                true
            } else {
                bail!(
                    "its `crs` member says {name}, the scene's CRS is {}: reproject it to WGS84 (RFC 7946) or to the scene's CRS",
                    frame.crs.as_deref().unwrap_or("unset")
                );
            }
        }
    };
    Ok(GeoFile { collection, native })
}

impl GeoFile {
    /// Scene coordinates of a position.
    pub fn place(&self, frame: &SceneFrame, p: &Position) -> Result<(f64, f64)> {
        let s = p.as_slice();
        if s.len() < 2 {
            bail!("a position with {} numbers", s.len());
        }
        if self.native {
            if !(s[0].is_finite() && s[1].is_finite()) {
                bail!("position ({}, {}) is not finite", s[0], s[1]);
            }
            Ok((s[0], s[1]))
        } else {
            frame.from_wgs84(s[0], s[1])
        }
    }
}
