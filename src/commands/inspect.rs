//! `sylva scene info|dump` and `sylva cull`: a scene's plants and sources, and a camera's
//! visible set, as text or JSON, from the same loaders `render` and `fly` use.

use std::path::Path;

use anyhow::Result;
use serde::Serialize;
use sylva_population::{SpeciesId, Transform, WorldSphere};

use rayon::prelude::*;
use sylva_scene::shaping::{Dimensions, ModelMeasure};

use crate::output::write_bytes;
use sylva_scene::{LoadedScene, Scene};

#[derive(Serialize)]
struct PlantRow {
    id: u64,
    species: String,
    /// Base of the plant: east, north, elevation in the scene's CRS.
    position: [f64; 3],
    /// Rotation about the vertical: degrees counter-clockwise seen from above (east toward
    /// north), the angle about glTF's +y an export's instances carry.
    yaw_deg: f32,
    /// Height, crown diameter, crown base and DBH (metres) as the shaped geometry measures
    /// them (`sylva_scene::shaping::Dimensions`).
    #[serde(flatten)]
    drawn: Dimensions,
    /// The shape's factors: bole, crown height, crown width, stem (1: the model's own).
    shape: [f32; 4],
    center: [f32; 3],
    radius: f32,
    /// Share of its leaves the plant has at the date (1 for evergreens and without a date).
    leaf_share: f32,
    /// Its leaves' mean colour at the date (sRGB).
    leaf_colour: [u8; 3],
}

/// The date and year `scene dump` and `scene info` describe a scene at.
pub struct When {
    /// `--date` (default: the scene file's `[sun] date`).
    pub date: Option<String>,
    /// `--year` (default: the scene file's `[time] year`).
    pub year: Option<f64>,
}

impl When {
    /// The day of the year: `--date`'s, else the scene's.
    fn day(&self, loaded: &LoadedScene) -> Result<Option<f32>> {
        match &self.date {
            Some(d) => Ok(Some(crate::cli::day_of(d)?)),
            None => Ok(loaded.day),
        }
    }
}

/// Plant ids: the entity index, unique among live plants and dense for a fresh scene.
pub(crate) fn plant_id(e: hecs::Entity) -> u64 {
    e.id() as u64
}

/// The scene file at `file` (its inventories drawn in `year`), or the built-in scene with
/// `plants` plants and `seed`.
pub fn load(file: Option<&Path>, plants: usize, seed: u64, year: Option<f64>) -> Result<LoadedScene> {
    crate::cli::check_year_flag(year, file.is_some())?;
    match file {
        Some(_) => LoadedScene::load_at(file, plants, sylva_scene::StreamMode::Auto, year),
        None => {
            let mut l = LoadedScene::builtin(plants)?;
            if seed != 1 {
                l.scene = Scene::default_scene(plants, seed)?;
            }
            Ok(l)
        }
    }
}

/// Writes every plant of a scene (the built-in one with `plants` and `seed` unless `file`).
pub fn scene_dump(file: Option<&Path>, plants: usize, seed: u64, json: &Path, when: &When) -> Result<()> {
    let loaded = load(file, plants, seed, when.year)?;
    let day = when.day(&loaded)?;
    let scene = &loaded.scene;
    let seasons = sylva_scene::Seasons::new(scene);
    let measures: Vec<ModelMeasure> = scene.species.par_iter().map(|s| ModelMeasure::new(&s.model)).collect();
    let plants: Vec<(hecs::Entity, SpeciesId, Transform, WorldSphere)> = scene
        .population
        .world
        .query::<(hecs::Entity, &SpeciesId, &Transform, &WorldSphere)>()
        .iter()
        .map(|(e, s, t, w)| (e, *s, *t, *w))
        .collect();
    let mut rows: Vec<PlantRow> = plants
        .par_iter()
        .map(|(e, s, t, w)| {
            let (east, north) = scene.frame.to_scene(t.position.x, t.position.z);
            let leaves = seasons.leaves(s.0 as usize, t.position, day);
            PlantRow {
                id: plant_id(*e),
                species: scene.species[s.0 as usize].name.clone(),
                position: [east, north, t.position.y as f64],
                yaw_deg: t.yaw.to_degrees(),
                drawn: measures[s.0 as usize].measure(t.scale, &t.shape),
                shape: t.shape.factors(),
                center: w.center.to_array(),
                radius: w.radius,
                leaf_share: leaves.foliage.share,
                leaf_colour: leaves.colour,
            }
        })
        .collect();
    rows.sort_by_key(|r| r.id);
    let out = serde_json::json!({
        "seed": seed,
        "crs": scene.frame.crs,
        "origin": [scene.frame.origin.0, scene.frame.origin.1],
        "terrain_size": scene.terrain.size,
        "day_of_year": day,
        "plants": rows,
    });
    write_bytes(serde_json::to_string(&out)?.as_bytes(), json)?;
    eprintln!("wrote {} plants to {}", rows.len(), json.display());
    Ok(())
}

/// Prints a scene's summary: CRS, DEM, plants per source and species, rows skipped.
pub fn scene_info(file: Option<&Path>, plants: usize, when: &When) -> Result<()> {
    let l = load(file, plants, 1, when.year)?;
    let day = when.day(&l)?;
    let (s, r) = (&l.scene, &l.report);
    // Names come from files: their control characters are escaped, not sent to the terminal.
    let say = |line: String| crate::outln!("{}", crate::output::escape_controls(&line));
    say(format!("crs: {}", s.frame.crs.as_deref().unwrap_or("none (local metres)")))?;
    say(format!("origin: {:.3} E, {:.3} N (world 0, 0)", s.frame.origin.0, s.frame.origin.1))?;
    match &r.dem {
        Some(d) => {
            say(format!(
                "dem: {} — {}×{} samples, {}×{} m apart; extent W {:.2} S {:.2} E {:.2} N {:.2}; heights {:.2}..{:.2} m; {} nodata filled{}",
                d.file,
                d.size[0],
                d.size[1],
                d.spacing[0],
                d.spacing[1],
                d.extent[0],
                d.extent[1],
                d.extent[2],
                d.extent[3],
                d.heights[0],
                d.heights[1],
                d.nodata_filled,
                d.epsg.map_or(String::new(), |e| format!("; EPSG:{e}"))
            ))?;
            if d.extreme_as_nodata > 0 {
                say(format!(
                    "  warning: {} samples at ±3.4e38 (f32's extreme, GDAL's usual nodata) taken as nodata: the file has no GDAL_NODATA tag",
                    d.extreme_as_nodata
                ))?;
            }
        }
        None => say(format!("terrain: hills, {} m square, relief {} m", s.terrain.size, s.terrain.relief))?,
    }
    say(format!("plants: {} ({} scattered)", s.population.len(), r.scattered))?;
    for sp in &s.species {
        // One model a species; each plant is shaped from it (no variants are stored).
        let (verts, idx): (usize, usize) = sp
            .model
            .primitives
            .iter()
            .map(|p| (p.positions.len(), p.indices.len()))
            .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        let gpu = verts * std::mem::size_of::<sylva_lighting::gpu_types::GpuVertex>() + idx * 4;
        say(format!(
            "species {}: 1 model, {} triangles, {:.2} MB of mesh on the GPU; {}",
            sp.name,
            sp.model.triangles(),
            gpu as f64 / 1e6,
            match sp.allometry {
                Some(a) => format!("allometric defaults ({} measured trees)", a.trees),
                None => "the model's own proportions where a row gives no crown, crown base or DBH".into(),
            }
        ))?;
    }
    if let Some(d) = day {
        say(leaves_line(s, d))?;
    }
    let w = l.wind;
    say(if w.is_calm() {
        "wind: calm".to_string()
    } else {
        format!("wind: {} m/s from {}°, gustiness {}", w.speed, w.direction_deg, w.gustiness)
    })?;
    match &s.ground_cover {
        Some(g) => {
            // Sampled every 50 cm (4,096 samples a side at most).
            let areas = sylva_scene::cover_areas(g, &s.terrain, 0.5);
            let listed: Vec<String> = areas
                .iter()
                .zip(&g.covers)
                .map(|((name, a), c)| match name.as_str() {
                    "none" => format!("none {:.0} m²", a),
                    _ => format!("{name} {:.0} m² ({} blades/m², {:.2}–{:.2} m)", a, c.density, c.height.0, c.height.1),
                })
                .collect();
            say(format!("ground cover: {}", listed.join(", ")))?;
        }
        None => say("ground cover: none (bare ground)".into())?,
    }
    for src in &r.sources {
        if let Some(n) = src.streamed {
            say(format!(
                "  {} {}: streamed by cells around the walker, about {n} plants in the source",
                src.kind, src.file
            ))?;
            continue;
        }
        let species: Vec<String> = src.species.iter().map(|(k, v)| format!("{k} {v}")).collect();
        say(format!("  {} {}: {} plants — {}", src.kind, src.file, src.plants(), species.join(", ")))?;
        for (name, n) in &src.unknown_skipped {
            say(format!("    skipped {n} rows of unknown species `{name}`"))?;
        }
        if src.outside_skipped > 0 {
            say(format!("    skipped {} outside the terrain", src.outside_skipped))?;
        }
        if src.in_corridor > 0 && src.kind == "inventory" {
            let c = s.corridor.as_ref().map_or(0.0, |c| c.clearance());
            say(format!(
                "    warning: {} trunks stand within {c} m of the camera path (the walk may pass through them)",
                src.in_corridor
            ))?;
        } else if src.in_corridor > 0 {
            say(format!("    kept {} samples out of the camera path's corridor", src.in_corridor))?;
        }
        if let Some((n, e, north)) = src.on_one_point {
            say(format!(
                "    warning: {n} trunks stand on one point ({e:.2}, {north:.2}): missing coordinates replaced by a default?"
            ))?;
        }
        for role in sylva_scene::ROLES {
            let Some(c) = src.columns.get(role) else { continue };
            let mut parts = vec![format!("{} given", c.given)];
            if c.given + c.empty + c.nodata == 0 {
                parts = vec!["no such column".into()];
            }
            for (n, what) in [
                (c.empty, "empty"),
                (c.nodata, "nodata"),
                (c.defaulted, "defaulted"),
                (c.skipped, "rows skipped (missing = \"skip\")"),
                (c.clamped, "clamped"),
            ] {
                if n > 0 {
                    parts.push(format!("{n} {what}"));
                }
            }
            say(format!("    column {role}: {}", parts.join(", ")))?;
            if c.clamped > 0 {
                say(format!(
                    "    warning: {} rows' {role} lay beyond what a tree can be and were drawn at the limit ({})",
                    c.clamped,
                    sylva_scene::shaped_limit(role)
                ))?;
            }
        }
        if src.grown + src.not_yet_planted + src.felled > 0 {
            say(format!(
                "    in the year drawn: {} trees grown from the survey, {} not yet planted (absent), {} felled (gone)",
                src.grown, src.not_yet_planted, src.felled
            ))?;
        }
        for (name, target, placed, area) in &src.stands {
            say(format!("    stand `{name}`: {placed} of {target} plants on {:.2} ha", area / 10_000.0))?;
        }
    }
    Ok(())
}

/// `scene info`'s line on the leaves at day `day`: each species' mean leaf share.
fn leaves_line(s: &Scene, day: f32) -> String {
    let seasons = sylva_scene::Seasons::new(s);
    let mut sums = vec![(0.0f64, 0usize); s.species.len()];
    for (t, sid) in s.population.world.query::<(&Transform, &SpeciesId)>().iter() {
        let e = &mut sums[sid.0 as usize];
        e.0 += f64::from(seasons.leaves(sid.0 as usize, t.position, Some(day)).foliage.share);
        e.1 += 1;
    }
    let parts: Vec<String> = s
        .species
        .iter()
        .zip(&sums)
        .filter(|(_, (_, n))| *n > 0)
        .map(|(sp, (sum, n))| format!("{} {:.0} %", sp.name, 100.0 * sum / *n as f64))
        .collect();
    format!("leaves on day {day:.1} of the year (mean share of each plant's): {}", parts.join(", "))
}
