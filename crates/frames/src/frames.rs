//! [`Frames`]: a scene's renderer with its culling, level-of-detail, ground and far-field
//! state, and what the commands ask of it.

use anyhow::Result;
use glam::Vec3;
use image::RgbaImage;
use sylva_lighting::{Gpu, GroundCoverAsset, Renderer, SceneAssets, ShadowPlan, SpeciesAsset, TerrainAsset};
use sylva_population::ground::{GroundCover, GroundSettings};
use sylva_population::{
    FarField, FrameDraws, Lod, LodSettings, PlantIndex, Population, SpeciesId, TerrainTiles, Transform,
};
use sylva_scene::Scene;

use crate::config::FramesConfig;

/// Salt of the ground vegetation's seed (from the terrain's).
const GROUND_SEED: u32 = 0x6772_6173;

/// Renderer plus the per-scene culling and LOD state.
pub struct Frames {
    /// The GPU renderer.
    pub(crate) renderer: Renderer,
    /// Spatial index of the plants.
    pub(crate) index: PlantIndex,
    /// Level-of-detail state.
    pub(crate) lod: Lod,
    /// This frame's draws for the view.
    pub(crate) visible: FrameDraws,
    /// This frame's shadow casters, per cascade (only the cascades drawn are refreshed).
    pub(crate) casters: Vec<FrameDraws>,
    /// The last frame's shadow maps: which were drawn, and how (`None` before the first).
    pub(crate) shadow_plan: Option<ShadowPlan>,
    /// Ground vegetation (`None`: bare ground).
    pub(crate) ground: Option<GroundCover>,
    /// Whether the ground's budget has thinned a frame yet (warned once).
    pub(crate) ground_thinned: bool,
    /// The plant index generation the renderer's shadow heights were found for.
    pub(crate) heights_generation: Option<u64>,
    /// How far the wind may move any plant (culling's margin, m), with the index generation
    /// and the wind it was found for.
    pub(crate) sway_reach: Option<(u64, sylva_population::Wind, f32)>,
    /// A streamed scene's far-field cache, where [`Lod::far`]'s nodes read their points.
    pub(crate) far_pack: Option<crate::far_pack::FarPack>,
    /// Whether cached shadow maps cover only the slice's part between the scene's lowest
    /// ground and highest plant top (on by default; off: the whole slice, as a per-frame map).
    pub(crate) fit_shadows_to_heights: bool,
    /// The scene's species through the year.
    pub(crate) seasons: sylva_scene::Seasons,
    /// The day of the year the plants' leaves are drawn at (`None`: the models' own).
    pub(crate) day: Option<f32>,
    /// The terrain's cover tint map as built and its world corners (with a ground cover).
    tint: Option<(RgbaImage, crate::ground::TintBounds)>,
    /// How much of each tint texel lies under deciduous crowns (made when first needed).
    litter_cover: Option<Vec<f32>>,
    /// The leaf litter the renderer's tint map shows and the day it was made for (0: none,
    /// the map as built).
    litter_shown: (f32, i32),
    /// A tint map to upload before the next frame.
    pub(crate) tint_pending: Option<RgbaImage>,
}

impl Frames {
    /// Plants a plant: into the population, the BVH and its LOD cell (whose merged point set
    /// is rebuilt when next drawn).
    pub fn plant(&mut self, pop: &mut Population, species: SpeciesId, t: Transform) -> Result<hecs::Entity> {
        let e = self.index.plant(pop, species, t)?;
        if let Some(slot) = self.index.slot(e) {
            self.lod.cells.insert(&self.index, slot);
            self.renderer.forget_cell(self.lod.cells.cell_of_slot(slot));
        }
        Ok(e)
    }

    /// Plants a stream's cells at once: as [`Frames::plant`] does, the BVH built again when
    /// they are many, the cached shadows left as they are (see `PlantIndex::plant_many`).
    pub fn plant_streamed(
        &mut self,
        pop: &mut Population,
        plants: &[(SpeciesId, Transform)],
    ) -> Result<Vec<hecs::Entity>> {
        let es = self.index.plant_many(pop, plants, true)?;
        for &e in &es {
            if let Some(slot) = self.index.slot(e) {
                self.lod.cells.insert(&self.index, slot);
                self.renderer.forget_cell(self.lod.cells.cell_of_slot(slot));
            }
        }
        Ok(es)
    }

    /// Fells a plant: from the population, the BVH and its LOD cell (whose merged point set
    /// is rebuilt when next drawn). False if it was not planted.
    pub fn fell(&mut self, pop: &mut Population, e: hecs::Entity) -> bool {
        self.fell_with(pop, e, false)
    }

    /// Fells a streamed plant released behind the walker ([`Frames::fell`], the cached
    /// shadows left as they are).
    pub fn fell_streamed(&mut self, pop: &mut Population, e: hecs::Entity) -> bool {
        self.fell_with(pop, e, true)
    }

    fn fell_with(&mut self, pop: &mut Population, e: hecs::Entity, quiet: bool) -> bool {
        let Some(slot) = self.index.slot(e) else { return false };
        let (cell, radius) = (self.lod.cells.cell_of_slot(slot), self.index.sphere(slot).w);
        let felled = if quiet { self.index.fell_quietly(pop, e) } else { self.index.fell(pop, e) };
        if !felled {
            return false;
        }
        self.lod.cells.remove(slot, radius);
        self.renderer.forget_cell(cell);
        true
    }

    /// Uploads a scene to a new renderer and builds its BVH and LOD state.
    pub fn new(gpu: &Gpu, scene: &Scene, config: &FramesConfig) -> Result<Frames> {
        let assets: Vec<SpeciesAsset> = scene
            .species
            .iter()
            .zip(&scene.lod_sets)
            .map(|(s, l)| SpeciesAsset { model: &s.model, optics: s.optics, lod: Some(l) })
            .collect();
        let tiles = TerrainTiles::new(&scene.terrain);
        let mesh;
        let terrain = match &tiles {
            Some(t) => TerrainAsset::Tiles(t),
            None => {
                mesh = scene.terrain.mesh(160);
                TerrainAsset::Mesh {
                    mesh: &mesh,
                    origin: Vec3::new(scene.terrain.center.x, 0.0, scene.terrain.center.y),
                }
            }
        };
        let settings = GroundSettings { viewport_height: config.renderer.height as f32, ..config.ground };
        let ground = crate::ground::ground_cover(scene, settings, scene.terrain.seed ^ GROUND_SEED)?;
        // The terrain shows the sward's mean wherever a cover grows, blades drawn or not.
        let spec = scene.ground_cover.as_ref().filter(|s| s.grows());
        let tint = spec.map(|s| crate::ground::cover_tint(s, &scene.terrain));
        let ground_cover = spec.zip(tint.as_ref()).map(|(s, (img, bounds))| GroundCoverAsset {
            covers: ground.as_ref().map_or(&s.covers[..], |g| g.covers()),
            tint: img,
            tint_bounds: *bounds,
        });
        let assets = SceneAssets { species: &assets, terrain, ground: &scene.ground, ground_cover };
        let renderer = Renderer::new(gpu, &assets, &config.renderer)?;
        let index = PlantIndex::build(&scene.population);
        let lod_settings = LodSettings { viewport_height: config.renderer.height as f32, ..config.lod };
        let mut lod = Lod::new(scene.lod_species(), lod_settings, &index, index.len() as u32, config.cell_size);
        lod.chunks = scene.organ_chunks();
        Ok(Frames {
            renderer,
            index,
            lod,
            visible: FrameDraws::default(),
            casters: Vec::new(),
            shadow_plan: None,
            ground,
            ground_thinned: false,
            heights_generation: None,
            sway_reach: None,
            far_pack: None,
            fit_shadows_to_heights: true,
            seasons: sylva_scene::Seasons::new(scene),
            day: None,
            tint,
            litter_cover: None,
            litter_shown: (0.0, -1),
            tint_pending: None,
        })
    }

    /// Draws the plants' leaves as they are on `day` (day of the year, see
    /// [`sylva_scene::day_of_year`]; `None`: every model's own leaves, full and green), the
    /// meadow in that day's colours and the leaf litter under `scene`'s deciduous crowns.
    pub fn set_day(&mut self, day: Option<f32>, scene: &Scene) {
        // Without a deciduous species every day's plants look the same (and keep their cached
        // shadows); the meadow still has its year.
        self.day = day.filter(|_| self.seasons.any_deciduous());
        let season = sylva_scene::ground_season(day);
        self.renderer.set_ground_season(season);
        // Leaf litter under the deciduous crowns, in steps of 5 %.
        let litter = (self.seasons.litter(self.day) * 20.0).round() / 20.0;
        let Some((base, bounds)) = &self.tint else { return };
        let key = (litter, self.day.map_or(-1, |d| d.round() as i32));
        if (litter == 0.0 && self.litter_shown.0 == 0.0) || key == self.litter_shown {
            return;
        }
        let cover = self
            .litter_cover
            .get_or_insert_with(|| crate::ground::litter_cover(scene, &self.seasons, base.dimensions(), *bounds));
        let covers = scene.ground_cover.as_ref().map_or(&[][..], |g| &g.covers[..]);
        self.tint_pending = Some(crate::ground::with_litter(base, cover, litter, covers, season));
        self.litter_shown = key;
    }

    /// The day of the year the leaves are drawn at.
    pub fn day(&self) -> Option<f32> {
        self.day
    }

    /// The GPU renderer (its targets, timings and read-backs).
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// The GPU renderer, to change what it draws (effects, history, crowded flags).
    pub fn renderer_mut(&mut self) -> &mut Renderer {
        &mut self.renderer
    }

    /// Reads the last frame back as sRGB pixels.
    pub fn read_frame(&self, gpu: &Gpu) -> Result<RgbaImage> {
        Ok(self.renderer.read_frame(gpu)?)
    }

    /// The level-of-detail settings.
    pub fn lod_settings(&self) -> &LodSettings {
        &self.lod.settings
    }

    /// Sets the level-of-detail settings (the cached shadows follow: see
    /// [`Frames::caster_generation`]).
    pub fn set_lod_settings(&mut self, settings: LodSettings) {
        self.lod.settings = settings;
    }

    /// A new frame size: the renderer's targets and the level of detail's viewport.
    pub fn resize(&mut self, gpu: &Gpu, width: u32, height: u32) -> Result<()> {
        self.renderer.resize(gpu, width, height)?;
        self.set_viewport_height(height);
        Ok(())
    }

    /// The frame height the level of detail and the ground bands size their draws for
    /// (the frame's own, unless a supersampled truth is drawn for a smaller frame).
    pub fn set_viewport_height(&mut self, height: u32) {
        self.lod.settings.viewport_height = height as f32;
        if let Some(g) = &mut self.ground {
            g.settings.viewport_height = height as f32;
        }
    }

    /// Forgets every frame before the next: TAA's and exposure's history, the level of
    /// detail's hysteresis (a still or a jump starts fresh).
    pub fn reset_history(&mut self) {
        self.renderer.reset_history();
        self.lod.reset_history();
    }

    /// Forgets the level of detail's hysteresis alone (TAA and exposure keep theirs).
    pub fn reset_lod_history(&mut self) {
        self.lod.reset_history();
    }

    /// Plants resident in the index.
    pub fn plants_resident(&self) -> usize {
        self.index.len()
    }

    /// The plants of LOD cell `cell` (whose merged point set draws them from afar).
    pub fn cell_members(&self, cell: u32) -> Vec<hecs::Entity> {
        self.lod.cells.members(cell).iter().map(|&slot| self.index.entity(slot)).collect()
    }

    /// This frame's draws for the view.
    pub fn visible(&self) -> &FrameDraws {
        &self.visible
    }

    /// The shadow casters of each cascade, as last chosen.
    pub fn casters(&self) -> &[FrameDraws] {
        &self.casters
    }

    /// The last frame's shadow maps: which were drawn, and how (`None` before the first).
    pub fn shadow_plan(&self) -> Option<&ShadowPlan> {
        self.shadow_plan.as_ref()
    }

    /// Ground vegetation (`None`: bare ground).
    pub fn ground(&self) -> Option<&GroundCover> {
        self.ground.as_ref()
    }

    /// Ground vegetation, to change its settings (`None`: bare ground).
    pub fn ground_mut(&mut self) -> Option<&mut GroundCover> {
        self.ground.as_mut()
    }

    /// The far field of a streamed scene (`None`: none drawn).
    pub fn far_field(&self) -> Option<&FarField> {
        self.lod.far.as_ref()
    }

    /// Takes the far field out (drawn again after [`Frames::restore_far_field`]).
    pub fn take_far_field(&mut self) -> Option<FarField> {
        self.lod.far.take()
    }

    /// Puts a far field taken by [`Frames::take_far_field`] back.
    pub fn restore_far_field(&mut self, far: Option<FarField>) {
        self.lod.far = far;
    }

    /// Marks the plants changed: the cached shadows are drawn again.
    pub fn touch_plants(&mut self) {
        self.index.touch();
    }

    /// Whether cached shadow maps cover only the slice's part between the scene's lowest
    /// ground and highest plant top (the default) or the whole slice.
    pub fn fit_shadows_to_heights(&mut self, on: bool) {
        self.fit_shadows_to_heights = on;
    }
}
