//! `sylva bench cull`: BVH cull + LOD + batching against the brute-force loop of general
//! engines (every sphere on all cores, then the same per-plant LOD), along the default walk.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;
use sylva_population::{
    CameraPath, CullMode, DEFAULT_FOV_DEG, FrameDraws, Lod, LodSettings, PlantIndex, Population, Representation,
};

use super::write_report;
use crate::report::stats::median;
use sylva_scene::{LoadedScene, Scene};

/// Arguments of `sylva bench cull`.
#[derive(clap::Args, Debug)]
pub struct CullArgs {
    /// Plant counts, comma separated; several give the growth ratio largest / smallest.
    #[arg(long, default_value = "10000,1000000", value_delimiter = ',')]
    pub plants: Vec<usize>,
    /// Frames along the walk.
    #[arg(long, default_value_t = 60)]
    pub frames: usize,
    /// Viewport height for projected sizes.
    #[arg(long, default_value_t = 540)]
    pub height: u32,
    /// Report file.
    #[arg(long, default_value = "bench_cull.json")]
    pub json: PathBuf,
    /// A scene file (an inventory scene, say) walked along its own path instead of the
    /// built-in scene at each `--plants` count.
    #[arg(long)]
    pub scene: Option<PathBuf>,
}

#[derive(Serialize)]
struct FrameRow {
    frame: usize,
    ours_ms: f64,
    brute_ms: f64,
    visible_plants: usize,
    brute_visible_plants: usize,
    polygons: usize,
    mixed: usize,
    lines_points: usize,
    points: usize,
    cells: usize,
}

#[derive(Serialize)]
struct RunReport {
    plants: usize,
    /// BVH cull + LOD + batching per frame, median (= `median_ours_ms`).
    median_ms: f64,
    terrain_size: f32,
    bvh_build_ms: f64,
    median_ours_ms: f64,
    median_brute_ms: f64,
    speedup: f64,
    median_visible_plants: usize,
    plant_insert_us: f64,
    plant_remove_us: f64,
    population_bytes_per_plant: f64,
    index_bytes_per_plant: f64,
    frames: Vec<FrameRow>,
}

/// Resident memory of this process in bytes (Linux), for population size measurements.
fn rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = s.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

/// Memory of a population alone: a second one is scattered and the resident growth measured.
fn population_bytes(scene: &Scene, plants: usize) -> Result<f64> {
    let before = rss_bytes();
    let mut probe = Population::new(scene.population.species.clone());
    probe.scatter(&scene.terrain, plants, 4.0, 2)?;
    let after = rss_bytes();
    drop(probe);
    Ok(match (before, after) {
        (Some(b), Some(a)) if plants > 0 => a.saturating_sub(b) as f64 / plants as f64,
        _ => f64::NAN,
    })
}

fn run_one(mut scene: Scene, path: &CameraPath, cell_size: f32, frames: usize, height: u32) -> Result<RunReport> {
    let plants = scene.population.len();
    let population_bytes = population_bytes(&scene, plants)?;
    let t = Instant::now();
    let mut index = PlantIndex::build(&scene.population);
    let bvh_build_ms = t.elapsed().as_secs_f64() * 1e3;
    let settings = LodSettings { viewport_height: height as f32, ..Default::default() };
    let slots = index.len() as u32;
    let mut ours = Lod::new(scene.lod_species(), settings, &index, slots, cell_size);
    let mut brute = Lod::new(scene.lod_species(), settings, &index, slots, cell_size);
    let (mut a, mut b) = (FrameDraws::default(), FrameDraws::default());
    let mut rows = Vec::new();
    for f in 0..frames + 3 {
        let cam = path.camera(&scene.terrain, f as f32 / frames.max(1) as f32, DEFAULT_FOV_DEG, 16.0 / 9.0);
        let t = Instant::now();
        ours.select_with(&scene.population, &index, &cam, &mut a, CullMode::Bvh);
        let ours_ms = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        brute.select_with(&scene.population, &index, &cam, &mut b, CullMode::BruteParallel);
        let brute_ms = t.elapsed().as_secs_f64() * 1e3;
        if f < 3 {
            continue;
        }
        let in_cells: usize = a.cells.iter().map(|c| ours.cells.members(c.cell).len()).sum();
        rows.push(FrameRow {
            frame: f - 3,
            ours_ms,
            brute_ms,
            visible_plants: a.instances() + in_cells,
            brute_visible_plants: b.instances(),
            polygons: a.count(Representation::Polygons),
            mixed: a.count(Representation::Mixed),
            lines_points: a.count(Representation::LinesPoints),
            points: a.count(Representation::Points),
            cells: a.cells.len(),
        });
    }
    // Planting and felling without a rebuild.
    let edits = 2000usize;
    let info = sylva_population::SpeciesId(0);
    let t = Instant::now();
    let mut planted = Vec::with_capacity(edits);
    for i in 0..edits {
        let half = scene.terrain.half_extent() * 0.9;
        let x = scene.terrain.center.x + (i as f32 * 7.31).sin() * half.x;
        let z = scene.terrain.center.y + (i as f32 * 3.17).cos() * half.y;
        let tr = sylva_population::Transform {
            position: glam::Vec3::new(x, scene.terrain.height(x, z), z),
            yaw: 0.0,
            scale: 1.0,
            shape: sylva_population::Shape::UNIFORM,
        };
        planted.push(index.plant(&mut scene.population, info, tr)?);
    }
    let plant_insert_us = t.elapsed().as_secs_f64() * 1e6 / edits as f64;
    let t = Instant::now();
    for e in planted {
        index.fell(&mut scene.population, e);
    }
    let plant_remove_us = t.elapsed().as_secs_f64() * 1e6 / edits as f64;
    let om: Vec<f64> = rows.iter().map(|r| r.ours_ms).collect();
    let bm: Vec<f64> = rows.iter().map(|r| r.brute_ms).collect();
    let vis: Vec<f64> = rows.iter().map(|r| r.visible_plants as f64).collect();
    let (mo, mb) = (median(&om), median(&bm));
    Ok(RunReport {
        plants,
        median_ms: mo,
        terrain_size: scene.terrain.size,
        bvh_build_ms,
        median_ours_ms: mo,
        median_brute_ms: mb,
        speedup: mb / mo,
        median_visible_plants: if vis.is_empty() { 0 } else { median(&vis) as usize },
        plant_insert_us,
        plant_remove_us,
        population_bytes_per_plant: population_bytes,
        index_bytes_per_plant: index.memory_bytes() as f64 / plants.max(1) as f64,
        frames: rows,
    })
}

/// Runs `sylva bench cull`.
pub fn cull(a: &CullArgs) -> Result<()> {
    anyhow::ensure!(a.frames > 0, "--frames {}: must be at least 1", a.frames);
    anyhow::ensure!(!a.plants.is_empty(), "--plants: give at least one count");
    for &n in &a.plants {
        sylva_scene::check_plants(n, "--plants")?;
    }
    let mut runs = Vec::new();
    let count = if a.scene.is_some() { 1 } else { a.plants.len() };
    for k in 0..count {
        // One scene at a time, so the largest alone is resident while it is measured.
        let l = match &a.scene {
            Some(f) => LoadedScene::load(Some(f), 0)?,
            None => LoadedScene::builtin(a.plants[k])?,
        };
        let r = run_one(l.scene, &l.path, l.cell_size, a.frames, a.height)?;
        crate::outln!(
            "{:>9} plants: ours {:.3} ms, brute {:.3} ms, speedup {:.1}, visible {}, build {:.0} ms, insert {:.1} µs, remove {:.1} µs, population {:.1} B/plant, index {:.1} B/plant",
            r.plants,
            r.median_ours_ms,
            r.median_brute_ms,
            r.speedup,
            r.median_visible_plants,
            r.bvh_build_ms,
            r.plant_insert_us,
            r.plant_remove_us,
            r.population_bytes_per_plant,
            r.index_bytes_per_plant
        )?;
        runs.push(r);
    }
    let growth = match (runs.first(), runs.last()) {
        (Some(s), Some(l)) if runs.len() > 1 => l.median_ours_ms / s.median_ours_ms,
        _ => f64::NAN,
    };
    if runs.len() > 1 {
        crate::outln!(
            "growth: {} plants cost {:.2}× what {} cost",
            runs.last().map_or(0, |r| r.plants),
            growth,
            runs[0].plants
        )?;
    }
    let extra = serde_json::json!({
        "threads": rayon::current_num_threads(),
        "growth_largest_over_smallest": growth,
        "runs": &runs,
    });
    write_report(&a.json, "none (CPU only)", &runs, extra)
}
