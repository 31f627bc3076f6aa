//! `[camera]`: the walk (keys in scene coordinates, a GeoJSON LineString, or the default
//! walk), its eye height and the clearance kept free of plants along it.

use std::path::Path;

use anyhow::{Context, Result, bail};
use sylva_population::{CameraPath, Terrain};

use super::schema::CameraSpec;
use super::{finite, positive};
use crate::crs::SceneFrame;

/// Highest eye above the ground, metres.
const MAX_EYE_HEIGHT: f32 = 1000.0;
/// Widest clearance either side of the walk, metres.
const MAX_CLEARANCE: f32 = 50.0;

/// The camera path of `[camera]`: keys in scene coordinates or a GeoJSON LineString.
pub(super) fn camera_of(
    c: &CameraSpec,
    ctx: &dyn Fn(&str) -> String,
    base: &Path,
    frame: &SceneFrame,
    terrain: &Terrain,
) -> Result<CameraPath> {
    let mut ground = Vec::new();
    match (&c.keys, &c.path) {
        (Some(keys), None) => {
            for (k, key) in keys.iter().enumerate() {
                let f = |i: usize| ctx(&format!("camera.keys[{k}][{i}]"));
                let key = match key[..] {
                    [a, b] => [a, b],
                    _ => bail!(
                        "{}: {} numbers where two are expected ([a, b])",
                        ctx(&format!("camera.keys[{k}]")),
                        key.len()
                    ),
                };
                if !key[0].is_finite() {
                    bail!("{}: {} is not a finite number", f(0), key[0]);
                }
                if !key[1].is_finite() {
                    bail!("{}: {} is not a finite number", f(1), key[1]);
                }
                ground.push((ctx(&format!("camera.keys[{k}]")), (key[0], key[1])));
            }
        }
        (None, Some(p)) => {
            let what = ctx("camera.path");
            let gj = crate::geojson_io::read_geojson(&base.join(p), frame).with_context(|| what.clone())?;
            let line = gj.collection.features.iter().find_map(|f| match f.geometry.as_ref().map(|g| &g.value) {
                Some(geojson::GeometryValue::LineString { coordinates }) => Some(coordinates),
                _ => None,
            });
            let line = line.with_context(|| format!("{what}: no LineString feature"))?;
            for (k, pos) in line.iter().enumerate() {
                let at = gj.place(frame, pos).with_context(|| format!("{what}: position {k}"))?;
                ground.push((format!("{what}: position {k}"), at));
            }
        }
        (None, None) => {
            // The default walk, with this section's eye height and clearance.
            let walk = CameraPath::default_walk(terrain);
            ground.extend(
                walk.keys
                    .iter()
                    .enumerate()
                    .map(|(k, p)| (ctx(&format!("camera (default walk, key {k})")), frame.to_scene(p.x, p.y))),
            );
        }
        _ => bail!("{}: give one of `keys` and `path`, not both", ctx("camera")),
    }
    if ground.is_empty() {
        bail!("{}: at least one key is needed", ctx("camera.keys"));
    }
    let mut keys = Vec::new();
    for (what, (e, n)) in ground {
        let p = frame.to_world(e, n);
        if !terrain.contains(p) {
            bail!("{what}: ({e}, {n}) lies outside the terrain");
        }
        keys.push(p);
    }
    let eye_height = positive(c.eye_height.unwrap_or(sylva_population::EYE_HEIGHT), &ctx("camera.eye_height"))?;
    if eye_height > MAX_EYE_HEIGHT {
        bail!("{}: {eye_height} m is over the limit of {MAX_EYE_HEIGHT} m", ctx("camera.eye_height"));
    }
    let closed = c.closed.unwrap_or(c.path.is_none());
    Ok(CameraPath { keys, closed, eye_height, look_ahead: 0.02 })
}

/// Metres either side of the walk kept free of scattered and area plants.
pub(super) fn clearance_of(c: Option<&CameraSpec>, ctx: &dyn Fn(&str) -> String) -> Result<f32> {
    let clearance = c.and_then(|c| c.clearance).unwrap_or(crate::scene::DEFAULT_CLEARANCE);
    let clearance = finite(clearance, &ctx("camera.clearance"))?;
    if !(0.0..=MAX_CLEARANCE).contains(&clearance) {
        bail!("{}: {clearance} m must lie in 0..{MAX_CLEARANCE}", ctx("camera.clearance"));
    }
    Ok(clearance)
}
