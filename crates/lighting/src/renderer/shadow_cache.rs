//! What a cached shadow map remembers between frames: what it was drawn for (its key) and
//! where, for which eyes and how long it holds (its state), read and updated by
//! `shadow_plan`.

use glam::{DVec3, UVec2, Vec3};

use crate::shadow_fit::LightFit;

/// What a cached map was drawn for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ShadowKey {
    pub(super) heights: Option<(f32, f32)>,
    pub(super) to_sun: Vec3,
    pub(super) reach: f32,
    pub(super) fov_y_deg: f32,
    pub(super) aspect: f32,
    pub(super) near: f32,
    pub(super) generation: u64,
    pub(super) wind: sylva_population::Wind,
}

/// A cascade's cached map: its fit, the slack and eyes it serves, its schedule and the wind's
/// bound it was drawn under.
pub(super) struct ShadowCache {
    pub(super) fit: LightFit,
    /// The eye the map was fitted at.
    pub(super) eye: DVec3,
    /// World centre and radius of the sphere the map covers, and of the sphere it was
    /// fitted around (the slack between them is used up as the slice moves).
    pub(super) center: DVec3,
    pub(super) radius: f64,
    pub(super) inner: f64,
    /// The centre of the eyes the casters were chosen for (the plan's `caster_eye`).
    pub(super) caster_eye: DVec3,
    /// How far the eye may move from `caster_eye` (the plan's `caster_margin`).
    pub(super) margin: f64,
    pub(super) key: ShadowKey,
    pub(super) drawn: bool,
    /// Share of the slack used up at the last frame that reused the map, and how fast it
    /// grows (share a frame), for the redraw schedule.
    pub(super) used: f64,
    pub(super) rate: f64,
    /// Frames the map has served, the one it was drawn for included.
    pub(super) frames: u32,
    /// Texels of the part of its layer it fills (less than the layer's: a map fitted tight
    /// around its slice, or one whose texels the view could not tell apart).
    pub(super) side: UVec2,
    /// The plan's `casters` and `caster_texels`.
    pub(super) casters: LightFit,
    pub(super) caster_side: u32,
    /// Whether it was fitted tight around its slice.
    pub(super) tight: bool,
    /// Frames in a row its slice has been slow enough for a slack map (see
    /// [`SLACK_AFTER_FRAMES`]).
    pub(super) slow_for: u32,
    /// The view's heading a tight map was fitted for: its rectangle holds the slice at that
    /// heading only.
    pub(super) heading: Vec3,
    /// The wind's time it was drawn at: in a wind its casters have moved since.
    pub(super) time: f32,
    /// How fast its casters move at most (m/s, `shadow_wind::casters_sway`; before they are
    /// chosen, the last map's of this cascade or the built-in trees' bound).
    pub(super) sway: f32,
}
