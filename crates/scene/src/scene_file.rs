//! Scene files (TOML): terrain, species (built-in or a glTF path) with share, scale range and
//! optics, LOD cells, sun, camera path and seed. Unknown fields, non-finite or out-of-range
//! values and missing files give one error naming the field; nothing is half loaded.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use glam::Vec2;
use serde::Deserialize;
use sylva_plants::gltf_io::{LoadLimits, load_gltf};
use sylva_plants::{Falloff, Optics};
use sylva_population::{CameraPath, Terrain};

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
    seed: Option<u64>,
    plants: usize,
    terrain: TerrainSpec,
    #[serde(default)]
    cells: Option<CellSpec>,
    sun: SunSpec,
    species: Vec<SpeciesSpec>,
    camera: Option<CameraSpec>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct TerrainSpec {
    size: f32,
    relief: f32,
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
    /// A built-in species name…
    builtin: Option<String>,
    /// …or a glTF file, relative to the scene file.
    model: Option<PathBuf>,
    density: f32,
    scale: Option<Vec<f32>>,
    falloff: Option<Falloff>,
    translucency: Option<f32>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct CameraSpec {
    eye_height: Option<f32>,
    keys: Vec<Vec<f32>>,
    closed: Option<bool>,
}

/// A loaded scene file: the scene, its camera path, sun and cell size.
pub struct LoadedScene {
    /// The scene.
    pub scene: Scene,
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
        Ok(LoadedScene { scene, path, sun: DEFAULT_SUN, cell_size: crate::CELL_SIZE })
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
    let at = |span: Option<std::ops::Range<usize>>| span.map(|s| line_col(&text, s.start)).unwrap_or_default();
    let de =
        toml::Deserializer::parse(&text).map_err(|e| anyhow::anyhow!("{name}{}: {}", at(e.span()), e.message()))?;
    let file: SceneFile = serde_path_to_error::deserialize(de).map_err(|e| {
        anyhow::anyhow!("{name}{}: field `{}`: {}", at(e.inner().span()), e.path(), e.inner().message())
    })?;
    let ctx = |field: &str| format!("{name}: {field}");
    let base = path.parent().unwrap_or(Path::new("."));

    if file.plants > 20_000_000 {
        bail!("{}: {} is over the limit of 20,000,000", ctx("plants"), file.plants);
    }
    let size = positive(file.terrain.size, &ctx("terrain.size"))?;
    if size > 200_000.0 {
        bail!("{}: {size} m is over the limit of 200 km", ctx("terrain.size"));
    }
    let relief = finite(file.terrain.relief, &ctx("terrain.relief"))?;
    if !(0.0..=MAX_RELIEF).contains(&relief) {
        bail!("{}: {relief} m must lie in 0..{MAX_RELIEF}", ctx("terrain.relief"));
    }
    let cell_size = match &file.cells {
        Some(c) => positive(c.size, &ctx("cells.size"))?,
        None => crate::CELL_SIZE,
    };
    if !(1.0..=size.max(1.0)).contains(&cell_size) {
        bail!("{}: {cell_size} m must lie in 1..{size} (the terrain's size)", ctx("cells.size"));
    }
    let sun = (finite(file.sun.azimuth, &ctx("sun.azimuth"))?, finite(file.sun.elevation, &ctx("sun.elevation"))?);
    if !(-90.0..=90.0).contains(&sun.1) {
        bail!("{}: {} must lie in -90..90", ctx("sun.elevation"), sun.1);
    }
    if file.species.is_empty() {
        bail!("{}: at least one species is needed", ctx("species"));
    }
    let mut species = Vec::new();
    for (i, s) in file.species.iter().enumerate() {
        let f = |k: &str| ctx(&format!("species[{i}].{k}"));
        let density = positive(s.density, &f("density"))?;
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
                let (m, o) = load_builtin(b).with_context(|| f("builtin"))?;
                (m, o, b.clone())
            }
            (None, Some(p)) => {
                let full = base.join(p);
                let mut m = load_gltf(&full, &LoadLimits::default()).with_context(|| f("model"))?;
                // Exported far from its own origin (survey coordinates): placed by its base,
                // so that it stands where it is planted and costs what a centred model costs.
                let c = m.bounding_sphere().center;
                if c.iter().any(|v| v.abs() > PLANT_SIZE.1) {
                    m.place_at_base();
                }
                let label = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                (m, Optics::default(), label)
            }
            _ => bail!("{}: give exactly one of `builtin` and `model`", f("builtin")),
        };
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
        crate::scene::check_plant_size(&model, (lo, hi)).with_context(|| f("scale"))?;
        species.push(SceneSpecies { name: label, model, optics, weight: density, scale_range: (lo, hi) });
    }
    let seed = file.seed.unwrap_or(1);
    let terrain = Terrain::hills(size, relief, seed as u32, Vec2::ZERO);
    let path = match &file.camera {
        Some(c) => {
            if c.keys.is_empty() {
                bail!("{}: at least one key is needed", ctx("camera.keys"));
            }
            let mut keys = Vec::new();
            for (k, key) in c.keys.iter().enumerate() {
                let key = pair(key, &ctx(&format!("camera.keys[{k}]")))?;
                let p = Vec2::new(
                    finite(key[0], &ctx(&format!("camera.keys[{k}][0]")))?,
                    finite(key[1], &ctx(&format!("camera.keys[{k}][1]")))?,
                );
                if !terrain.contains(p) {
                    bail!("{}: ({}, {}) lies outside the terrain", ctx(&format!("camera.keys[{k}]")), p.x, p.y);
                }
                keys.push(p);
            }
            let eye_height = positive(c.eye_height.unwrap_or(1.7), &ctx("camera.eye_height"))?;
            if eye_height > MAX_EYE_HEIGHT {
                bail!("{}: {eye_height} m is over the limit of {MAX_EYE_HEIGHT} m", ctx("camera.eye_height"));
            }
            CameraPath { keys, closed: c.closed.unwrap_or(true), eye_height, look_ahead: 0.02 }
        }
        None => CameraPath::default_walk(&terrain),
    };
    let scene = Scene::build(terrain, species, file.plants, seed)?;
    Ok(LoadedScene { scene, path, sun, cell_size })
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
