//! `[terrain]`: hills of a size and relief, or a DEM (GeoTIFF, or a PNG with its georeference).

use std::path::Path;

use anyhow::{Context, Result, bail};
use glam::Vec2;
use sylva_population::Terrain;

use super::schema::SceneFile;
use super::{finite, positive};
use crate::crs::SceneFrame;
use crate::dem::{PngGeoref, load_dem};
use crate::report::DemReport;

/// Highest hills, metres (beyond, the camera sees sky or the underside of the ground).
const MAX_RELIEF: f32 = 2000.0;
/// Widest built-in terrain, metres.
const MAX_TERRAIN_SIZE: f32 = 200_000.0;

/// The terrain of `[terrain]`: hills, or a DEM (which also fixes the scene's origin and,
/// unless the scene names one, its CRS).
pub(super) fn terrain_of(
    file: &SceneFile,
    ctx: &dyn Fn(&str) -> String,
    base: &Path,
) -> Result<(Terrain, SceneFrame, Option<DemReport>)> {
    let t = &file.terrain;
    let crs = file.crs.as_deref();
    let Some(hm) = &t.heightmap else {
        let size = positive(
            t.size.with_context(|| format!("{}: missing (or give a heightmap)", ctx("terrain.size")))?,
            &ctx("terrain.size"),
        )?;
        if size > MAX_TERRAIN_SIZE {
            bail!("{}: {size} m is over the limit of {} km", ctx("terrain.size"), MAX_TERRAIN_SIZE / 1000.0);
        }
        let relief = finite(t.relief.unwrap_or(0.0), &ctx("terrain.relief"))?;
        if !(0.0..=MAX_RELIEF).contains(&relief) {
            bail!("{}: {relief} m must lie in 0..{MAX_RELIEF}", ctx("terrain.relief"));
        }
        let seed = file.seed.unwrap_or(1);
        let frame = SceneFrame::new(crs, (0.0, 0.0)).with_context(|| ctx("crs"))?;
        return Ok((Terrain::hills(size, relief, seed as u32, Vec2::ZERO), frame, None));
    };
    if t.size.is_some() || t.relief.is_some() {
        bail!("{}: a heightmap sets the terrain's size and relief; remove `size` and `relief`", ctx("terrain"));
    }
    let png = match (&t.origin, t.pixel_size) {
        (Some(o), Some(ps)) => {
            let o = match o[..] {
                [x, y] => (x, y),
                _ => bail!("{}: {} numbers where two are expected ([east, north])", ctx("terrain.origin"), o.len()),
            };
            Some(PngGeoref {
                origin: o,
                pixel_size: ps,
                height_scale: t.height_scale.unwrap_or(1.0),
                height_offset: t.height_offset.unwrap_or(0.0),
            })
        }
        (None, None) => None,
        _ => bail!("{}: give both `origin` and `pixel_size` (a PNG heightmap), or neither (a GeoTIFF)", ctx("terrain")),
    };
    let full = base.join(hm);
    let dem = load_dem(&full, png).with_context(|| ctx("terrain.heightmap"))?;
    let crs = match (crs, dem.epsg) {
        (Some(c), Some(e)) => {
            if crate::crs::epsg_code(c) != Some(e as u16) {
                bail!(
                    "{}: `{c}` but {} is in EPSG:{e}; reproject one of them (gdalwarp -t_srs {c})",
                    ctx("crs"),
                    hm.display()
                );
            }
            Some(c.to_string())
        }
        (Some(c), None) => Some(c.to_string()),
        (None, Some(e)) => Some(format!("EPSG:{e}")),
        (None, None) => None,
    };
    let frame = SceneFrame::new(crs.as_deref(), dem.center()).with_context(|| ctx("crs"))?;
    let report = DemReport::of(&dem, &hm.display().to_string());
    Ok((Terrain::from_heightfield(dem.heights, Vec2::ZERO), frame, Some(report)))
}
