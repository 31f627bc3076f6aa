//! Rendering frames of a scene: cull and select LOD for the view and the sun, upload far
//! cells when first seen, draw, read back.

use anyhow::Result;
use glam::Vec3;
use image::RgbaImage;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use sylva_lighting::gpu_types::GpuPoint;
use sylva_lighting::{
    FrameSettings, FrameStats, Gpu, GroundCoverAsset, Renderer, RendererConfig, SceneAssets, SpeciesAsset, TerrainAsset,
};
use sylva_population::ground::{GroundCover, GroundSettings};
use sylva_population::{
    CASTER_POINTS_PER_TEXEL, CasterLight, FAR_NODE, FrameDraws, Lod, LodSettings, PlantIndex, Population, Projector,
    SpeciesId, TerrainTiles, Transform, caster_points_for_map, occlusion_bins_for_map,
};

use sylva_scene::Scene;

use sylva_scene::CELL_SIZE;

/// Salt of the ground vegetation's seed (from the terrain's).
const GROUND_SEED: u32 = 0x6772_6173;

/// Renderer plus the per-scene culling and LOD state.
pub struct Frames {
    /// The GPU renderer.
    pub renderer: Renderer,
    /// Spatial index of the plants.
    pub index: PlantIndex,
    /// Level-of-detail state.
    pub lod: Lod,
    /// This frame's draws for the view.
    pub visible: FrameDraws,
    /// This frame's shadow casters, per cascade (only the cascades drawn are refreshed).
    pub casters: Vec<FrameDraws>,
    /// The last frame's shadow maps: which were drawn, and how (`None` before the first).
    pub shadow_plan: Option<sylva_lighting::ShadowPlan>,
    /// Ground vegetation (`None`: bare ground).
    pub ground: Option<GroundCover>,
    /// Whether the ground's budget has thinned a frame yet (warned once).
    ground_thinned: bool,
    /// The plant index generation the renderer's shadow heights were found for.
    heights_generation: Option<u64>,
    /// A streamed scene's far-field cache, where [`Lod::far`]'s nodes read their points.
    pub far_pack: Option<crate::far_pack::FarPack>,
    /// Whether cached shadow maps cover only the slice's part between the scene's lowest
    /// ground and highest plant top (on by default; off: the whole slice, as a per-frame map).
    pub fit_shadows_to_heights: bool,
}

/// How frames of a scene are set up: the renderer (size, shadow map, HDR) and the level of
/// detail (quality, on/off, cell size). `FramesConfig::new(w, h)` is the default view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FramesConfig {
    /// Frame size, shadow map size and the HDR path.
    pub renderer: RendererConfig,
    /// Level-of-detail settings (`viewport_height` follows the frame height).
    pub lod: LodSettings,
    /// Side of the far cells in metres.
    pub cell_size: f32,
    /// Ground vegetation: on or off, its bands and budget (`viewport_height` follows the
    /// frame height).
    pub ground: GroundSettings,
}

impl FramesConfig {
    /// A `width` × `height` HDR frame with default LOD and cells.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            renderer: RendererConfig::new(width, height),
            lod: LodSettings::default(),
            cell_size: CELL_SIZE,
            ground: GroundSettings::default(),
        }
    }

    /// The same with the HDR path on or off.
    pub fn hdr(mut self, on: bool) -> Self {
        self.renderer.hdr = on;
        self
    }

    /// The same with these LOD settings (`enabled: false` draws full polygons).
    pub fn lod(mut self, lod: LodSettings) -> Self {
        self.lod = lod;
        self
    }

    /// The same with the shadow maps cached (redrawn when needed) or drawn every frame.
    pub fn shadow_cache(mut self, on: bool) -> Self {
        self.renderer.shadow_cache = on;
        self
    }

    /// The same with these shadow cascades.
    pub fn cascades(mut self, cascades: sylva_lighting::CascadeConfig) -> Self {
        self.renderer.cascades = cascades;
        self
    }

    /// The same with what a scene file's `[shadows]` sets (the rest as it is).
    pub fn shadows(mut self, s: &sylva_scene::Shadows) -> Self {
        let c = &mut self.renderer.cascades;
        c.count = s.cascades.unwrap_or(c.count);
        c.first_far = s.first_far.unwrap_or(c.first_far);
        c.max_distance = s.max_distance.unwrap_or(c.max_distance);
        c.overlap = s.overlap.unwrap_or(c.overlap);
        self.renderer.shadow_size = s.map_size.unwrap_or(self.renderer.shadow_size);
        self
    }

    /// The same with `samples` per pixel (1: no MSAA; masked foliage uses alpha-to-coverage).
    pub fn msaa(mut self, samples: u32) -> Self {
        self.renderer.msaa = samples;
        self
    }

    /// The same with this anti-aliasing (MSAA samples, or TAA).
    pub fn aa(mut self, aa: crate::Aa) -> Self {
        self.renderer.msaa = aa.samples();
        self.renderer.taa = aa.temporal();
        self
    }

    /// The same with a depth pre-pass of the view's polygons or not.
    pub fn depth_prepass(mut self, on: bool) -> Self {
        self.renderer.depth_prepass = on;
        self
    }

    /// The same with LOD quads of 4 indexed vertices (the default) or 6 unindexed ones.
    pub fn indexed_quads(mut self, on: bool) -> Self {
        self.renderer.indexed_quads = on;
        self
    }

    /// The same with LOD points shaded once per point in the vertex stage, or per fragment.
    pub fn points_shaded_once(mut self, on: bool) -> Self {
        self.renderer.points_shaded_once = on;
        self
    }

    /// The same with view points at the least size drawn as one-pixel point primitives (the
    /// default) or as triangles.
    pub fn pixel_points(mut self, on: bool) -> Self {
        self.renderer.pixel_points = on;
        self
    }

    /// The same with ground vegetation on or off.
    pub fn ground(mut self, on: bool) -> Self {
        self.ground.enabled = on;
        self
    }

    /// The same with these ground vegetation settings.
    pub fn ground_settings(mut self, g: GroundSettings) -> Self {
        self.ground = g;
        self
    }

    /// The same with far cells of `size` metres.
    pub fn cell_size(mut self, size: f32) -> Self {
        self.cell_size = size;
        self
    }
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
        let tint =
            ground.as_ref().and(scene.ground_cover.as_ref()).map(|s| crate::ground::cover_tint(s, &scene.terrain));
        let ground_cover = ground.as_ref().zip(tint.as_ref()).map(|(g, (img, bounds))| GroundCoverAsset {
            covers: g.covers(),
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
            far_pack: None,
            fit_shadows_to_heights: true,
        })
    }
}

/// The merged, randomly ordered point set of a far cell: the first points of each member's
/// species set, in world space relative to the cell's centre, sized for the share they stand for.
pub fn cell_points(scene: &Scene, frames: &Frames, cell: u32) -> (Vec3, Vec<GpuPoint>) {
    let origin = frames.lod.cells.sphere(cell).truncate();
    let k = frames.lod.cell_points_per_plant as usize;
    let mut out = Vec::new();
    let mut q = scene.population.world.query::<(&Transform, &SpeciesId)>();
    let view = q.view();
    for &slot in frames.lod.cells.members(cell) {
        let Some((t, s)) = view.get(frames.index.entity(slot)) else { continue };
        let Some(sets) = scene.lod_sets.get(s.0 as usize) else { continue };
        let n = sets.organ_points.len().min(k);
        if n == 0 {
            continue;
        }
        let size = sets.organ_point_size * (sets.organ_points.len() as f32 / n as f32).sqrt() * t.mean_scale();
        let m = t.matrix_relative(origin);
        let knee = scene.population.species.get(s.0 as usize).map_or(0.0, |i| i.form.knee);
        for p in &sets.organ_points[..n] {
            let mut g = GpuPoint::from_sample(p, size);
            g.position = t.place(origin, knee, Vec3::from(p.position), Vec3::ZERO, true).to_array();
            g.normal = m.transform_vector3(Vec3::from(p.normal)).normalize_or(Vec3::Y).to_array();
            out.push(g);
        }
    }
    out.shuffle(&mut rand_pcg::Pcg64Mcg::seed_from_u64(cell as u64));
    (origin, out)
}

/// Culls, selects LOD, renders and reads back one frame.
pub fn render_frame(
    gpu: &Gpu,
    frames: &mut Frames,
    scene: &Scene,
    settings: &FrameSettings,
) -> Result<(RgbaImage, FrameStats)> {
    let stats = draw_frame(gpu, frames, scene, settings)?;
    let img = frames.renderer.read_frame(gpu)?;
    Ok((img, stats))
}

/// CPU time of the app's stages of one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    /// BVH cull, LOD selection and batching for the view.
    pub cull_lod_ms: f64,
    /// The same for the shadow casters.
    pub casters_ms: f64,
    /// Building and uploading far cells seen for the first time.
    pub cells_ms: f64,
    /// Renderer: instance and uniform upload.
    pub upload_ms: f64,
    /// Renderer: recording the passes.
    pub encode_ms: f64,
    /// Renderer: queue submit.
    pub submit_ms: f64,
}

/// Culls, selects LOD and submits one frame without reading it back.
pub fn draw_frame(gpu: &Gpu, frames: &mut Frames, scene: &Scene, settings: &FrameSettings) -> Result<FrameStats> {
    Ok(draw_frame_timed(gpu, frames, scene, settings)?.0)
}

fn ms(t: std::time::Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// What a cached shadow map's casters depend on besides the sun: the plants and the LOD
/// settings (the viewer's +/−, L). The map is drawn again when it changes (see
/// `Renderer::plan_shadow`).
pub fn caster_generation(frames: &Frames) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let l = &frames.lod.settings;
    frames.index.generation().hash(&mut h);
    (l.quality.to_bits(), l.enabled, l.points_per_px2.to_bits(), l.viewport_height.to_bits()).hash(&mut h);
    h.finish()
}

/// Ground cover reaches this high above the ground (metres), with room to spare.
const COVER_TOP: f32 = 2.0;

/// Share of a whole layer's caster budget a crowded cascade's casters must still exceed,
/// before thinning, to stay crowded. A crowded map's texels are coarser and its casters
/// take no more points than those resolve, so its own count falls below what made it
/// crowded: the 100 M forest's last cascade held 2.3–2.7 M points at the layer's texels
/// and 0.49–0.83 M at its crowded 368², against a layer budget of 0.66 M, and went back
/// and forth between a 368² and a 2304² map (the 2304² ones its slowest frames).
const CROWDED_KEEP: f64 = 0.25;

/// World heights between which the scene has surfaces to shadow: its ground, the ground
/// cover on it and the plants' tops (their bounding spheres'), half a metre spare.
pub fn receiver_heights(scene: &Scene) -> (f32, f32) {
    let (lo, hi) = scene.terrain.height_bounds();
    let mut q = scene.population.world.query::<&sylva_population::WorldSphere>();
    let top = q.iter().map(|w| w.center.y + w.radius).fold(hi + COVER_TOP, f32::max);
    (lo - 0.5, top + 0.5)
}

/// [`draw_frame`] with the time of each CPU stage (also recorded as tracing spans).
pub fn draw_frame_timed(
    gpu: &Gpu,
    frames: &mut Frames,
    scene: &Scene,
    settings: &FrameSettings,
) -> Result<(FrameStats, StageTimes)> {
    let mut st = StageTimes::default();
    let cam = settings.camera;
    let t = std::time::Instant::now();
    {
        let _s = tracing::info_span!("cull+lod").entered();
        frames.lod.select(&scene.population, &frames.index, &cam, &mut frames.visible);
        if let Some(g) = &mut frames.ground {
            g.select(&scene.terrain, &cam, &mut frames.visible.ground);
            let d = &frames.visible.ground;
            if d.clamped && !frames.ground_thinned {
                frames.ground_thinned = true;
                eprintln!(
                    "warning: ground cover: more candidate blades in view than the budget of {} a frame; thinned evenly to {:.0} % (first seen here, not repeated)",
                    g.settings.budget,
                    d.frame.thin * 100.0
                );
            }
        }
    }
    st.cull_lod_ms = ms(t);
    let t = std::time::Instant::now();
    if !frames.fit_shadows_to_heights {
        frames.renderer.set_shadow_heights(None);
    } else if frames.heights_generation != Some(frames.index.generation()) {
        frames.renderer.set_shadow_heights(Some(receiver_heights(scene)));
        frames.heights_generation = Some(frames.index.generation());
    }
    let generation = caster_generation(frames);
    let plan = frames.renderer.plan_shadow(settings, generation);
    // Radians a pixel of the view spans (the casters' budget counts the texels it resolves).
    let pixel_angle = frames.renderer.pixel_angle(&cam);
    frames.casters.resize_with(plan.cascades.len(), FrameDraws::default);
    for k in plan.drawn() {
        let _s = tracing::info_span!("casters", cascade = k).entered();
        let c = &plan.cascades[k];
        let light = CasterLight {
            volume: &c.casters.frustum,
            to_sun: settings.to_sun,
            eye_margin: c.caster_margin,
            nearest: c.near,
            texel: c.fit.texel_world,
            shape_texel: if frames.renderer.crowded_casters(k) { c.fit.texel_world } else { 0.0 },
            // The map's matrix takes positions relative to this frame's eye.
            projector: Some(Projector { clip: c.casters.view_proj_rel, origin: cam.eye, ortho: true }),
            occlusion_bins: occlusion_bins_for_map(
                (c.caster_texels, c.caster_texels),
                frames.renderer.shadow_map_size(),
            ),
            // The points the drawn part of the layer takes.
            max_points: caster_points_for_map(c.texels.into(), c.fit.texel_world, c.near, pixel_angle),
        };
        let eye = sylva_population::Camera { eye: c.caster_eye, ..cam };
        frames.lod.select_casters(&scene.population, &frames.index, &light, &eye, &mut frames.casters[k]);
        // Crowded: more points than a budget for the whole layer, before thinning; a crowded
        // cascade stays so down to `CROWDED_KEEP` of it (its coarser texels thin its casters).
        let layer_budget = CASTER_POINTS_PER_TEXEL * f64::from(frames.renderer.shadow_map_size()).powi(2);
        let bound = if frames.renderer.crowded_casters(k) { CROWDED_KEEP * layer_budget } else { layer_budget };
        let crowded = frames.casters[k].thinned.is_some_and(|share| light.max_points as f64 / f64::from(share) > bound);
        frames.renderer.set_crowded_casters(k, crowded);
    }
    st.casters_ms = ms(t);
    let t = std::time::Instant::now();
    {
        let _s = tracing::info_span!("cells").entered();
        for c in frames.visible.cells.iter().map(|c| c.cell).collect::<Vec<_>>() {
            if frames.renderer.needs_cell(c) {
                let (origin, pts) = match &frames.far_pack {
                    Some(pack) if sylva_population::is_far_node(c) => pack.points((c & !FAR_NODE) as usize)?,
                    _ => cell_points(scene, frames, c),
                };
                frames.renderer.upload_cell(gpu, c, origin, &pts);
            }
        }
    }
    st.cells_ms = ms(t);
    let stats = {
        let _s = tracing::info_span!("render").entered();
        frames.renderer.render(gpu, settings, &frames.visible, &frames.casters, &plan)?
    };
    frames.shadow_plan = Some(plan);
    let r = frames.renderer.timings();
    (st.upload_ms, st.encode_ms, st.submit_ms) = (r.upload_ms, r.encode_ms, r.submit_ms);
    Ok((stats, st))
}
