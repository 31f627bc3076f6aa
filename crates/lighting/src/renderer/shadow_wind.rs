//! How long a cached shadow map holds in a wind. Its casters move at most
//! [`crate::wind::sway_speed`] metres a second, so a map drawn at time t₀ is kept while
//! `(t − t₀) · sway` stays under [`WIND_TEXELS`] of its texels; that deadline is known when the
//! map is drawn, so the map's casters need only be fine enough for the eyes the walk reaches
//! before it ([`wind_margin`]) and the schedule can draw it early, one map a frame
//! ([`wind_deadline`]).

use super::shadow_motion::SAFETY_FRAMES;

/// Texels a cached map's casters' crowns may have moved since it was drawn before it is
/// drawn again. The lookup filters over (2r + 1)² taps of 2 × 2 texels (r = 1: a support
/// four texels wide), so a shift of two texels moves a filtered edge by half its ramp.
pub const WIND_TEXELS: f64 = 2.0;

/// Seconds a map of texel size `texel` (m) holds under casters moving at `sway` m/s
/// (infinite in calm air).
pub(super) fn wind_life(sway: f32, texel: f32) -> f64 {
    if sway <= 0.0 { f64::INFINITY } else { WIND_TEXELS * texel as f64 / sway as f64 }
}

/// Whether the wind outruns a map within a frame (`step` seconds): it is drawn every frame.
pub(super) fn blown(sway: f32, texel: f32, step: f64) -> bool {
    wind_life(sway, texel) < step
}

/// Whether a map drawn `age` seconds ago still holds.
pub(super) fn wind_holds(sway: f32, texel: f32, age: f32) -> bool {
    (age.abs() as f64) < wind_life(sway, texel)
}

/// A map's deadline for the wind in the frames [`super::shadow_motion::early_redraw`] takes
/// (a slack map's frames left before its slice leaves it, of which it keeps
/// `SAFETY_FRAMES` in hand): a map drawn `age` seconds ago serves the next `s` frames (at
/// `step` seconds a frame) while `age + s · step` is under its life; it is due after them,
/// exactly, so none of the safety is taken off.
pub(super) fn wind_deadline(sway: f32, texel: f32, age: f32, step: f64) -> f64 {
    let life = wind_life(sway, texel);
    if !life.is_finite() {
        return f64::INFINITY;
    }
    let serves = (((life - age.abs() as f64) / step.max(1e-6)).ceil() - 1.0).max(0.0);
    serves + 1.0 + SAFETY_FRAMES
}

/// A walker's brisk pace (m/s): the least speed a map's caster margin allows for, so that a
/// viewer standing still (or a walk's first frame, whose speed is not yet known) who starts
/// walking does not leave every map at once.
const BRISK_WALK: f64 = 2.0;

/// The caster margin (m) of a map drawn now that the wind will force again after its life:
/// the eye's travel until then (at `eye_speed` metres a frame, at least a brisk walk, `step`
/// seconds a frame), one frame of headroom included, or `slack` if that is less (calm air:
/// the whole slack).
pub(super) fn wind_margin(sway: f32, texel: f32, step: f64, eye_speed: f64, slack: f64) -> f64 {
    let frames = wind_life(sway, texel) / step.max(1e-6);
    if !frames.is_finite() {
        return slack;
    }
    slack.min(eye_speed.max(BRISK_WALK * step) * (frames.floor() + 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Calm air keeps a map forever with its whole slack; a wind keeps it for its texels'
    /// worth of sway and asks casters only for the walk until then.
    #[test]
    fn a_wind_bounds_a_maps_life_and_its_casters_margin() {
        assert!(wind_holds(0.0, 0.01, 1e6));
        assert_eq!(wind_deadline(0.0, 0.01, 3.0, 1.0 / 30.0), f64::INFINITY);
        assert_eq!(wind_margin(0.0, 0.1, 1.0 / 30.0, 0.05, 12.0), 12.0);
        // Texels whose tolerance is 10 cm, under 1.5 m/s: a life of 1/15 s, two frames at
        // 30 fps.
        let texel = (0.1 / WIND_TEXELS) as f32;
        assert!(wind_holds(1.5, texel, 0.05));
        assert!(!wind_holds(1.5, texel, 0.07));
        // Drawn a frame ago it serves this frame and no more: due at the next, waiting alone,
        // drawn early beside another map due then.
        let due = wind_deadline(1.5, texel, 1.0 / 30.0, 1.0 / 30.0);
        assert_eq!(super::super::shadow_motion::early_redraw(vec![(1, due)]), None);
        assert_eq!(super::super::shadow_motion::early_redraw(vec![(1, due), (2, due)]), Some(1));
        // Just drawn it serves the next frame too: two due after it still wait.
        let fresh = wind_deadline(1.5, texel, 0.0, 1.0 / 30.0);
        assert_eq!(super::super::shadow_motion::early_redraw(vec![(1, fresh), (2, due)]), None);
        // A life of 2.5 frames: the walk of three (two whole, one of headroom) at 10 cm a
        // frame, or at a brisk walk's 8 cm if slower, or the slack if the walk is faster.
        let m = wind_margin(1.0, texel, 0.04, 0.1, 12.0);
        assert!((m - 0.3).abs() < 1e-6, "{m}");
        let still = wind_margin(1.0, texel, 0.04, 0.0, 12.0);
        assert!((still - 0.24).abs() < 1e-6, "{still}");
        assert_eq!(wind_margin(1.0, texel, 0.04, 10.0, 12.0), 12.0);
    }
}
