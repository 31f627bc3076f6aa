//! The shadow and caster policy: what each cascade's casters may cost, which cascades are
//! crowded and how a crowded map's texels follow the view, the heights the maps cover, and
//! what a cached map depends on. The renderer (`sylva_lighting`) draws what this decides;
//! level-of-detail selection (`sylva_population`) chooses casters within its budgets.

use sylva_lighting::{FrameSettings, ShadowPlan};
use sylva_population::{Camera, FrameDraws, WorldSphere};
use sylva_population::{CasterLight, Projector, occlusion_bins_for_map};
use sylva_scene::Scene;

use crate::frames::Frames;

/// Caster points a map texel may cost: a shadow map records coverage, not the leaves' look,
/// so past this a dense forest's casters are thinned evenly and grown (the built-in scene's
/// busiest cascade costs 0.10 a texel at 800 × 450, so the budget binds only in forests).
pub const CASTER_POINTS_PER_TEXEL: f64 = 0.125;

/// Share of a whole layer's caster budget a crowded cascade's casters must still exceed,
/// before thinning, to stay crowded: a crowded map's coarser texels thin its own casters,
/// so without this margin a cascade flips between crowded and not from frame to frame.
pub const CROWDED_KEEP: f64 = 0.25;

/// Where in its slice (log depth, 0 near, 1 far) the view's pixels set the nearest crowded
/// cascade's texels: it holds the walker's feet, where a shadow is seen closest, and starts
/// at the near plane, which no receiver reaches (0.85 is 5.0 m of the default 0.1–10 m).
pub const NEAREST_SEEN_AT: f32 = 0.85;

/// Ground cover reaches this high above the ground (metres), with room to spare.
const COVER_TOP: f32 = 2.0;

/// The caster point budget of a map of `width` × `height` texels of `texel` metres, whose
/// shadows the view sees from `seen_from` metres on (the cascade's near bound) with pixels
/// `pixel_angle` radians across: [`CASTER_POINTS_PER_TEXEL`] a texel, counting only the
/// texels the view can tell apart (where one pixel's footprint holds several texels, points
/// finer than a pixel cannot show).
pub fn caster_points_for_map((width, height): (u32, u32), texel: f32, seen_from: f32, pixel_angle: f32) -> u64 {
    let footprint = seen_from * pixel_angle;
    let resolved =
        if texel > 0.0 && footprint > texel { (f64::from(texel) / f64::from(footprint)).powi(2) } else { 1.0 };
    (CASTER_POINTS_PER_TEXEL * resolved * f64::from(width) * f64::from(height)).round() as u64
}

/// Where the view sees crowded cascade `k`'s slice, as a share of its log depth: the far
/// bound (its coarsest pixels) for every cascade but the nearest, [`NEAREST_SEEN_AT`] there.
pub fn crowded_seen_share(k: usize) -> f32 {
    if k == 0 { NEAREST_SEEN_AT } else { 1.0 }
}

/// Whether a cascade's casters crowd its layer: before thinning they held more points than
/// a budget for the whole layer of `layer` texels a side (`max_points` kept, `thinned` the
/// share kept, `None` if none were thinned). A cascade already crowded stays so down to
/// [`CROWDED_KEEP`] of that budget.
pub fn crowded(max_points: u64, thinned: Option<f32>, layer: u32, was_crowded: bool) -> bool {
    let layer_budget = CASTER_POINTS_PER_TEXEL * f64::from(layer).powi(2);
    let bound = if was_crowded { CROWDED_KEEP * layer_budget } else { layer_budget };
    thinned.is_some_and(|share| max_points as f64 / f64::from(share) > bound)
}

/// What a cached shadow map's casters depend on besides the sun: the plants and the LOD
/// settings (the viewer's +/−, L). The map is drawn again when it changes (see
/// `Renderer::plan_shadow`).
pub fn caster_generation(frames: &Frames) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let l = &frames.lod.settings;
    frames.index.generation().hash(&mut h);
    // The leaves cast what the day leaves of them.
    frames.day.map(f32::to_bits).hash(&mut h);
    (l.quality.to_bits(), l.enabled, l.points_per_px2.to_bits(), l.viewport_height.to_bits()).hash(&mut h);
    h.finish()
}

/// World heights between which the scene has surfaces to shadow: its ground, the ground
/// cover on it and the plants' tops (their bounding spheres'), half a metre spare.
pub fn receiver_heights(scene: &Scene) -> (f32, f32) {
    let (lo, hi) = scene.terrain.height_bounds();
    let mut q = scene.population.world.query::<&WorldSphere>();
    let top = q.iter().map(|w| w.center.y + w.radius).fold(hi + COVER_TOP, f32::max);
    (lo - 0.5, top + 0.5)
}

/// Tells the renderer the heights its cached maps cover, when the plants changed.
pub(crate) fn fit_shadow_heights(frames: &mut Frames, scene: &Scene) {
    if !frames.fit_shadows_to_heights {
        frames.renderer.set_shadow_heights(None);
    } else if frames.heights_generation != Some(frames.index.generation()) {
        frames.renderer.set_shadow_heights(Some(receiver_heights(scene)));
        frames.heights_generation = Some(frames.index.generation());
    }
}

/// Chooses the casters of every cascade `plan` draws this frame, within their budgets, and
/// tells the renderer which cascades are crowded.
pub(crate) fn choose_casters(frames: &mut Frames, scene: &Scene, settings: &FrameSettings, plan: &ShadowPlan) {
    let cam = settings.camera;
    // Radians a pixel of the view spans (the casters' budget counts the texels it resolves).
    let pixel_angle = frames.renderer.pixel_angle(&cam);
    let layer = frames.renderer.shadow_map_size();
    frames.casters.resize_with(plan.cascades.len(), FrameDraws::default);
    for k in plan.drawn() {
        let _s = tracing::info_span!("casters", cascade = k).entered();
        let c = &plan.cascades[k];
        let was_crowded = frames.renderer.crowded_casters(k);
        // In a wind a crown may lean into the light's volume from beyond its sphere.
        let volume = c.casters.frustum.widened(frames.lod.sway_margin);
        let light = CasterLight {
            volume: &volume,
            to_sun: settings.to_sun,
            eye_margin: c.caster_margin,
            nearest: c.near,
            texel: c.fit.texel_world,
            shape_texel: if was_crowded { c.fit.texel_world } else { 0.0 },
            // The map's matrix takes positions relative to this frame's eye.
            projector: Some(Projector { clip: c.casters.view_proj_rel, origin: cam.eye, ortho: true }),
            occlusion_bins: occlusion_bins_for_map((c.caster_texels, c.caster_texels), layer),
            // The points the drawn part of the layer takes.
            max_points: caster_points_for_map(c.texels.into(), c.fit.texel_world, c.near, pixel_angle),
        };
        let eye = Camera { eye: c.caster_eye, ..cam };
        frames.lod.select_casters(&scene.population, &frames.index, &light, &eye, &mut frames.casters[k]);
        let now = crowded(light.max_points, frames.casters[k].thinned, layer, was_crowded);
        frames.renderer.set_crowded_casters(k, now.then(|| crowded_seen_share(k)));
    }
}

#[cfg(test)]
mod tests {
    use super::{CASTER_POINTS_PER_TEXEL, CROWDED_KEEP, caster_points_for_map, crowded, crowded_seen_share};

    /// The budget is the map's texels while a pixel at the cascade's near bound spans no more
    /// than a texel, and shrinks by the texels a pixel's footprint holds beyond that.
    #[test]
    fn the_caster_budget_counts_the_texels_the_view_resolves() {
        let full = (CASTER_POINTS_PER_TEXEL * 2048.0 * 2048.0) as u64;
        // A pixel spans 1 cm at 10 m; texels of 2 cm: the view resolves every texel.
        assert_eq!(caster_points_for_map((2048, 2048), 0.02, 10.0, 0.001), full);
        // No texel size or a view at the eye: no limit from the view.
        assert_eq!(caster_points_for_map((2048, 2048), 0.0, 10.0, 0.001), full);
        assert_eq!(caster_points_for_map((2048, 2048), 0.02, 0.0, 0.001), full);
        // A pixel spans 2 texels across, 4 texels: a quarter.
        assert_eq!(caster_points_for_map((2048, 2048), 0.005, 10.0, 0.001), full / 4);
        // Smaller maps cost less.
        assert!(caster_points_for_map((1024, 1024), 0.005, 10.0, 0.001) < full / 4);
        // A rectangle counts its texels: half the square, half the points.
        assert_eq!(caster_points_for_map((2048, 1024), 0.02, 10.0, 0.001), full / 2);
    }

    /// A cascade turns crowded past the layer's budget before thinning, stays crowded down
    /// to `CROWDED_KEEP` of it, and is never crowded when nothing was thinned.
    #[test]
    fn crowding_turns_on_past_the_layer_and_off_below_its_keep() {
        let layer = 2048u32;
        let budget = CASTER_POINTS_PER_TEXEL * f64::from(layer).powi(2);
        let kept = (budget * 0.5) as u64;
        // Kept half the budget after keeping a third of them: 1.5 budgets before thinning.
        assert!(crowded(kept, Some(1.0 / 3.0), layer, false));
        // Kept half the budget at 0.9: under one budget before thinning.
        assert!(!crowded(kept, Some(0.9), layer, false));
        // Already crowded: stays so above CROWDED_KEEP of the budget…
        assert!(crowded(kept, Some(0.9), layer, true));
        // …and turns off below it.
        let few = (budget * CROWDED_KEEP * 0.5) as u64;
        assert!(!crowded(few, Some(0.9), layer, true));
        assert!(!crowded(u64::MAX, None, layer, true));
    }

    #[test]
    fn the_nearest_crowded_cascade_is_seen_inside_its_slice_the_others_at_their_far_bound() {
        assert!(crowded_seen_share(0) > 0.5 && crowded_seen_share(0) < 1.0);
        assert_eq!(crowded_seen_share(1), 1.0);
        assert_eq!(crowded_seen_share(3), 1.0);
    }
}
