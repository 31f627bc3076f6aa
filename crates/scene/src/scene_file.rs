//! Scene files (TOML): terrain, species (built-in or a glTF path) with share, scale range and
//! optics, LOD cells, sun, camera path and seed. Unknown fields, non-finite or out-of-range
//! values and missing files give one error naming the field; nothing is half loaded.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use glam::Vec2;
use serde::Deserialize;
use std::collections::HashMap;

use sylva_plants::PartKind;
use sylva_plants::gltf_io::{LoadLimits, PartMap, load_gltf_with};
use sylva_plants::{Falloff, Optics};
use sylva_population::{CameraPath, Terrain};

use crate::crs::SceneFrame;
use crate::dem::{PngGeoref, load_dem};
use crate::inventory::Columns;
use crate::landscape::{SceneReport, place_areas, place_inventory};

use crate::scene::{PLANT_SIZE, Scene, SceneSpecies, load_builtin};

/// Largest scene file read.
const MAX_SCENE_BYTES: u64 = 4 << 20;
/// Highest hills, metres (beyond, the camera sees sky or the underside of the ground).
const MAX_RELIEF: f32 = 2000.0;
/// Highest eye above the ground, metres.
const MAX_EYE_HEIGHT: f32 = 1000.0;

/// A two-element array: `[a, b]`, nothing more or less.
fn pair(v: &[f32], field: &str) -> Result<[f32; 2]> {
    match v {
        [a, b] => Ok([*a, *b]),
        _ => bail!("{field}: {} numbers where two are expected ([a, b])", v.len()),
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    crs: Option<String>,
    seed: Option<u64>,
    plants: Option<usize>,
    terrain: TerrainSpec,
    #[serde(default)]
    cells: Option<CellSpec>,
    sun: Option<SunSpec>,
    #[serde(default)]
    species: Vec<SpeciesSpec>,
    camera: Option<CameraSpec>,
    #[serde(default)]
    inventory: Vec<InventorySpec>,
    #[serde(default)]
    area: Vec<AreaSpec>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct TerrainSpec {
    size: Option<f32>,
    relief: Option<f32>,
    /// A GeoTIFF or greyscale PNG, relative to the scene file.
    heightmap: Option<PathBuf>,
    origin: Option<Vec<f64>>,
    pixel_size: Option<f64>,
    height_scale: Option<f64>,
    height_offset: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct CellSpec {
    size: f32,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SunSpec {
    azimuth: f32,
    elevation: f32,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SpeciesSpec {
    /// The name inventories and areas use (default: the builtin name or the model's stem).
    name: Option<String>,
    /// A built-in species name…
    builtin: Option<String>,
    /// …or a glTF file, relative to the scene file.
    model: Option<PathBuf>,
    density: Option<f32>,
    scale: Option<Vec<f32>>,
    falloff: Option<Falloff>,
    translucency: Option<f32>,
    /// Materials given a part by name (`"Blatt" = "leaf"`), for models whose names say nothing.
    #[serde(default)]
    parts: HashMap<String, String>,
    /// Translucency per part (`leaf = 0.4`), overriding `translucency` for that part.
    #[serde(default)]
    part_translucency: HashMap<String, f32>,
    /// Where the model is planted from: `origin` (its own origin, the default) or `base`
    /// (the centre of its bounding box's lowest face).
    anchor: Option<String>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct CameraSpec {
    eye_height: Option<f32>,
    /// Ground keys (east, north) in scene coordinates…
    keys: Option<Vec<Vec<f64>>>,
    /// …or a GeoJSON LineString.
    path: Option<PathBuf>,
    closed: Option<bool>,
    /// Metres either side of the walk kept free of scattered and area plants (0: none).
    clearance: Option<f32>,
}

/// `[[inventory]]`: a CSV or GeoJSON file of plants.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct InventorySpec {
    pub(crate) file: PathBuf,
    pub(crate) delimiter: Option<String>,
    #[serde(default)]
    pub(crate) columns: Columns,
    pub(crate) unknown_species: Option<String>,
    pub(crate) outside: Option<String>,
}

/// `[[area]]`: a GeoJSON file of vegetation polygons.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct AreaSpec {
    pub(crate) file: PathBuf,
    pub(crate) seed: Option<u64>,
}

/// A loaded scene file: the scene, its camera path, sun and cell size, and what was loaded.
pub struct LoadedScene {
    /// The scene.
    pub scene: Scene,
    /// What each source contributed (for `scene info`).
    pub report: SceneReport,
    /// The walk.
    pub path: CameraPath,
    /// Sun (azimuth, elevation) in degrees.
    pub sun: (f32, f32),
    /// LOD cell side in metres.
    pub cell_size: f32,
}

fn finite(v: f32, field: &str) -> Result<f32> {
    if !v.is_finite() {
        bail!("{field}: {v} is not a finite number");
    }
    Ok(v)
}

fn positive(v: f32, field: &str) -> Result<f32> {
    if finite(v, field)? <= 0.0 {
        bail!("{field}: {v} must be positive");
    }
    Ok(v)
}

/// Sun of the built-in scene (azimuth, elevation in degrees): low, so shadows are long.
pub const DEFAULT_SUN: (f32, f32) = (215.0, 22.0);

impl LoadedScene {
    /// The built-in scene with `plants` plants, its default walk, sun and cells.
    pub fn builtin(plants: usize) -> Result<LoadedScene> {
        let scene = Scene::default_scene(plants, 1)?;
        let path = CameraPath::default_walk(&scene.terrain);
        Ok(LoadedScene { scene, path, sun: DEFAULT_SUN, cell_size: crate::CELL_SIZE, report: SceneReport::default() })
    }

    /// The scene file at `file`, or the built-in scene with `plants` plants.
    pub fn load(file: Option<&Path>, plants: usize) -> Result<LoadedScene> {
        match file {
            Some(p) => load_scene_file(p),
            None => LoadedScene::builtin(plants),
        }
    }
}

/// `:line:column` (1-based) of a byte offset in `text`.
fn line_col(text: &str, offset: usize) -> String {
    let before = text.get(..offset.min(text.len())).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    format!(":{line}:{col}")
}

/// Reads and validates a scene file.
pub fn load_scene_file(path: &Path) -> Result<LoadedScene> {
    let name = path.display().to_string();
    let bytes = sylva_plants::files::read_limited(path, MAX_SCENE_BYTES).with_context(|| name.clone())?;
    let text = String::from_utf8(bytes).map_err(|e| anyhow::anyhow!("{name}: not UTF-8 text ({e})"))?;
    parse_scene(&text, &name, path.parent().unwrap_or(Path::new(".")))
}

/// A part by its name (`stem`, `leaf`, `petal`).
fn part_kind(name: &str) -> Result<PartKind> {
    PartKind::ALL
        .into_iter()
        .find(|k| k.tag() == name)
        .with_context(|| format!("`{name}`: a part is stem, leaf or petal"))
}

fn part_map(parts: &HashMap<String, String>, what: &str) -> Result<PartMap> {
    parts.iter().map(|(m, k)| Ok((m.clone(), part_kind(k).with_context(|| format!("{what}.{m}"))?))).collect()
}

/// Validates scene-file text; `name` labels errors and `base` is the folder relative paths
/// start from.
pub fn parse_scene(text: &str, name: &str, base: &Path) -> Result<LoadedScene> {
    let at = |span: Option<std::ops::Range<usize>>| span.map(|s| line_col(text, s.start)).unwrap_or_default();
    let de = toml::Deserializer::parse(text).map_err(|e| anyhow::anyhow!("{name}{}: {}", at(e.span()), e.message()))?;
    let file: SceneFile = serde_path_to_error::deserialize(de).map_err(|e| {
        anyhow::anyhow!("{name}{}: field `{}`: {}", at(e.inner().span()), e.path(), e.inner().message())
    })?;
    let ctx = |field: &str| format!("{name}: {field}");
    let landscape = !file.inventory.is_empty() || !file.area.is_empty();
    let plants = match file.plants {
        Some(n) => n,
        None if landscape || file.terrain.heightmap.is_some() => 0,
        None => bail!("{}: missing (the number of plants to scatter; 0 for none)", ctx("plants")),
    };
    crate::check_plants(plants, &ctx("plants"))?;
    let seed = file.seed.unwrap_or(1);
    let (terrain, frame, dem_report) = terrain_of(&file, &ctx, base)?;
    let cell_size = match &file.cells {
        Some(c) => positive(c.size, &ctx("cells.size"))?,
        None => crate::CELL_SIZE,
    };
    if !(1.0..=terrain.size.max(1.0)).contains(&cell_size) {
        bail!("{}: {cell_size} m must lie in 1..{} (the terrain's size)", ctx("cells.size"), terrain.size);
    }
    let sun = match &file.sun {
        Some(s) => (finite(s.azimuth, &ctx("sun.azimuth"))?, finite(s.elevation, &ctx("sun.elevation"))?),
        None => DEFAULT_SUN,
    };
    if !(-90.0..=90.0).contains(&sun.1) {
        bail!("{}: {} must lie in -90..90", ctx("sun.elevation"), sun.1);
    }
    if file.species.is_empty() {
        bail!("{}: at least one species is needed", ctx("species"));
    }
    let mut species: Vec<SceneSpecies> = Vec::new();
    for (i, s) in file.species.iter().enumerate() {
        let f = |k: &str| ctx(&format!("species[{i}].{k}"));
        let density = positive(s.density.unwrap_or(1.0), &f("density"))?;
        let scale = match &s.scale {
            Some(v) => pair(v, &f("scale"))?,
            None => [1.0, 1.0],
        };
        let (lo, hi) = (positive(scale[0], &f("scale[0]"))?, positive(scale[1], &f("scale[1]"))?);
        if lo > hi {
            bail!("{}: [{lo}, {hi}] is not an increasing range", f("scale"));
        }
        let (model, mut optics, label) = match (&s.builtin, &s.model) {
            (Some(b), None) => {
                if !s.parts.is_empty() || s.anchor.is_some() {
                    bail!(
                        "{}: `parts` and `anchor` apply to model files; built-in species have their own",
                        f("builtin")
                    );
                }
                let (m, o) = load_builtin(b).with_context(|| f("builtin"))?;
                (m, o, b.clone())
            }
            (None, Some(p)) => {
                let full = base.join(p);
                let map = part_map(&s.parts, &f("parts"))?;
                let (mut m, report) =
                    load_gltf_with(&full, &LoadLimits::default(), &map).with_context(|| f("model"))?;
                for name in map.keys() {
                    if !report.materials.iter().any(|r| &r.name == name) {
                        let have: Vec<&str> = report.materials.iter().map(|r| r.name.as_str()).collect();
                        bail!(
                            "{}: no material `{name}` in {} (materials: {})",
                            f("parts"),
                            p.display(),
                            have.join(", ")
                        );
                    }
                }
                // Exported far from its own origin (survey coordinates): placed by its base,
                // so that it stands where it is planted and costs what a centred model costs.
                let c = m.bounding_sphere().center;
                let far = c.iter().any(|v| v.abs() > PLANT_SIZE.1);
                match s.anchor.as_deref() {
                    Some("base") => {
                        m.place_at_base();
                    }
                    None | Some("origin") if far => {
                        m.place_at_base();
                    }
                    None | Some("origin") => {}
                    Some(a) => bail!("{}: `{a}`: \"origin\" or \"base\"", f("anchor")),
                }
                let label = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                (m, Optics::default(), label)
            }
            _ => bail!("{}: give exactly one of `builtin` and `model`", f("builtin")),
        };
        let label = s.name.clone().unwrap_or(label);
        if label.trim().is_empty() {
            bail!("{}: a species needs a name", f("name"));
        }
        if species.iter().any(|o| o.name == label) {
            bail!("{}: `{label}` names two species; give one of them another `name`", f("name"));
        }
        if let Some(fo) = s.falloff {
            optics.falloff = fo;
        }
        if let Some(t) = s.translucency {
            let t = finite(t, &f("translucency"))?;
            if !(0.0..=1.0).contains(&t) {
                bail!("{}: {t} must lie in 0..1", f("translucency"));
            }
            optics.transmission = t;
        }
        let mut model = model;
        for (part, t) in &s.part_translucency {
            let kind = part_kind(part).with_context(|| f("part_translucency"))?;
            let t = finite(*t, &f(&format!("part_translucency.{part}")))?;
            if !(0.0..=1.0).contains(&t) {
                bail!("{}: {t} must lie in 0..1", f(&format!("part_translucency.{part}")));
            }
            let mats: Vec<usize> =
                model.primitives.iter().filter(|p| p.part == Some(kind)).map(|p| p.material).collect();
            for m in mats {
                if let Some(mat) = model.materials.get_mut(m) {
                    mat.transmission = Some(t);
                }
            }
        }
        crate::scene::check_plant_size(&model, (lo, hi)).with_context(|| f("scale"))?;
        species.push(SceneSpecies { name: label, model, optics, weight: density, scale_range: (lo, hi) });
    }
    let path = match &file.camera {
        Some(c) => camera_of(c, &ctx, base, &frame, &terrain)?,
        None => CameraPath::default_walk(&terrain),
    };
    let clearance = file.camera.as_ref().and_then(|c| c.clearance).unwrap_or(crate::scene::DEFAULT_CLEARANCE);
    let clearance = finite(clearance, &ctx("camera.clearance"))?;
    if !(0.0..=50.0).contains(&clearance) {
        bail!("{}: {clearance} m must lie in 0..50", ctx("camera.clearance"));
    }
    let corridor = (clearance > 0.0).then(|| sylva_population::Corridor::new(&path, clearance));
    let mut scene = Scene::build_clear(terrain, species, plants, seed, corridor)?;
    scene.frame = frame;
    let mut report = SceneReport { dem: dem_report, scattered: plants, ..Default::default() };
    for (k, inv) in file.inventory.iter().enumerate() {
        let what = ctx(&format!("inventory[{k}]"));
        let src = place_inventory(&mut scene, inv, base).with_context(|| format!("{what}: {}", inv.file.display()))?;
        report.sources.push(src);
    }
    for (k, area) in file.area.iter().enumerate() {
        let what = ctx(&format!("area[{k}]"));
        let src = place_areas(&mut scene, area, base, seed ^ (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15))
            .with_context(|| format!("{what}: {}", area.file.display()))?;
        report.sources.push(src);
    }
    Ok(LoadedScene { scene, path, sun, cell_size, report })
}

/// The terrain of `[terrain]`: hills, or a DEM (which also fixes the scene's origin and,
/// unless the scene names one, its CRS).
fn terrain_of(
    file: &SceneFile,
    ctx: &dyn Fn(&str) -> String,
    base: &Path,
) -> Result<(Terrain, SceneFrame, Option<crate::landscape::DemReport>)> {
    let t = &file.terrain;
    let crs = file.crs.as_deref();
    let Some(hm) = &t.heightmap else {
        let size = positive(
            t.size.with_context(|| format!("{}: missing (or give a heightmap)", ctx("terrain.size")))?,
            &ctx("terrain.size"),
        )?;
        if size > 200_000.0 {
            bail!("{}: {size} m is over the limit of 200 km", ctx("terrain.size"));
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
    let report = crate::landscape::DemReport::of(&dem, &hm.display().to_string());
    Ok((Terrain::from_heightfield(dem.heights, Vec2::ZERO), frame, Some(report)))
}

/// The camera path of `[camera]`: keys in scene coordinates or a GeoJSON LineString.
fn camera_of(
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
    let eye_height = positive(c.eye_height.unwrap_or(1.7), &ctx("camera.eye_height"))?;
    if eye_height > MAX_EYE_HEIGHT {
        bail!("{}: {eye_height} m is over the limit of {MAX_EYE_HEIGHT} m", ctx("camera.eye_height"));
    }
    let closed = c.closed.unwrap_or(c.path.is_none());
    Ok(CameraPath { keys, closed, eye_height, look_ahead: 0.02 })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    const GOOD: &str = r#"
seed = 3
plants = 50
[terrain]
size = 120.0
relief = 3.0
[sun]
azimuth = 200.0
elevation = 25.0
[[species]]
builtin = "bush"
density = 1.0
scale = [0.8, 1.2]
falloff = "sqrt"
"#;

    #[test]
    fn errors_name_the_field() {
        let dir = std::env::temp_dir().join(format!("sylva-scene-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ok = write(&dir, "ok.toml", GOOD);
        let s = load_scene_file(&ok).unwrap();
        assert_eq!(s.scene.population.len(), 50);
        let cases = [
            (GOOD.replace("relief = 3.0", "relief = 3.0\nhills = 2"), "hills"),
            (GOOD.replace("size = 120.0", "size = nan"), "terrain.size"),
            (GOOD.replace("size = 120.0", "size = -5.0"), "terrain.size"),
            (GOOD.replace("density = 1.0", "density = 0.0"), "species[0].density"),
            (GOOD.replace("elevation = 25.0", "elevation = inf"), "sun.elevation"),
            (GOOD.replace("builtin = \"bush\"", "model = \"missing.glb\""), "species[0].model"),
            (GOOD.replace("builtin = \"bush\"", "builtin = \"baobab\""), "species[0].builtin"),
            (GOOD.replace("falloff = \"sqrt\"", "falloff = \"cubic\""), "falloff"),
            (GOOD.replace("scale = [0.8, 1.2]", "scale = [1.2, 0.8]"), "species[0].scale"),
            // Issue 12 item 6: extra elements, silent clamps, absurd heights and sizes.
            (GOOD.replace("scale = [0.8, 1.2]", "scale = [0.8, 1.2, 3.0]"), "species[0].scale"),
            (GOOD.to_string() + "[camera]\nkeys = [[0.0, 0.0, 5.0]]\n", "camera.keys[0]"),
            (GOOD.to_string() + "[cells]\nsize = 0.001\n", "cells.size"),
            (GOOD.replace("relief = 3.0", "relief = 1e9"), "terrain.relief"),
            (GOOD.to_string() + "[camera]\neye_height = 1e9\nkeys = [[0.0, 0.0]]\n", "camera.eye_height"),
            (GOOD.replace("scale = [0.8, 1.2]", "scale = [1e12, 1e12]"), "species[0].scale"),
        ];
        for (text, field) in cases {
            let p = write(&dir, "bad.toml", &text);
            let e = format!("{:#}", load_scene_file(&p).err().unwrap_or_else(|| panic!("accepted bad {field}")));
            assert!(e.contains(field) && e.contains("bad.toml"), "error `{e}` does not name {field}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A model exported 5,000 km from its origin (survey coordinates) is placed by its base:
    /// its plants stand on the terrain, not 5e6 m away (issue 12 item 5).
    #[test]
    fn survey_offset_models_are_placed_by_their_base() {
        let dir = std::env::temp_dir().join(format!("sylva-survey-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (mut model, _) = sylva_plants::species::recipe("bush").unwrap().build().unwrap();
        for p in model.primitives.iter_mut().flat_map(|p| p.positions.iter_mut()) {
            p[0] += 5.0e6;
            p[2] -= 3.0e6;
        }
        sylva_plants::gltf_io::write_glb(&model, &dir.join("far.glb")).unwrap();
        let text = GOOD.replace("builtin = \"bush\"", "model = \"far.glb\"");
        let s = load_scene_file(&write(&dir, "survey.toml", &text)).unwrap();
        let b = s.scene.species[0].model.bounding_sphere();
        assert!(b.center.iter().all(|c| c.abs() < 10.0), "{:?}", b.center);
        let mut q = s.scene.population.world.query::<&sylva_population::WorldSphere>();
        for w in q.iter() {
            assert!(s.scene.terrain.contains(glam::Vec2::new(w.center.x, w.center.z)), "{:?}", w.center);
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
