//! Scene files (TOML): terrain, species (built-in or a glTF path) with share, scale range and
//! optics, LOD cells, sun, camera path and seed, inventories and areas. Unknown fields,
//! non-finite or out-of-range values and missing files give one error naming the field;
//! nothing is half loaded.
//!
//! `schema.rs` holds the sections as serde reads them; `terrain.rs`, `species.rs`,
//! `camera.rs` and `sources.rs` check one section each and turn it into typed values;
//! this module reads the file and assembles the scene in order.

mod air;
mod camera;
mod degree_days;
mod ground;
mod schema;
mod sources;
mod species;
mod streaming;
mod sun;
mod terrain;
#[cfg(test)]
mod tests;

use std::path::Path;

pub use air::Air;
pub use sun::{BUILT_IN_PLACE, PlaceSource, SunPlace};

use anyhow::{Context, Result, bail};
use sylva_population::CameraPath;

use crate::report::SceneReport;
use crate::scene::Scene;
use crate::stream::StreamMode;
pub use ground::cover_areas;
use schema::SceneFile;

/// Largest scene file read.
const MAX_SCENE_BYTES: u64 = 4 << 20;

/// Sun of the built-in walk (azimuth, elevation in degrees): low, so shadows are long. The
/// sun of `fly`, `view` and `bench frame` when a scene names none.
pub const DEFAULT_SUN: (f32, f32) = (215.0, 22.0);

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
    /// Where the sun of a date is computed (see [`SunPlace::sun_at`]).
    pub place: SunPlace,
    /// `[atmosphere]`: the air of the physical sky.
    pub air: Air,
    /// The day of the year of `[sun] date`: the season the leaves are drawn in (`None`: no
    /// date, every plant in full leaf).
    pub day: Option<f32>,
    /// LOD cell side in metres.
    pub cell_size: f32,
    /// `[shadows]`: what the file sets of the shadow cascades (the renderer's defaults
    /// elsewhere).
    pub shadows: Shadows,
    /// The sources streamed by cells (`None`: every plant is resident in `scene`).
    pub stream: Option<std::sync::Arc<crate::StreamSources>>,
    /// `[wind]`: the wind its plants move in (calm without one).
    pub wind: sylva_population::Wind,
}

/// A scene's shadow settings; `None` keeps the renderer's default.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Shadows {
    /// Number of cascades (1 to 4).
    pub cascades: Option<u32>,
    /// Far bound of the first cascade, metres.
    pub first_far: Option<f32>,
    /// Far bound of the last cascade (where shadows have faded out), metres.
    pub max_distance: Option<f32>,
    /// Share of a cascade's far bound blended with the next (0 to 0.5).
    pub overlap: Option<f32>,
    /// Texels a side of each cascade's map (256 to 8192).
    pub map_size: Option<u32>,
}

impl LoadedScene {
    /// The built-in scene with `plants` plants, its default walk, sun and cells.
    pub fn builtin(plants: usize) -> Result<LoadedScene> {
        let scene = Scene::default_scene(plants, 1)?;
        let path = CameraPath::default_walk(&scene.terrain);
        Ok(LoadedScene {
            scene,
            path,
            sun: DEFAULT_SUN,
            place: SunPlace::built_in(),
            air: Air::default(),
            day: None,
            cell_size: crate::CELL_SIZE,
            report: SceneReport::default(),
            shadows: Shadows::default(),
            stream: None,
            wind: sylva_population::Wind::CALM,
        })
    }

    /// The scene file at `file`, or the built-in scene with `plants` plants.
    /// Every plant resident: for the commands that draw a scene without streaming it.
    pub fn load(file: Option<&Path>, plants: usize) -> Result<LoadedScene> {
        Self::load_with(file, plants, StreamMode::Off)
    }

    /// [`LoadedScene::load`], streaming as `stream` says (the built-in scene never streams).
    pub fn load_with(file: Option<&Path>, plants: usize, stream: StreamMode) -> Result<LoadedScene> {
        Self::load_at(file, plants, stream, None)
    }

    /// [`LoadedScene::load_with`], a scene file's inventories drawn in `year` (overriding its
    /// `[time] year`; the built-in scene has no inventory and ignores it).
    pub fn load_at(file: Option<&Path>, plants: usize, stream: StreamMode, year: Option<f64>) -> Result<LoadedScene> {
        match file {
            Some(p) => load_scene_file_at(p, stream, year),
            None => LoadedScene::builtin(plants),
        }
    }
}

/// A two-element array: `[a, b]`, nothing more or less.
fn pair(v: &[f32], field: &str) -> Result<[f32; 2]> {
    match v {
        [a, b] => Ok([*a, *b]),
        _ => bail!("{field}: {} numbers where two are expected ([a, b])", v.len()),
    }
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

/// `:line:column` (1-based) of a byte offset in `text`.
fn line_col(text: &str, offset: usize) -> String {
    let before = text.get(..offset.min(text.len())).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    format!(":{line}:{col}")
}

/// Reads and validates a scene file, every plant resident.
pub fn load_scene_file(path: &Path) -> Result<LoadedScene> {
    load_scene_file_with(path, StreamMode::Off)
}

/// [`load_scene_file`], streaming as `stream` says.
pub fn load_scene_file_with(path: &Path, stream: StreamMode) -> Result<LoadedScene> {
    load_scene_file_at(path, stream, None)
}

/// [`load_scene_file_with`], its inventories' trees drawn in `year` (see [`parse_scene_at`]).
pub fn load_scene_file_at(path: &Path, stream: StreamMode, year: Option<f64>) -> Result<LoadedScene> {
    let name = path.display().to_string();
    let bytes = sylva_plants::files::read_limited(path, MAX_SCENE_BYTES).with_context(|| name.clone())?;
    let text = String::from_utf8(bytes).map_err(|e| anyhow::anyhow!("{name}: not UTF-8 text ({e})"))?;
    parse_scene_at(&text, &name, path.parent().unwrap_or(Path::new(".")), stream, year)
}

/// Validates scene-file text, every plant resident; `name` labels errors and `base` is the
/// folder relative paths start from.
pub fn parse_scene(text: &str, name: &str, base: &Path) -> Result<LoadedScene> {
    parse_scene_with(text, name, base, StreamMode::Off)
}

/// [`parse_scene`], streaming as `stream` says.
pub fn parse_scene_with(text: &str, name: &str, base: &Path, stream: StreamMode) -> Result<LoadedScene> {
    parse_scene_at(text, name, base, stream, None)
}

/// [`parse_scene_with`], its inventories' trees drawn in `year` (overriding `[time] year`;
/// `None`: the file's year, else as surveyed).
pub fn parse_scene_at(
    text: &str,
    name: &str,
    base: &Path,
    stream: StreamMode,
    year: Option<f64>,
) -> Result<LoadedScene> {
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
    let (terrain, frame, dem_report) = terrain::terrain_of(&file, &ctx, base)?;
    let cell_size = match &file.cells {
        Some(c) => positive(c.size, &ctx("cells.size"))?,
        None => crate::CELL_SIZE,
    };
    if !(1.0..=terrain.size.max(1.0)).contains(&cell_size) {
        bail!("{}: {cell_size} m must lie in 1..{} (the terrain's size)", ctx("cells.size"), terrain.size);
    }
    let place = sun::place_of(file.sun.as_ref(), &frame, &ctx)?;
    let sun = sun::sun_of(file.sun.as_ref(), &place, DEFAULT_SUN, &ctx)?;
    let day = match file.sun.as_ref().and_then(|s| s.date.as_deref()) {
        Some(d) => Some(crate::season::day_of_year(d).with_context(|| ctx("sun.date"))?),
        None => None,
    };
    let degree_days = match &file.season {
        Some(s) => {
            let b = s.base.unwrap_or(5.0);
            if !(-30.0..=30.0).contains(&b) {
                bail!("{}: {b} °C must lie in -30..30", ctx("season.base"));
            }
            let label = s.temperatures.display().to_string();
            Some(degree_days::DegreeDays::read(
                &base.join(&s.temperatures),
                &ctx(&format!("season.temperatures: {label}")),
                b,
            )?)
        }
        None => None,
    };
    let species = species::species_of(&file.species, &ctx, base, degree_days.as_ref())?;
    let path = match &file.camera {
        Some(c) => camera::camera_of(c, &ctx, base, &frame, &terrain)?,
        None => CameraPath::default_walk(&terrain),
    };
    let clearance = camera::clearance_of(file.camera.as_ref(), &ctx)?;
    let corridor = (clearance > 0.0).then(|| sylva_population::Corridor::new(&path, clearance));
    let file_year = file.time.as_ref().and_then(|t| t.year).map(|y| crate::growing::check_year(y, &ctx("time.year")));
    let year = match year {
        Some(y) => Some(crate::growing::check_year(y, "--year")?),
        None => file_year.transpose()?,
    };
    let inventories = sources::inventories_of(&file.inventory, &ctx, base, year)?;
    let areas = sources::areas_of(&file.area, &ctx, base, seed)?;
    let mut scene = Scene::build_clear(terrain, species, plants, seed, corridor)?;
    scene.frame = frame;
    let mut report = SceneReport { dem: dem_report, scattered: plants, ..Default::default() };
    let settings = streaming::stream_of(file.stream.as_ref(), &ctx)?;
    let (stands, stream) =
        streaming::place_sources(&mut scene, &inventories, &areas, stream, settings, &ctx, &mut report)?;
    scene.ground_cover = ground::ground_of(&file, (&ctx, base), &scene.frame, &path, &stands)?;
    let shadows = shadows_of(file.shadows.as_ref(), &ctx)?;
    let air = air::air_of(file.atmosphere.as_ref(), &ctx)?;
    let wind = wind_of(file.wind.as_ref(), &ctx)?;
    Ok(LoadedScene { scene, path, sun, place, air, day, cell_size, report, shadows, stream, wind })
}

/// `[wind]`, checked: each field's range named where it is out of it.
fn wind_of(spec: Option<&schema::WindSpec>, ctx: &dyn Fn(&str) -> String) -> Result<sylva_population::Wind> {
    use sylva_population::{MAX_WIND_SPEED, Wind};
    let Some(w) = spec else { return Ok(Wind::CALM) };
    if !(0.0..=MAX_WIND_SPEED).contains(&w.speed) {
        bail!("{}: {} m/s must lie in 0..{MAX_WIND_SPEED}", ctx("wind.speed"), w.speed);
    }
    let direction = w.direction.unwrap_or(Wind::CALM.direction_deg);
    if !direction.is_finite() {
        bail!("{}: {direction} must be degrees from north", ctx("wind.direction"));
    }
    let gustiness = w.gustiness.unwrap_or(Wind::CALM.gustiness);
    if !(0.0..=1.0).contains(&gustiness) {
        bail!("{}: {gustiness} must lie in 0..1", ctx("wind.gustiness"));
    }
    Wind::with_gusts(w.speed, direction, gustiness).with_context(|| ctx("wind"))
}

/// `[shadows]`, each value in its range (that the cascades' blend bands fit between their
/// splits is checked with the whole set, when the renderer is made).
fn shadows_of(spec: Option<&schema::ShadowsSpec>, ctx: &dyn Fn(&str) -> String) -> Result<Shadows> {
    let Some(s) = spec else { return Ok(Shadows::default()) };
    if let Some(n) = s.cascades
        && !(1..=4).contains(&n)
    {
        bail!("{}: {n} must lie in 1..4", ctx("shadows.cascades"));
    }
    for (v, field, lo, hi) in [
        (s.first_far, "shadows.first_far", 0.5, 1e5),
        (s.max_distance, "shadows.max_distance", 0.5, 1e5),
        (s.overlap, "shadows.overlap", 0.0, 0.5),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && (lo..=hi).contains(&v))
        {
            bail!("{}: {v} must lie in {lo}..{hi}", ctx(field));
        }
    }
    if let (Some(a), Some(b)) = (s.first_far, s.max_distance)
        && b < a
    {
        bail!("{}: {b} m is nearer than first_far ({a} m)", ctx("shadows.max_distance"));
    }
    if let Some(m) = s.map_size
        && !(256..=8192).contains(&m)
    {
        bail!("{}: {m} must lie in 256..8192", ctx("shadows.map_size"));
    }
    Ok(Shadows {
        cascades: s.cascades,
        first_far: s.first_far,
        max_distance: s.max_distance,
        overlap: s.overlap,
        map_size: s.map_size,
    })
}
