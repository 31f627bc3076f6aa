//! Ground vegetation of a scene's frames: the population's [`GroundCover`] (tile records,
//! bands) built from the scene's cover types, field and trunks, and the terrain's cover tint.

use anyhow::Result;
use glam::Vec2;
use image::RgbaImage;
use sylva_lighting::linear_to_srgb8;
use sylva_population::Terrain;
use sylva_population::ground::{CoverParams, GroundCover, GroundSettings, NO_COVER};
use sylva_scene::{GroundSpec, Scene, trunk_radius, trunks};

/// Most pixels a side of the cover tint map.
const TINT_MAX: u32 = 2048;
/// Metres per pixel of the tint map at its finest.
const TINT_METRES: f32 = 0.5;

/// The ground cover of `scene` with `settings`, or `None` where nothing grows (or the
/// settings turn it off).
pub fn ground_cover(scene: &Scene, settings: GroundSettings, seed: u32) -> Result<Option<GroundCover>> {
    let Some(spec) = scene.ground_cover.as_ref().filter(|s| s.grows() && settings.enabled) else { return Ok(None) };
    let radii: Vec<f32> = scene.species.iter().map(|s| trunk_radius(&s.model)).collect();
    let grid = trunks(&scene.population, &radii);
    let mut g = GroundCover::new(spec.covers.clone(), spec.field.clone(), grid, seed)?;
    g.settings = settings;
    Ok(Some(g))
}

/// The colour a cover shows where its blades end: the sward's mean colour half way down.
pub fn sward_color(c: &CoverParams) -> [f32; 3] {
    let k = sylva_lighting::model::sward_light(0.5, c.leaf_area_index());
    std::array::from_fn(|i| 0.5 * (c.base_color[i] + c.tip_color[i]) * k)
}

/// The terrain's cover tint map and its world corners: sRGB the sward's colour half way
/// down (what shows between blades drawn), alpha the cover's index over 15 (0: none), which
/// the terrain reads unfiltered to shade the sward's mean where no blades are drawn.
pub fn cover_tint(spec: &GroundSpec, terrain: &Terrain) -> (RgbaImage, ([f32; 2], [f32; 2])) {
    let (c, h) = (terrain.center, terrain.half_extent());
    let (lo, hi) = (c - h, c + h);
    let size = hi - lo;
    let w = ((size.x / TINT_METRES).ceil() as u32).clamp(1, TINT_MAX);
    let ht = ((size.y / TINT_METRES).ceil() as u32).clamp(1, TINT_MAX);
    let colors: Vec<[u8; 4]> = spec
        .covers
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let s = sward_color(c);
            if i == NO_COVER as usize {
                [0; 4]
            } else {
                let index = (i.min(15) * 17) as u8;
                [linear_to_srgb8(s[0]), linear_to_srgb8(s[1]), linear_to_srgb8(s[2]), index]
            }
        })
        .collect();
    let img = RgbaImage::from_fn(w, ht, |x, y| {
        let p = lo + (Vec2::new(x as f32, y as f32) + 0.5) / Vec2::new(w as f32, ht as f32) * size;
        let i = spec.field.cover_at(p) as usize;
        image::Rgba(colors.get(i).copied().unwrap_or([0; 4]))
    });
    (img, (lo.to_array(), hi.to_array()))
}
