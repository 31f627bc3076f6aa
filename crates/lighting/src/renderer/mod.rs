//! The renderer: a frame is prepared (uniforms, materials, instances), then each pass
//! records into one command encoder (shadow → lighting with sky and points → tone mapping),
//! then it is submitted. See `docs/ARCHITECTURE.md` for who owns what.

use std::time::Instant;

use glam::Vec3;
use image::RgbaImage;
use sylva_population::{FrameDraws, Representation};

use crate::atmosphere::gpu::{AtmosphereTables, ViewKey};
use crate::cascades::CascadeConfig;
use crate::error::LightingError;
use crate::gpu::Gpu;
use crate::gpu_types::{GpuInstance, GpuPoint};
use crate::instances::{InstanceChunks, PolygonInstances};
use crate::layouts::{BindLayouts, FrameBindings};
use crate::passes::Geometry;
use crate::passes::blit::BlitPass;
use crate::passes::ground::GroundPass;
use crate::passes::lighting::LightingPass;
use crate::passes::points::PointsPass;
use crate::passes::prepass::PrepassPass;
use crate::passes::shadow::ShadowPass;
use crate::passes::sky::SkyPass;
use crate::passes::taa::TaaPass;
use crate::passes::tonemap::ToneMapPass;
use crate::settings::{FrameSettings, FrameStats, RenderTimings, RendererConfig, SceneAssets};
use crate::sky::{Sh9, SkyModel};
use crate::species_gpu::ModelConsts;
use crate::species_gpu::{Samplers, SpeciesGpu};
use crate::targets::{COLOR_FORMAT, FrameTargets};
use crate::terrain_gpu::TerrainGpu;
use crate::timestamps::PassTimer;

mod map_side;
mod msaa;
mod readback;
mod shadow_cache;
mod shadow_motion;
mod shadow_plan;
mod shadow_wind;
mod sway;
mod uniforms;

use msaa::check_msaa;
use shadow_cache::ShadowCache;
use shadow_motion::SliceMotion;
use shadow_plan::CACHE_SCALE;
pub use shadow_plan::{CascadePlan, ShadowPlan};
pub use shadow_wind::WIND_TEXELS;

/// The renderer: GPU-resident species and terrain, frame targets and the passes.
pub struct Renderer {
    targets: FrameTargets,
    frame: FrameBindings,
    species: Vec<SpeciesGpu>,
    terrain: TerrainGpu,
    instances: InstanceChunks<GpuInstance>,
    shadow: ShadowPass,
    sky: SkyPass,
    lighting: LightingPass,
    prepass: Option<PrepassPass>,
    points: PointsPass,
    /// Ground vegetation (with a ground cover).
    ground: Option<GroundPass>,
    /// World (x, z) corners of the cover tint map.
    cover_bounds: Option<([f32; 2], [f32; 2])>,
    /// The cover types' rows of the sward table (`FrameUniform::sward`).
    sward: [[f32; 4]; 48],
    /// The season's factor on the ground cover's colours (linear; 1: their own).
    ground_season: [f32; 3],
    /// The terrain's cover tint map (rewritten for the season's leaf litter).
    cover_tint: wgpu::Texture,
    tonemap: Option<ToneMapPass>,
    taa: Option<TaaPass>,
    blit: Option<BlitPass>,
    timer: Option<PassTimer>,
    timings: RenderTimings,
    sky_cache: Option<(SkyModel, Sh9)>,
    /// The physical atmosphere's tables (black until a frame asks for the atmosphere).
    atmosphere: AtmosphereTables,
    /// The atmosphere's light for the tables' key: sun colour and SH sky.
    atmosphere_light: Option<(ViewKey, Vec3, Sh9)>,
    /// Each cascade's cached map, when `RendererConfig::shadow_cache` is on.
    shadow_cache: Vec<Option<ShadowCache>>,
    /// Each cascade's recent motion, for where its next cached map goes.
    shadow_motion: Vec<SliceMotion>,
    /// Whether each cascade's casters were crowded when last chosen.
    crowded_casters: [Option<f32>; crate::cascades::MAX_CASCADES],
    /// World heights (low, high) between which the scene has surfaces to shadow.
    shadow_heights: Option<(f32, f32)>,
    cache_shadows: bool,
    /// How the cascades split the view.
    cascades: CascadeConfig,
}

impl Renderer {
    /// Uploads the scene's species, terrain and ground texture and creates the targets and
    /// passes of `config`.
    pub fn new(gpu: &Gpu, scene: &SceneAssets, config: &RendererConfig) -> Result<Self, LightingError> {
        let (device, queue) = (&gpu.device, &gpu.queue);
        let samples = check_msaa(gpu, config)?;
        if config.taa && samples > 1 {
            return Err(LightingError::Invalid("TAA and MSAA together are not supported: choose one".into()));
        }
        let targets = FrameTargets::new(device, config.width, config.height, config.hdr, samples, config.taa)?;
        let layouts = BindLayouts::new(device);
        // Anisotropic filtering where the adapter offers it, except on a software rasteriser:
        // lavapipe's takes 60× as long on some views at any anisotropy above 1 (frame 54 of
        // the default walk at 320 × 180 under TAA: 30.1 s against 0.50 s).
        let anisotropic =
            gpu.adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING)
                && gpu.adapter.get_info().device_type != wgpu::DeviceType::Cpu;
        let samplers = Samplers::new(device, anisotropic);
        let map_size = if config.shadow_cache {
            (config.shadow_size as f32 * CACHE_SCALE).round() as u32
        } else {
            config.shadow_size
        };
        config.cascades.validate()?;
        let shadow = ShadowPass::new(device, &layouts, map_size, config.cascades.count);
        // Without a ground cover the tint map is one transparent texel: the terrain as drawn.
        let blank = RgbaImage::from_pixel(1, 1, image::Rgba([0, 0, 0, 0]));
        let tint_image = scene.ground_cover.map_or(&blank, |g| g.tint);
        let tint = crate::textures::upload(device, queue, tint_image, None, "cover tint");
        let tint_view = tint.create_view(&Default::default());
        let atmosphere = AtmosphereTables::new(device);
        let frame =
            FrameBindings::new(device, &layouts, &shadow.view, &tint_view, &atmosphere, config.cascades.count as usize);
        let species = (scene.species.iter().enumerate())
            .map(|(i, s)| SpeciesGpu::new((device, queue), &layouts, &samplers, s, i))
            .collect::<Result<Vec<_>, _>>()?;
        let terrain = TerrainGpu::new((device, queue), &layouts, &samplers, &scene.terrain, scene.ground);
        let lit = targets.lit_target();
        let sets: Vec<_> = scene.species.iter().map(|s| (s.lod, s.optics, ModelConsts::of(s.model))).collect();
        let ground = scene
            .ground_cover
            .map(|g| GroundPass::new(device, &layouts, lit, (&frame, &shadow.view), &atmosphere, g.covers));
        Ok(Self {
            frame,
            species,
            terrain,
            instances: InstanceChunks::new(device, "instances"),
            shadow,
            sky: SkyPass::new(device, &layouts, lit),
            lighting: LightingPass::new(device, &layouts, lit, config.depth_prepass),
            prepass: config.depth_prepass.then(|| PrepassPass::new(device, &layouts, samples)),
            points: PointsPass::new(
                device,
                &layouts,
                lit,
                &sets,
                (config.indexed_quads, config.points_shaded_once, config.pixel_points),
            ),
            ground,
            cover_bounds: scene.ground_cover.map(|g| g.tint_bounds),
            sward: scene.ground_cover.map_or([[0.0; 4]; 48], |g| {
                let mut t = [[0.0; 4]; 48];
                for (i, c) in g.covers.iter().enumerate().skip(1).take(15) {
                    t[3 * i..3 * i + 3].copy_from_slice(&crate::gpu_types::sward_rows(c));
                    // The shape row's free z: how far the cover follows the season.
                    t[3 * i + 2][2] = crate::gpu_types::cover_season_weight(c);
                }
                t
            }),
            ground_season: [1.0; 3],
            cover_tint: tint,
            tonemap: config.hdr.then(|| ToneMapPass::new(device, &targets, COLOR_FORMAT)),
            taa: config.taa.then(|| TaaPass::new(device, &targets, lit.format)),
            blit: None,
            timer: PassTimer::new(gpu),
            timings: RenderTimings::default(),
            sky_cache: None,
            atmosphere,
            atmosphere_light: None,
            shadow_cache: Vec::new(),
            shadow_motion: Vec::new(),
            crowded_casters: [None; crate::cascades::MAX_CASCADES],
            shadow_heights: None,
            cache_shadows: config.shadow_cache,
            cascades: config.cascades,
            targets,
        })
    }

    /// Tells the renderer the world heights (low, high) between which the scene has
    /// surfaces to shadow (its ground and plant tops; `None`: anywhere): cached shadow maps
    /// then cover only that part of each cascade's slice, with finer texels.
    pub fn set_shadow_heights(&mut self, heights: Option<(f32, f32)>) {
        self.shadow_heights = heights.filter(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo <= hi);
    }

    /// Frame width and height.
    pub fn size(&self) -> (u32, u32) {
        self.targets.size()
    }

    /// Records and submits one frame. `visible` are the plants in the view, `casters[k]`
    /// those in the light volume of cascade `k`'s fit (see [`Renderer::plan_shadow`]; read
    /// only for the cascades the plan draws).
    pub fn render(
        &mut self,
        gpu: &Gpu,
        settings: &FrameSettings,
        visible: &FrameDraws,
        casters: &[FrameDraws],
        plan: &ShadowPlan,
    ) -> Result<FrameStats, LightingError> {
        let (device, queue) = (&gpu.device, &gpu.queue);
        let t_start = Instant::now();
        let eye = settings.camera.eye;
        let shadows = settings.effects.shadows && settings.to_sun.y > 0.0;
        let drawn: Vec<usize> =
            if shadows { plan.drawn().into_iter().filter(|&k| k < casters.len()).collect() } else { Vec::new() };
        let atmosphere = self.update_atmosphere(gpu, settings);
        let mut uniform = self.frame_uniform(settings, plan, shadows, atmosphere);
        uniform.sward_band = sward_band(&visible.ground);
        self.frame.write(queue, &uniform);
        for &k in &drawn {
            let mut u = uniform;
            u.light_view_proj = plan.cascades[k].fit.view_proj_rel.to_cols_array_2d();
            self.frame.write_cascade(queue, k, &u);
        }
        for s in &mut self.species {
            s.update(queue, settings);
        }
        let tiles_before = self.terrain.tile_stats().map_or(0, |t| t.1);
        self.terrain.update(queue, settings);
        let caster_sets: Vec<&FrameDraws> = drawn.iter().map(|&k| &casters[k]).collect();
        let polygons = PolygonInstances::new(self.species.len(), visible, &caster_sets, eye, self.terrain.origin);
        let pixel_angle = self.pixel_angle(&settings.camera);
        let points = self.points.prepare((device, queue), (settings, pixel_angle), visible, &caster_sets);
        self.instances.write(device, queue, &polygons.data);
        if let Some(g) = &mut self.ground {
            g.prepare((device, queue), &visible.ground, &settings.camera);
        }

        let t_encode = Instant::now();
        let mut stats = FrameStats::default();
        if let Some((drawn, built)) = self.terrain.tile_stats() {
            (stats.terrain_tiles, stats.terrain_tiles_built) = (drawn as u32, (built - tiles_before) as u32);
        }
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        let geometry = Geometry {
            terrain: &self.terrain.part,
            species: &self.species,
            instances: &self.instances,
            runs: &polygons.species,
        };
        let mut terrain_bases = Vec::new();
        let forms: Vec<_> = self.species.iter().map(|s| s.sway).collect();
        for (slot, &k) in drawn.iter().enumerate() {
            let ts = self.timer.as_ref().and_then(|t| t.shadow(slot, drawn.len()));
            let texels = plan.cascades[k].texels;
            self.terrain.bases_in(&plan.cascades[k].casters.frustum, &mut terrain_bases);
            let at = (k, slot, texels);
            self.shadow.record(&mut enc, at, &terrain_bases, &self.frame, (&geometry, &self.points), ts, &mut stats);
            let c = caster_sets[slot];
            stats.shadow_instances += (c.instances() - c.count(Representation::Polygons)) as u64;
            if let Some(cache) = self.shadow_cache.get_mut(k).and_then(Option::as_mut) {
                cache.drawn = true;
                cache.sway = sway::casters_sway(&settings.wind, c, &forms);
            }
        }
        (stats.shadow_points, stats.shadow_lines) = (points.shadow.points, points.shadow.lines);
        stats.shadow_drawn = !drawn.is_empty();
        stats.cascades_drawn = drawn.len() as u32;
        stats.cascade_mask = drawn.iter().fold(0, |m, &k| m | 1 << k);
        if let Some(p) = &self.prepass {
            p.record(&mut enc, &self.targets, &self.frame, &geometry, &mut stats);
        }
        let ts = self.timer.as_ref().map(PassTimer::lighting);
        self.lighting.record(&mut enc, &self.targets, &self.frame, &self.sky, &geometry, &self.points, ts, &mut stats);
        stats.instances += (visible.instances() - visible.count(Representation::Polygons)) as u64;
        (stats.points, stats.lines) = (points.main.points, points.main.lines);
        let ground_ran = self.ground.as_ref().is_some_and(GroundPass::active);
        if let Some(g) = self.ground.as_ref().filter(|g| g.active()) {
            let ts = (self.timer.as_ref().map(PassTimer::ground_select), self.timer.as_ref().map(PassTimer::ground));
            g.record(&mut enc, &self.targets, &self.frame, ts, &mut stats);
            stats.ground_candidates = visible.ground.evaluated();
        }
        if let Some(t) = &mut self.taa {
            t.record(queue, &mut enc, self.targets.lit_view(), (&settings.camera, settings.time));
            stats.draw_calls += 1;
        }
        if let Some(t) = &self.tonemap {
            t.record(queue, &mut enc, &self.targets.color_view, settings.exposure);
            stats.draw_calls += 1;
        }
        if let Some(t) = &mut self.timer {
            t.resolve(&mut enc, !drawn.is_empty(), ground_ran);
        }

        let t_submit = Instant::now();
        queue.submit([enc.finish()]);
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        let t_end = Instant::now();
        self.timings = RenderTimings {
            upload_ms: ms(t_start, t_encode),
            encode_ms: ms(t_encode, t_submit),
            submit_ms: ms(t_submit, t_end),
        };
        Ok(stats)
    }

    /// Copies the last frame into a texture the caller owns — a window surface or an
    /// engine's render target — of any renderable format, scaled to its size.
    pub fn copy_to(&mut self, gpu: &Gpu, target: &wgpu::TextureView, format: wgpu::TextureFormat) {
        let source = &self.targets.color_view;
        let blit = self.blit.get_or_insert_with(|| BlitPass::new(&gpu.device, source));
        let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("copy") });
        blit.record(&gpu.device, &mut enc, target, format);
        gpu.queue.submit([enc.finish()]);
    }

    /// Recreates the frame targets at a new size (a window was resized).
    pub fn resize(&mut self, gpu: &Gpu, width: u32, height: u32) -> Result<(), LightingError> {
        let samples = self.targets.samples();
        let taa = self.taa.is_some();
        self.targets = FrameTargets::new(&gpu.device, width, height, self.tonemap.is_some(), samples, taa)?;
        if let Some(t) = &mut self.tonemap {
            t.resize(&gpu.device, &self.targets);
        }
        if let Some(t) = &mut self.taa {
            t.resize(&gpu.device, &self.targets);
        }
        if let Some(b) = &mut self.blit {
            b.set_source(&gpu.device, &self.targets.color_view);
        }
        Ok(())
    }

    /// Limits polygon and point instance buffers to `n` instances each (tests of the split;
    /// default: 1 M or the adapter's limit).
    pub fn set_instance_chunk(&mut self, n: u64) {
        self.instances.set_per_chunk(n);
        self.points.set_instance_chunk(n);
    }

    /// Whether frames are anti-aliased temporally (jittered and blended with the history).
    pub fn is_taa(&self) -> bool {
        self.taa.is_some()
    }

    /// Gives the next frame the TAA jitter of cycle offset `index` (the cycle repeats every
    /// 16 frames), so that frame `i` of a walk is jittered alike whether a run starts at
    /// its beginning or mid-way (a shard). No-op without TAA.
    pub fn set_jitter_index(&mut self, index: u32) {
        if let Some(t) = &mut self.taa {
            t.set_jitter_index(index);
        }
    }

    /// Forgets the frames the automatic exposure remembers, so that the next frame is exposed
    /// for itself alone: call it between unrelated frames (a figure sequence). No-op on the
    /// 8-bit path.
    pub fn reset_exposure(&self, gpu: &Gpu) {
        if let Some(t) = &self.tonemap {
            t.reset(&gpu.queue);
        }
    }

    /// Forgets the TAA history, so that the next frame is shown as drawn: call it at a cut
    /// (the camera jumps) or when the scene changes under the camera. No-op without TAA.
    pub fn reset_history(&mut self) {
        if let Some(t) = &mut self.taa {
            t.reset();
        }
    }

    /// Whether frames go through the HDR target and tone mapping.
    pub fn is_hdr(&self) -> bool {
        self.tonemap.is_some()
    }

    /// Texels a side of each cascade's shadow map.
    pub fn shadow_map_size(&self) -> u32 {
        self.shadow.size
    }

    /// Tells the renderer whether cascade `k`'s casters crowd its layer (a forest: every
    /// caster thinned, its points grown), and if so where the view sees them: `Some(share)`
    /// of the way through the slice in log depth (0 its near bound, 1 its far bound). The
    /// cascade's next cached map then has texels no finer than the view's pixels at that
    /// depth; per-frame maps (`shadow_cache` off) always take the whole layer.
    pub fn set_crowded_casters(&mut self, k: usize, seen_share: Option<f32>) {
        if let Some(c) = self.crowded_casters.get_mut(k) {
            *c = seen_share;
        }
    }

    /// Whether cascade `k`'s casters were crowded when last chosen (see
    /// [`Renderer::set_crowded_casters`]).
    pub fn crowded_casters(&self, k: usize) -> bool {
        self.crowded_seen_share(k).is_some()
    }

    /// Where in its slice the view sees crowded cascade `k` (`None`: not crowded).
    pub fn crowded_seen_share(&self, k: usize) -> Option<f32> {
        self.crowded_casters.get(k).copied().flatten()
    }

    /// CPU stage times of the last [`Renderer::render`].
    pub fn timings(&self) -> RenderTimings {
        self.timings
    }

    /// Whether the adapter gives GPU timestamps.
    pub fn has_timestamps(&self) -> bool {
        self.timer.is_some()
    }

    /// Whether a far cell's merged point set still has to be uploaded.
    pub fn needs_cell(&self, cell: u32) -> bool {
        !self.points.sets.has_cell(cell)
    }

    /// Drops a far cell's merged point set (a plant of it was planted or felled), so that
    /// [`Renderer::needs_cell`] asks for it again.
    pub fn forget_cell(&mut self, cell: u32) {
        self.points.sets.forget_cell(cell);
    }

    /// Uploads a far cell's merged point set (positions relative to `origin`).
    pub fn upload_cell(&mut self, gpu: &Gpu, cell: u32, origin: Vec3, points: &[GpuPoint]) {
        self.points.upload_cell(&gpu.device, cell, origin, points);
    }
}

/// Where the terrain shows the sward's mean (`FrameUniform::sward_band`): between polygon
/// blades it shows the ground under them; from the polygons' end on it fades to the mean;
/// with no blades drawn it is the mean everywhere.
fn sward_band(g: &sylva_population::ground::GroundDraws) -> [f32; 4] {
    let f = &g.frame;
    if g.tiles.is_empty() {
        return [0.0; 4];
    }
    if f.polygon_distance >= f.line_distance {
        // Every blade a polygon to the end: no fade.
        return [f.line_distance, f.line_distance + 1e-3, 1.0, 0.0];
    }
    // A line stands for the blades around it, not for the ground between them: past the
    // polygons the gaps show the sward's mean (the soil's share of it is hidden at the
    // grazing views of the line band), so the lines' thinning toward their end leaves no
    // darker seam.
    [f.polygon_distance, 1.25 * f.polygon_distance, 1.0, 0.0]
}
