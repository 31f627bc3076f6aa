//! `sylva cull`: the ids of the plants a camera sees in the built-in scene (BVH cull, exact
//! sphere test), as JSON.

use std::path::Path;

use anyhow::{Result, bail};
use glam::Vec3;
use sylva_population::{Camera, PlantIndex};
use sylva_scene::Scene;

use crate::commands::inspect::plant_id;
use crate::output::write_bytes;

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
    crate::cli::check_fov(c.fov, "--fov")?;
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
