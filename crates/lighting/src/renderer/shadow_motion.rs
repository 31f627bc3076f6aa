//! How the eye and each cascade's slice moved over the last frames, and what follows from
//! it for the cached shadow maps: where a new map goes ahead of its slice ([`lead`]) and
//! which reused map, if any, is drawn early so that no frame has more due than it can draw
//! ([`early_redraw`]).

use glam::{DVec3, Vec3};

/// Frames of headroom the schedule keeps before a map's predicted deadline: the walk may
/// speed up or turn faster than the last frames showed.
pub(super) const SAFETY_FRAMES: f64 = 1.0;

/// Seconds a frame assumed before a second frame shows the clock's rate (a fly's default
/// 30 frames a second).
const DEFAULT_TIME_STEP: f64 = 1.0 / 30.0;

/// Share of a new map's slack it is placed ahead of its slice (and the casters' eye ahead of
/// the eye) along their motion of the last frames: a walker crosses the map twice as far
/// before it is drawn again, with room left for a turn the motion did not foretell.
pub(super) const LEAD: f64 = 0.7;

/// How the eye and each cascade's slice moved in the last frames (world metres a frame).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct SliceMotion {
    /// Last frame's eye and slice centre.
    eye: DVec3,
    center: DVec3,
    /// Their velocities, smoothed over a few frames.
    pub(super) eye_velocity: DVec3,
    pub(super) center_velocity: DVec3,
    /// How far the slice centre moved last frame (unsmoothed: a walk that starts or speeds
    /// up shows at once).
    pub(super) center_step: f64,
    /// Last frame's heading of the view (radians about the vertical, as
    /// `Quat::from_rotation_y` turns) and its rate, smoothed.
    yaw: f64,
    pub(super) yaw_velocity: f64,
    /// Last frame's wind time and the seconds between frames, smoothed (the wind's clock:
    /// 0 while it stands still).
    time: f32,
    pub(super) time_step: f64,
    seen: bool,
}

impl SliceMotion {
    /// Takes this frame's eye, slice centre, view direction and wind time (seconds).
    pub(super) fn update(&mut self, eye: DVec3, center: DVec3, forward: Vec3, time: f32) {
        let yaw = (forward.x as f64).atan2(forward.z as f64);
        if self.seen {
            self.eye_velocity = 0.5 * self.eye_velocity + 0.5 * (eye - self.eye);
            self.center_velocity = 0.5 * self.center_velocity + 0.5 * (center - self.center);
            self.center_step = center.distance(self.center);
            let turned =
                (yaw - self.yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            self.yaw_velocity = 0.5 * self.yaw_velocity + 0.5 * turned;
            self.time_step = 0.5 * self.time_step + 0.5 * (time - self.time).abs() as f64;
        } else {
            self.time_step = DEFAULT_TIME_STEP;
        }
        (self.eye, self.center, self.yaw, self.time, self.seen) = (eye, center, yaw, time, true);
    }
}

/// Where to put something `slack` may separate from a point moving at `velocity` (a
/// frame): ahead by `LEAD` of the slack, or by the motion of `LEAD_FRAMES` frames if less.
pub(super) fn lead(velocity: DVec3, slack: f64) -> DVec3 {
    /// A slow walker needs no lead beyond where it will be within this many frames.
    const LEAD_FRAMES: f64 = 30.0;
    let speed = velocity.length();
    if speed <= 1e-9 || slack <= 0.0 {
        return DVec3::ZERO;
    }
    velocity / speed * (LEAD * slack).min(speed * LEAD_FRAMES)
}

/// The frame's early redraw: given each reused map's frames left before it must be drawn
/// (`(cascade, frames)`), the one to draw now, if waiting a frame would leave some `i` of
/// them due within `i` frames (one redraw a frame cannot serve them all in time).
pub(super) fn early_redraw(mut left: Vec<(usize, f64)>) -> Option<usize> {
    left.sort_by(|a, b| a.1.total_cmp(&b.1));
    let tight = left.iter().enumerate().any(|(i, &(_, f))| f - SAFETY_FRAMES < (i + 1) as f64);
    if tight { left.first().map(|&(k, _)| k) } else { None }
}

#[cfg(test)]
mod tests {
    use super::{LEAD, SliceMotion, early_redraw, lead};
    use glam::DVec3;

    /// A new map goes ahead along the motion: by `LEAD` of its slack when moving fast, by 30
    /// frames of motion when slow, not at all when still; the motion is smoothed over frames.
    #[test]
    fn maps_lead_along_the_smoothed_motion() {
        assert_eq!(lead(DVec3::ZERO, 10.0), DVec3::ZERO);
        assert!((lead(DVec3::new(3.0, 0.0, 0.0), 10.0) - DVec3::new(LEAD * 10.0, 0.0, 0.0)).length() < 1e-9);
        assert!((lead(DVec3::new(0.0, 0.0, -0.01), 10.0) - DVec3::new(0.0, 0.0, -0.3)).length() < 1e-9);
        let mut m = SliceMotion::default();
        m.update(DVec3::ZERO, DVec3::new(5.0, 0.0, 0.0), glam::Vec3::Z, 0.0);
        assert_eq!(m.center_velocity, DVec3::ZERO, "one frame shows no motion");
        assert!((m.time_step - 1.0 / 30.0).abs() < 1e-12, "a fly's rate until the clock shows one");
        m.update(DVec3::new(0.0, 0.0, 2.0), DVec3::new(5.0, 0.0, 4.0), glam::Vec3::new(-0.1, 0.0, -1.0), 0.1);
        assert!((m.eye_velocity - DVec3::new(0.0, 0.0, 1.0)).length() < 1e-9);
        assert!((m.center_velocity - DVec3::new(0.0, 0.0, 2.0)).length() < 1e-9);
        assert!((m.time_step - (0.5 / 30.0 + 0.05)).abs() < 1e-7, "{}", m.time_step);
        // Turned from +z to nearly −z through −x: the shorter way, half of it in the rate.
        let turned = (-0.1f64).atan2(-1.0);
        assert!((m.yaw_velocity - 0.5 * turned).abs() < 1e-9, "{}", m.yaw_velocity);
    }

    /// Maps far from their deadlines wait; one near its deadline is drawn; several due
    /// close together are drawn early, soonest first, so that one a frame serves them all.
    #[test]
    fn early_redraws_wait_until_one_a_frame_would_no_longer_do() {
        assert_eq!(early_redraw(vec![]), None);
        assert_eq!(early_redraw(vec![(0, 10.0), (1, 12.0), (3, 40.0)]), None);
        // Due within the safety frame.
        assert_eq!(early_redraw(vec![(2, 30.0), (1, 1.5)]), Some(1));
        // Three maps due within three frames (with a frame of safety): the soonest now.
        assert_eq!(early_redraw(vec![(0, 3.5), (3, 3.2), (1, 3.9)]), Some(3));
        // Spread out as one a frame can serve: wait.
        assert_eq!(early_redraw(vec![(0, 2.5), (3, 3.5), (1, 4.5)]), None);
    }
}
