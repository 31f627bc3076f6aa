//! Rendering one frame of a scene: cull for the view and the sun, draw, read back.

use anyhow::Result;
use image::RgbaImage;
use sylva_lighting::{FrameSettings, FrameStats, Gpu, Renderer, SpeciesAsset};
use sylva_population::draws::collect_visible;

use crate::scene::Scene;

/// Creates a renderer for a scene.
pub fn renderer_for(gpu: &Gpu, scene: &Scene, width: u32, height: u32) -> Result<Renderer> {
    let assets: Vec<SpeciesAsset> =
        scene.species.iter().map(|s| SpeciesAsset { model: &s.model, optics: s.optics }).collect();
    let mesh = scene.terrain.mesh(160);
    let origin = glam::Vec3::new(scene.terrain.center.x, 0.0, scene.terrain.center.y);
    Ok(Renderer::new(gpu, &assets, &mesh, origin, &scene.ground, width, height, 2048)?)
}

/// Culls, renders and reads back one frame.
pub fn render_frame(
    gpu: &Gpu,
    renderer: &mut Renderer,
    scene: &Scene,
    settings: &FrameSettings,
) -> Result<(RgbaImage, FrameStats)> {
    let visible = collect_visible(&scene.population, Some(&settings.camera.frustum()));
    let fit = renderer.fit_shadow(settings);
    let casters = collect_visible(&scene.population, Some(&fit.frustum));
    let stats = renderer.render(gpu, settings, &visible, &casters, &fit)?;
    let img = renderer.read_frame(gpu)?;
    Ok((img, stats))
}
