//! `sylva scene dump` and `sylva cull`: the default scene's plants and a camera's visible set,
//! as JSON, from the same generator `render` uses.

use std::path::Path;

use anyhow::{Result, bail};
use glam::Vec3;
use serde::Serialize;
use sylva_population::{Camera, PlantIndex, SpeciesId, WorldSphere};

use crate::output::write_bytes;
use sylva_scene::Scene;

#[derive(Serialize)]
struct PlantRow {
    id: u64,
    species: String,
    center: [f32; 3],
    radius: f32,
}

/// Plant ids: the entity index, unique among live plants and dense for a fresh scene.
fn plant_id(e: hecs::Entity) -> u64 {
    e.id() as u64
}

/// Writes every plant of the default scene.
pub fn scene_dump(plants: usize, seed: u64, json: &Path) -> Result<()> {
    let scene = Scene::default_scene(plants, seed)?;
    let mut rows: Vec<PlantRow> = scene
        .population
        .world
        .query::<(hecs::Entity, &SpeciesId, &WorldSphere)>()
        .iter()
        .map(|(e, s, w)| PlantRow {
            id: plant_id(e),
            species: scene.species[s.0 as usize].name.clone(),
            center: w.center.to_array(),
            radius: w.radius,
        })
        .collect();
    rows.sort_by_key(|r| r.id);
    let out = serde_json::json!({ "seed": seed, "terrain_size": scene.terrain.size, "plants": rows });
    write_bytes(serde_json::to_string(&out)?.as_bytes(), json)?;
    eprintln!("wrote {} plants to {}", rows.len(), json.display());
    Ok(())
}

/// Camera parameters of `sylva cull`.
pub struct CullCamera {
    /// Eye.
    pub eye: Vec3,
    /// Target.
    pub target: Vec3,
    /// Vertical fov in degrees.
    pub fov: f32,
    /// Aspect ratio.
    pub aspect: f32,
    /// Near plane.
    pub near: f32,
    /// Far plane.
    pub far: f32,
}

/// Writes the ids of the plants visible from a camera (BVH cull, exact sphere test).
pub fn cull(plants: usize, seed: u64, c: &CullCamera, json: &Path) -> Result<()> {
    crate::check_fov(c.fov, "--fov")?;
    if !(c.aspect > 0.0 && c.aspect.is_finite()) {
        bail!("--aspect {}: must be positive", c.aspect);
    }
    if !(c.near > 0.0 && c.far > c.near && c.far.is_finite()) {
        bail!("--near {} --far {}: need 0 < near < far", c.near, c.far);
    }
    if (c.target - c.eye).length_squared() == 0.0 {
        bail!("--target must differ from --eye");
    }
    let scene = Scene::default_scene(plants, seed)?;
    let index = PlantIndex::build(&scene.population);
    let cam = Camera { eye: c.eye, target: c.target, fov_y_deg: c.fov, aspect: c.aspect, near: c.near, far: c.far };
    let mut slots = Vec::new();
    index.cull(&cam.frustum(), &mut slots);
    let mut ids: Vec<u64> = slots.iter().map(|&s| plant_id(index.entity(s))).collect();
    ids.sort_unstable();
    let out = serde_json::json!({ "visible": ids.len(), "ids": ids });
    write_bytes(serde_json::to_string(&out)?.as_bytes(), json)?;
    eprintln!("{} of {} plants visible; wrote {}", ids.len(), index.len(), json.display());
    Ok(())
}
