//! One frame: cull and select level of detail for the view and the sun's cascades, build
//! and upload far cells when first seen, draw, read back.

use anyhow::Result;
use glam::Vec3;
use image::RgbaImage;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use sylva_lighting::gpu_types::GpuPoint;
use sylva_lighting::{FrameSettings, FrameStats, Gpu};
use sylva_population::{FAR_NODE, SpeciesId, Transform};
use sylva_scene::Scene;

use crate::frames::Frames;
use crate::shadow_policy::{caster_generation, choose_casters, fit_shadow_heights};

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
        let evergreen = frames.seasons.evergreen(s.0 as usize);
        for p in &sets.organ_points[..n] {
            let mut g = GpuPoint::from_sample(p, size);
            if evergreen {
                g = g.always_drawn();
            }
            g.position = t.place(origin, knee, Vec3::from(p.position), Vec3::ZERO, true).to_array();
            g.normal = m.transform_vector3(Vec3::from(p.normal)).normalize_or(Vec3::Y).to_array();
            out.push(g);
        }
    }
    out.shuffle(&mut rand_pcg::Pcg64Mcg::seed_from_u64(cell as u64));
    (origin, out)
}

/// Gives every plant drawn this frame (in the view and the cascades drawn) its leaves at the
/// frames' day, and the far cells their deciduous species' mean.
fn apply_season(frames: &mut Frames) {
    let Some(day) = frames.day else { return };
    let seasons = &frames.seasons;
    let cells = seasons.cell_foliage(Some(day));
    for draws in std::iter::once(&mut frames.visible).chain(frames.casters.iter_mut()) {
        for (si, s) in draws.species.iter_mut().enumerate() {
            if seasons.evergreen(si) {
                continue;
            }
            for r in sylva_population::Representation::ALL {
                for i in s.list_mut(r) {
                    i.foliage = seasons.foliage(si, i.transform.position, Some(day));
                }
            }
        }
        for c in &mut draws.cells {
            c.foliage = cells;
        }
    }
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

/// How far the wind may move any of the scene's plants (m, `Renderer::sway_reach`), found
/// again when the plants or the wind change.
fn sway_reach(frames: &mut Frames, scene: &Scene, wind: &sylva_population::Wind) -> f32 {
    let generation = frames.index.generation();
    match frames.sway_reach {
        Some((g, w, m)) if g == generation && w == *wind => m,
        _ => {
            let mut q = scene.population.world.query::<(&SpeciesId, &Transform, &sylva_population::WorldSphere)>();
            let m = frames.renderer.sway_reach(wind, q.iter().map(|(s, t, w)| (s.0 as usize, t, w)));
            frames.sway_reach = Some((generation, *wind, m));
            m
        }
    }
}

fn ms(t: std::time::Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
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
    if let Some(img) = frames.tint_pending.take() {
        frames.renderer.update_cover_tint(gpu, &img);
    }
    let t = std::time::Instant::now();
    {
        let _s = tracing::info_span!("cull+lod").entered();
        // In a wind a crown may lean into the frame from beyond its sphere.
        frames.lod.sway_margin = if settings.wind.is_calm() { 0.0 } else { sway_reach(frames, scene, &settings.wind) };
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
    fit_shadow_heights(frames, scene);
    let generation = caster_generation(frames);
    let plan = frames.renderer.plan_shadow(settings, generation);
    choose_casters(frames, scene, settings, &plan);
    apply_season(frames);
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
