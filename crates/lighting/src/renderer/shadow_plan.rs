//! Which cascades' shadow maps a frame draws and which it reuses. Each cascade is fitted to
//! its slice of the view; with the cache on, a cascade's map has `CACHE_SCALE` times the
//! per-frame map's texels a side on a world-fixed texel grid (the far cascades at the
//! per-frame map's texel size, so they shadow as a per-frame map would; the near ones with
//! coarser texels and more slack, see [`REACH_FROM_LAST`]) and is drawn again only when the
//! sun, the plants or the settings change or its slice is about to leave it. A new map is
//! placed ahead of its slice along the slice's motion of the last frames (`shadow_motion::LEAD`), so the
//! slice crosses it instead of starting at its centre. Redraws that
//! are not yet forced are spread over frames, at most one a frame: each reused map's slack
//! is used up at a rate measured frame by frame, and a map is drawn early, soonest deadline
//! first, only when waiting a frame more would leave two maps due on one frame. A crowded
//! cascade (casters over a whole layer's point budget: a forest) takes texels no finer than
//! the view's pixels where it sees them, in the first part of its layer (`crowded`).

use glam::{DVec3, UVec2, Vec3};

use super::Renderer;
use super::map_side::{TIGHT_STEP, seen_depth, view_resolved_side};
use super::shadow_cache::{ShadowCache, ShadowKey};
use super::shadow_motion::{LEAD, SliceMotion, early_redraw, lead};
use super::shadow_wind::{blown, wind_deadline, wind_holds, wind_margin};
use crate::cascades::MAX_CASCADES;
use crate::settings::FrameSettings;
use crate::shadow_fit::{self, LightFit};

/// One cascade's map in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CascadePlan {
    /// The light's projection for this frame's eye; its frustum culls the casters.
    pub fit: LightFit,
    /// Whether the map is drawn this frame.
    pub redraw: bool,
    /// The eye may move this many metres from where the map is drawn before it is drawn
    /// again: casters must be chosen as fine as any eye within it would need (0: per-frame).
    pub caster_margin: f32,
    /// Where the eye is expected while the map is reused: casters are chosen for any eye
    /// within `caster_margin` of it (the frame's eye for a per-frame map).
    pub caster_eye: Vec3,
    /// View depth where the cascade begins (metres): casters need no finer detail than a
    /// shadow seen from there.
    pub near: f32,
    /// View depth where it ends.
    pub far: f32,
    /// Texels (along the light's right and up) of the part of its layer the map fills, from
    /// the layer's first texel: the layer's square, or less for a crowded map whose texels
    /// the view resolves, and a rectangle around the slice for a map fitted tight around a
    /// slice that outruns any slack (a cascade redrawn every frame anyway); the rest of the
    /// layer is cleared.
    pub texels: UVec2,
    /// The light's projection its casters are chosen in (culled by its frustum, occluded
    /// in its clip space): `fit`, or for a tight map the square around its slice's sphere.
    /// Occlusion is statistical (a crown's core closes a share of each bin it covers, gaps
    /// or not) and a caster's box is judged by the bins inside the volume alone: in the
    /// rectangle, at an 8° sun, the crowns at the sun's end of the volume hid the casters
    /// whose shadows reach the walker's feet.
    pub casters: LightFit,
    /// Texels a side of `casters`' square (its occlusion bins follow them).
    pub caster_texels: u32,
    /// How fast (m/s) the wind moves the map's casters' crowns at most: a reused map's is its
    /// casters' when it was drawn; a drawn map's is the estimate its schedule starts from
    /// (its cascade's last casters', else the built-in trees' bound). 0 in calm air.
    pub sway: f32,
    /// Whether the map is fitted tight around its slice: a per-frame map, drawn again
    /// whenever the eye moves (see `TIGHT_AFTER_FRAMES` in shadow_plan.rs).
    pub tight: bool,
}

/// The shadow maps of a frame, one per cascade.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowPlan {
    /// Every cascade, nearest first.
    pub cascades: Vec<CascadePlan>,
}

impl ShadowPlan {
    /// Indices of the cascades drawn this frame.
    pub fn drawn(&self) -> Vec<usize> {
        (0..self.cascades.len()).filter(|&k| self.cascades[k].redraw).collect()
    }
}

/// Texels a side of a cached map per texel of the per-frame map: 12.5 % more reach, so a
/// cascade's slice may move by an eighth of its radius before the map is drawn again.
pub(super) const CACHE_SCALE: f32 = 1.125;

/// Radius of a cached map over its slice's, from the last cascade back: the last two keep the
/// per-frame map's texels (12.5 % more reach); the nearer ones trade texel size for slack
/// (the third from last 1.5, the fourth 2), since their slices are small and a walker
/// crosses them in a few frames: the nearest then has 2.7 cm texels and 15 m of slack in
/// the default view instead of 1.5 cm and 1.9 m (one map to 120 m: 15 cm).
const REACH_FROM_LAST: [f32; 4] = [CACHE_SCALE, CACHE_SCALE, 1.5, 2.0];

/// A cascade whose map served no more frames than this (the slice left its slack by the
/// next frame) is next fitted tight around its slice, at the texel size the slack map would
/// have, into the part of its layer that takes (the slice within the band where lookups
/// take the map whole): a map drawn every frame anyway costs its slack's texels in fill
/// for nothing (a forest's casters cover each texel of a near map tens of times over). A
/// tight map is a per-frame map: no lead, casters chosen for this frame's eye, reused only
/// while the eye stands still. It goes back to slack once the slice's speed would leave a
/// slack map lasting at least [`SLACK_PAYS`] times its cost (the ratio of their texels),
/// counted without the lead, for [`SLACK_AFTER_FRAMES`] frames in a row. A slice so fast
/// that a new slack map would serve it one frame at most goes tight at once (`outrun` in
/// `refit`), as does one whose slack map would not last its cost.
pub(super) const TIGHT_AFTER_FRAMES: u32 = 1;

/// A slack map must be expected to last this many times the ratio of its texels to a tight
/// map's (frames at the slice's speed, without the lead) to be drawn instead of a tight
/// map. In the 10 M forest's walk at 640 × 360 the nearest cascade's slack map (2304² texels
/// of 2 cm, its casters chosen for every eye within 12 m: 1.7–2.0 M triangles) took 1.3–1.6
/// s of shadow against 0.3–0.5 s for a tight one (880 × 1104 texels, 0.6–1.3 M triangles),
/// and where the walk set out and at its bend slack maps drawn at the reach² rule served 1
/// to 3 frames: the walk's slowest frames.
pub(super) const SLACK_PAYS: f64 = 1.0;

/// Frames in a row a tight map's slice must move slowly enough for a slack map (one lasting
/// [`SLACK_PAYS`] times its cost) before its cascade goes back to slack: the 100 M forest's
/// walk slows to 1.5 m a frame for one frame at a bend and speeds up again, and the slack
/// map drawn there served two frames at four times a tight map's cost (its slowest frame).
pub(super) const SLACK_AFTER_FRAMES: u32 = 2;

/// A map around the slice that would last fewer frames than this at the slice's speed is
/// fitted to the slice swept through the turn of the next [`SWEEP_FRAMES`] instead, if that
/// lasts twice as long: the view is turning.
const TURN_FRAMES: f64 = 2.0;

/// Frames of the view's turn (at its smoothed rate) a map made while turning holds the slice
/// for (from half a turn on, at any heading): longer lives cost coarser texels. Measured on
/// the default walk (`bench shadows`, far FLIP against cascades a frame): 3 frames 0.0599 /
/// 0.71, 4: 0.0630 / 0.54, 6: 0.0644 / 0.58, 10: 0.0650 / 0.58, any heading: 0.0663 / 0.58.
const SWEEP_FRAMES: f64 = 3.0;

impl Renderer {
    /// Radians a pixel of the frame spans at the centre of the view of camera `c`.
    pub fn pixel_angle(&self, c: &sylva_population::Camera) -> f32 {
        2.0 * (c.fov_y_deg.to_radians() * 0.5).tan() / self.size().1.max(1) as f32
    }

    /// The shadow maps of a frame: each cascade fitted to its slice of the view and drawn
    /// every frame, or (with `RendererConfig::shadow_cache`) a map around the slice drawn
    /// again only when the sun, the shadow settings or the plants (`generation`, see
    /// `PlantIndex::generation`) change or the slice is about to leave it, and in a wind
    /// once its casters' crowns may have moved [`super::WIND_TEXELS`] of its texels since it
    /// was drawn (at the fastest of them, [`crate::wind::crown_speed`]). Cull each drawn
    /// cascade's casters with its `fit.frustum`.
    pub fn plan_shadow(&mut self, settings: &FrameSettings, generation: u64) -> ShadowPlan {
        let c = &settings.camera;
        let cfg = self.cascades;
        let n = (cfg.count as usize).clamp(1, MAX_CASCADES);
        let (nears, fars) = (cfg.nears(c.near), cfg.fars());
        let l = settings.to_sun.normalize_or(Vec3::Y);
        let reach = settings.shadow_reach;
        let slice = |k: usize| shadow_fit::slice_sphere(c, nears[k], fars[k]);
        if !self.cache_shadows {
            let cascades = (0..n)
                .map(|k| {
                    let (center, radius) = slice(k);
                    let fit = shadow_fit::fit_around(c.eye, center, radius, l, reach, self.shadow.size);
                    CascadePlan {
                        fit,
                        redraw: true,
                        caster_margin: 0.0,
                        caster_eye: c.eye,
                        near: nears[k],
                        far: fars[k],
                        texels: UVec2::splat(self.shadow.size),
                        casters: fit,
                        caster_texels: self.shadow.size,
                        sway: crate::wind::sway_speed(&settings.wind),
                        tight: false,
                    }
                })
                .collect();
            return ShadowPlan { cascades };
        }
        // A cached map's texel size is fixed for its life, so it may follow the slice's
        // part between the receivers' heights (which would shimmer in a per-frame map).
        let heights = self.shadow_heights;
        let slice = |k: usize| match heights {
            Some(h) => shadow_fit::receiver_sphere(c, nears[k], fars[k], h),
            None => slice(k),
        };
        let key = ShadowKey {
            heights,
            to_sun: settings.to_sun,
            reach,
            fov_y_deg: c.fov_y_deg,
            aspect: c.aspect,
            near: c.near,
            generation,
            wind: settings.wind,
        };
        let eye = c.eye.as_dvec3();
        self.shadow_cache.resize_with(n, || None);
        self.shadow_motion.resize_with(n, SliceMotion::default);
        for k in 0..n {
            let center = eye + slice(k).0.as_dvec3();
            self.shadow_motion[k].update(eye, center, c.forward(), settings.time);
        }
        let mut plans = Vec::with_capacity(n);
        // Each reused cascade's frames left before its slice would leave its map.
        let mut left: Vec<(usize, f64)> = Vec::new();
        let all_points: Vec<Vec<Vec3>> =
            (0..n).map(|k| shadow_fit::slice_points(c, nears[k], fars[k], heights)).collect();
        for k in 0..n {
            let points = &all_points[k];
            // How far the slice's part reaches from a cached map's centre.
            let reach_from =
                |center: DVec3| points.iter().map(|p| (eye + p.as_dvec3()).distance(center)).fold(0.0, f64::max);
            let reached = self.shadow_cache[k].as_ref().map(|cache| reach_from(cache.center));
            // In a wind a map is kept while its casters' crowns have moved less than
            // `WIND_TEXELS` of its texels since it was drawn (the nearest, of the finest
            // texels, is drawn every frame).
            let step = self.shadow_motion[k].time_step;
            if let Some(cache) = &mut self.shadow_cache[k]
                && let Some(reached) = reached
                && wind_holds(cache.sway, cache.fit.texel_world, settings.time - cache.time)
                && cache.drawn
                && cache.key == key
                && reached <= cache.radius
                && eye.distance(cache.caster_eye) <= cache.margin
                && (!cache.tight || cache.heading == c.forward())
            {
                let used = ((reached - cache.inner) / (cache.radius - cache.inner).max(1e-9))
                    .max(eye.distance(cache.caster_eye) / cache.margin.max(1e-9));
                // A turn or a stop changes the rate at once; a faster walk is seen a frame late,
                // so the rate decays slowly. A slice still closing on the centre its map was
                // placed ahead at crosses it before it leaves.
                let delta = used - cache.used;
                cache.rate = delta.abs().max(cache.rate * 0.7).max(1e-4);
                cache.used = used;
                let to_go = if delta < 0.0 { 1.0 + used.max(0.0) } else { 1.0 - used };
                let wind_left = wind_deadline(cache.sway, cache.fit.texel_world, settings.time - cache.time, step);
                left.push((k, (to_go / cache.rate).min(wind_left)));
                cache.frames += 1;
                let fit = cache.fit.moved((eye - cache.eye).as_vec3());
                plans.push(CascadePlan {
                    fit,
                    redraw: false,
                    caster_margin: cache.margin as f32,
                    caster_eye: cache.caster_eye.as_vec3(),
                    near: nears[k],
                    far: fars[k],
                    texels: cache.side,
                    casters: cache.casters.moved((eye - cache.eye).as_vec3()),
                    caster_texels: cache.caster_side,
                    sway: cache.sway,
                    tight: cache.tight,
                });
                continue;
            }
            plans.push(self.refit(k, settings, key, (slice(k), points), (nears[k], fars[k])));
        }
        // A map the wind outruns within a frame, or a tight one, is drawn every frame
        // whatever the schedule does: it does not count as the frame's one redraw.
        let step = |k: usize| self.shadow_motion[k].time_step;
        let blown = |k: usize| self.shadow_cache[k].as_ref().is_none_or(|c| blown(c.sway, c.fit.texel_world, step(k)));
        if !(0..n).any(|k| plans[k].redraw && !plans[k].tight && !blown(k))
            && let Some(k) = early_redraw(left)
        {
            plans[k] = self.refit(k, settings, key, (slice(k), &all_points[k]), (nears[k], fars[k]));
        }
        ShadowPlan { cascades: plans }
    }

    /// A new cached map for cascade `k` around its slice (`sphere`: centre relative to the
    /// eye, radius; `points`: the corners of its part to shadow), drawn this frame. It goes
    /// ahead of the slice's motion; while the view turns too fast for a map around the slice
    /// to last [`TURN_FRAMES`], the map holds the slice swept through the turn of the next
    /// [`SWEEP_FRAMES`] (`sweep_sphere`: coarser texels, at any heading from half a turn on).
    fn refit(
        &mut self,
        k: usize,
        settings: &FrameSettings,
        key: ShadowKey,
        (sphere, points): ((Vec3, f32), &[Vec3]),
        (near, far): (f32, f32),
    ) -> CascadePlan {
        let c = &settings.camera;
        let eye = c.eye.as_dvec3();
        let l = settings.to_sun.normalize_or(Vec3::Y);
        let from_last = self.cascades.count.saturating_sub(1) as usize - k.min(self.cascades.count as usize - 1);
        let reach = REACH_FROM_LAST[from_last.min(REACH_FROM_LAST.len() - 1)];
        let motion = self.shadow_motion.get(k).copied().unwrap_or_default();
        // Frames a map around a sphere of `radius` lasts at `speed` (metres a frame).
        let life = |radius: f32, speed: f64| (1.0 + LEAD) * (radius * (reach - 1.0)) as f64 / speed.max(1e-9);
        let tight = life(sphere.1, motion.center_velocity.length());
        // A slice moving so fast that a new slack map around its sphere would serve it one
        // frame at most (the walk of 15 m a frame through a forest, the nearest cascade's
        // slack 12 m) outruns any slack, turning or not: its map is fitted tight at once, as
        // any map there is drawn again next frame. (A slack map drawn there, swept through a
        // turn or as the walk sped up from its start, served one frame at up to four times
        // the tight map's cost: the 100 M forest's slowest frames.) The speed is the larger
        // of the smoothed one and the last step, which shows a walk speeding up at once.
        let outrun = life(sphere.1, motion.center_velocity.length().max(motion.center_step)) < 2.0;
        // A map that would outlive TURN_FRAMES needs no sweep. A swept map lasts through its
        // turn (any turn from half a turn on) or until the walker leaves it.
        let swept = (!outrun && tight < TURN_FRAMES)
            .then(|| {
                let turn = motion.yaw_velocity * SWEEP_FRAMES;
                let swept = shadow_fit::sweep_sphere(points, turn as f32);
                let turn_life = if turn.abs() >= std::f64::consts::PI { f64::INFINITY } else { SWEEP_FRAMES };
                (swept, turn_life.min(life(swept.1, motion.eye_velocity.length())))
            })
            .filter(|&(_, swept_life)| swept_life > 2.0 * tight);
        let ((slice_center, slice_radius), velocity) = match swept {
            Some((swept, _)) => (swept, motion.eye_velocity),
            None => (sphere, motion.center_velocity),
        };
        // A crowded cascade's texels need be no finer than a pixel spans where the view sees
        // them (the share of its slice the caller set); any other keeps the whole layer.
        let layer = self.shadow.size;
        let size = if let Some(share) = self.crowded_seen_share(k) {
            let footprint = seen_depth(share, near, far) * self.pixel_angle(c);
            view_resolved_side(layer, 2.0 * slice_radius * reach, footprint)
        } else {
            layer
        };
        let texel = 2.0 * slice_radius * reach / size as f32;
        // A map the wind forces again by the next frame (the nearest, of the finest
        // texels) is a per-frame map: fitted tight like one the walk outruns.
        let prev = self.shadow_cache[k].as_ref().filter(|p| p.drawn);
        let sway =
            prev.filter(|p| p.key.wind == key.wind).map_or_else(|| crate::wind::sway_speed(&settings.wind), |p| p.sway);
        let blown = blown(sway, texel, motion.time_step);
        // A tight map holds its slice inside the band where lookups take it whole (the
        // outer `overlap` of its half-width blends into the next cascade).
        let tight_side = ((size as f32 / reach / (1.0 - self.cascades.overlap).max(0.5)).ceil() as u32)
            .div_ceil(TIGHT_STEP)
            * TIGHT_STEP;
        // The rectangle a tight map fills: its slice seen from the sun, within the band where
        // lookups take the map whole, on the slack map's texel grid.
        let (rect_center, half) = shadow_fit::light_rect(points, l);
        let band = (1.0 - self.cascades.overlap).max(0.5);
        let rect = ((2.0 * half / texel / band).ceil().as_uvec2().map(|s| s.div_ceil(TIGHT_STEP)) * TIGHT_STEP)
            .clamp(UVec2::splat(TIGHT_STEP), UVec2::splat(tight_side.max(TIGHT_STEP)));
        // A slack map costs its texels' fill against a tight map's (its casters, chosen for
        // every eye within its slack, cost more again): it pays only if it lasts at least
        // that many frames (`SLACK_PAYS`).
        let cost = f64::from(size).powi(2) / (f64::from(rect.x) * f64::from(rect.y));
        // Frames a slack map would last at the slice's speed, without the lead, and frames in
        // a row a tight map's slice has been that slow.
        let slack_frames = (slice_radius * (reach - 1.0)) as f64 / motion.center_velocity.length().max(1e-9);
        let pays = slack_frames >= SLACK_PAYS * cost;
        let slow_for = prev.filter(|p| p.tight && pays).map_or(0, |p| p.slow_for + 1);
        let tight = swept.is_none()
            && tight_side < size
            && (outrun
                || blown
                || !pays
                || prev.is_some_and(|p| {
                    if p.tight { slow_for < SLACK_AFTER_FRAMES } else { p.key == key && p.frames <= TIGHT_AFTER_FRAMES }
                }));
        let side = if tight { tight_side.max(TIGHT_STEP) } else { size };
        let radius = (texel * side as f32 * 0.5) as f64;
        // Walking straight on, the slice leaves the map when the eye has moved this far. A
        // tight map is a per-frame map (reused only while the eye stands still): its casters
        // are chosen for this eye, as fine as its shadows are seen from here.
        // In a wind the map is drawn again once its casters may have moved `WIND_TEXELS`:
        // they need be fine only for the eyes the walk reaches before that.
        let margin = if tight {
            0.0
        } else {
            let slack = radius - slice_radius as f64;
            wind_margin(sway, texel, motion.time_step, motion.eye_velocity.length(), slack)
        };
        // The map and the casters' eye go ahead of where the slice and the eye are heading.
        let ahead = lead(velocity, margin);
        let caster_eye = eye + lead(motion.eye_velocity, margin);
        let reach_sun = settings.shadow_reach;
        let square = shadow_fit::fit_texels(c.eye, slice_center + ahead.as_vec3(), texel, side, l, reach_sun);
        // A tight map is drawn into the rectangle its slice covers seen from the sun (within
        // the band where lookups take it whole, on the same texel grid): about half the
        // square's texels. Its casters are still chosen in the square (see
        // `CascadePlan::casters`).
        let (fit, texels) = if tight {
            (shadow_fit::fit_rect(c.eye, rect_center, texel, rect, radius as f32, l, reach_sun), rect)
        } else {
            (square, UVec2::splat(side))
        };
        let center = eye + slice_center.as_dvec3() + ahead;
        let inner = slice_radius as f64;
        let reach_now = points.iter().map(|p| (eye + p.as_dvec3()).distance(center)).fold(0.0, f64::max);
        self.shadow_cache[k] = Some(ShadowCache {
            fit,
            eye,
            center,
            radius,
            inner,
            caster_eye,
            margin,
            key,
            drawn: false,
            used: ((reach_now - inner) / margin.max(1e-9)).max((caster_eye - eye).length() / margin.max(1e-9)),
            rate: 0.0,
            frames: 1,
            slow_for: if tight { slow_for } else { 0 },
            side: texels,
            casters: square,
            caster_side: side,
            tight,
            heading: c.forward(),
            time: settings.time,
            sway,
        });
        CascadePlan {
            fit,
            redraw: true,
            caster_margin: margin as f32,
            caster_eye: caster_eye.as_vec3(),
            near,
            far,
            texels,
            casters: square,
            caster_texels: side,
            sway,
            tight,
        }
    }
}
