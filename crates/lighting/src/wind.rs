//! Wind on plants and grass: CPU reference of `shaders/wind.wgsl` (the same names, the same
//! order of operations), checked against it on the GPU in `tests/model_twins/wind_twin.rs`.
//!
//! One field drives everything: the mean wind with gusts, a value noise that travels with the
//! mean wind over the landscape (so a gust is seen crossing the meadow and then the crowns)
//! and slowly changes as it goes. A plant reads the speed at its base and
//! - leans by height (Sousa's main bending, GPU Gems 3 ch. 16: the offset grows with the
//!   square of the height share and the vertex is pulled back to its distance from the
//!   base), as far as a cantilever stem of its diameter bends under the crown's drag, and
//!   sways about that lean at its natural frequency (∝ stem diameter / height²);
//! - its branches sway by their distance from the stem (the anchor's radius stands for the
//!   branch level: the farther out, the thinner and more mobile), each anchor's phase its own;
//! - its leaves flutter about their anchors, rotating across the wind.
//!
//! Every term is a smooth function of the anchor's place in the plant and of time, so points
//! and lines of a plant (anchored at themselves) move with its polygons, and no frame starts
//! from rest: at t = 0 the plants lean under the wind and the gusts are under way.

use glam::{Vec2, Vec3};
use sylva_population::Wind;

/// Metres across one cell of the gust noise (a gust is a few of them).
pub const GUST_CELL: f32 = 35.0;
/// Cells a second by which the gust pattern changes as it travels.
pub const GUST_EVOLVE: f32 = 0.05;
/// Air density (kg/m³).
const AIR_DENSITY: f32 = 1.2;
/// Drag coefficient of a crown's silhouette (streamlined leaves, Vogel's 0.2–0.4).
const CROWN_DRAG: f32 = 0.3;
/// Share of the crown's diameter² that takes the wind (a porous disc).
const CROWN_AREA: f32 = 0.5;
/// Young's modulus of green wood (Pa).
const GREEN_WOOD: f32 = 9.0e9;
/// A solid cantilever of the stem's diameter bends far less than a tree: its stem tapers,
/// its root plate rotates and its branches give. This factor on the cantilever's deflection
/// is set by eye (a 12 m birch's top moves some 0.4 m at 6 m/s, a thick oak's a few cm).
const FLEX: f32 = 6.0;
/// Height share of the crown's centre of pressure.
const PRESSURE_HEIGHT: f32 = 0.7;
/// Natural frequency of a stem (Hz) = this × diameter (m) / height² (m²): 0.4 Hz for a
/// 12 m, 15 cm birch (Moore & Maguire 2004 find f ∝ DBH / H²).
const FREQUENCY_PER_SLENDERNESS: f32 = 400.0;
/// Natural frequencies taken (Hz).
const FREQUENCY_RANGE: (f32, f32) = (0.15, 2.0);
/// Leaf flutter (Hz).
const FLUTTER_HZ: f32 = 2.6;
const TAU: f32 = std::f32::consts::TAU;

/// The frame's wind as the shaders read it (`Frame.wind`, `Frame.wind_clock`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindState {
    /// Unit (x, z) the wind blows toward.
    pub toward: Vec2,
    /// Mean speed (m/s).
    pub speed: f32,
    /// Gustiness (0..1).
    pub gustiness: f32,
    /// Seconds since the walk began.
    pub time: f32,
}

impl WindState {
    /// A wind at a time.
    pub fn new(wind: Wind, time: f32) -> Self {
        let [x, z] = wind.toward();
        WindState { toward: Vec2::new(x, z), speed: wind.speed, gustiness: wind.gustiness, time }
    }

    /// The frame uniform's rows: (toward x, toward z, speed, gustiness) and (time, eye x,
    /// eye z, the last frame's time: here the same, no motion; the renderer sets it under
    /// TAA).
    pub fn rows(&self, eye: Vec3) -> [[f32; 4]; 2] {
        [[self.toward.x, self.toward.y, self.speed, self.gustiness], [self.time, eye.x, eye.z, self.time]]
    }
}

/// Twin of `pcg` in `grass_common.wgsl`.
fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

/// A lattice value in −1..1.
fn lattice(i: i32, j: i32) -> f32 {
    let h = pcg(pcg(i as u32) ^ (j as u32).wrapping_mul(0x9e3779b9));
    (h >> 8) as f32 * (2.0 / 16777216.0) - 1.0
}

/// Smooth value noise in −1..1 (bilinear over the lattice with a smoothstep).
pub fn value_noise(p: Vec2) -> f32 {
    let c = p.floor();
    let f = p - c;
    let (i, j) = (c.x as i32, c.y as i32);
    let u = f * f * (Vec2::splat(3.0) - 2.0 * f);
    let a = lattice(i, j);
    let b = lattice(i.wrapping_add(1), j);
    let c0 = lattice(i, j.wrapping_add(1));
    let d = lattice(i.wrapping_add(1), j.wrapping_add(1));
    let top = a + (b - a) * u.x;
    let bottom = c0 + (d - c0) * u.x;
    top + (bottom - top) * u.y
}

/// The gust field at world (x, z) and the state's time, about −1..1: two octaves of value
/// noise travelling with the mean wind.
pub fn gust(w: &WindState, xz: Vec2) -> f32 {
    let q = (xz - w.toward * (w.speed * w.time)) / GUST_CELL;
    let e = GUST_EVOLVE * w.time;
    0.65 * value_noise(Vec2::new(q.x, q.y + e)) + 0.35 * value_noise(Vec2::new(2.03 * q.x + 17.3, 2.03 * q.y - 5.1 - e))
}

/// The wind speed at world (x, z): the mean raised or lowered by the gusts, never below 0.
pub fn speed_at(w: &WindState, xz: Vec2) -> f32 {
    w.speed * (1.0 + 1.25 * w.gustiness * gust(w, xz)).max(0.0)
}

/// What a plant's sway depends on, from its instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantSway {
    /// Its base (camera-relative).
    pub base: Vec3,
    /// World (x, z) of its base.
    pub world: Vec2,
    /// Height (m).
    pub height: f32,
    /// Stem diameter at the base (m; 0: a herb without a stem to speak of).
    pub stem: f32,
    /// Crown diameter (m).
    pub crown: f32,
}

/// The plant's phase (radians): a smooth function of where it stands, so neighbours differ.
pub fn plant_phase(world: Vec2) -> f32 {
    0.37 * world.x + 0.61 * world.y + 2.0 * (0.23 * world.x - 0.19 * world.y).sin()
}

/// The top's lean (m) under wind speed `s`: a cantilever of the stem's diameter loaded by
/// the crown's drag at its centre of pressure, times [`FLEX`], saturating smoothly toward a
/// fifth of the height (which a storm reaches).
pub fn lean(p: &PlantSway, s: f32) -> f32 {
    let h = p.height.max(0.05);
    let cap = 0.2 * h * (1.0 - (-s / 8.0).exp());
    let d = p.stem;
    if d.is_nan() || d <= 0.0 {
        return cap;
    }
    let force = 0.5 * AIR_DENSITY * CROWN_DRAG * CROWN_AREA * p.crown * p.crown * s * s;
    let l = PRESSURE_HEIGHT * h;
    let inertia = std::f32::consts::PI * d * d * d * d / 64.0;
    let bent = FLEX * force * l * l * l / (3.0 * GREEN_WOOD * inertia) / (PRESSURE_HEIGHT * PRESSURE_HEIGHT);
    bent * cap / (bent + cap).max(1e-12)
}

/// The stem's natural frequency (Hz).
pub fn frequency(p: &PlantSway) -> f32 {
    let h = p.height.max(0.05);
    if p.stem.is_nan() || p.stem <= 0.0 {
        return FREQUENCY_RANGE.1;
    }
    (FREQUENCY_PER_SLENDERNESS * p.stem / (h * h)).clamp(FREQUENCY_RANGE.0, FREQUENCY_RANGE.1)
}

/// The plant's top offset along and across the wind (m) at the state's time.
pub fn sway(w: &WindState, p: &PlantSway) -> Vec2 {
    let s = speed_at(w, p.world);
    let l = lean(p, s);
    let f = frequency(p);
    let phi = plant_phase(p.world);
    let along = l * (1.0 + 0.25 * (TAU * f * w.time + phi).sin());
    let across = 0.12 * l * (TAU * 1.37 * f * w.time + 2.1 * phi).sin();
    Vec2::new(along, across)
}

/// The main bend of a point `q` relative to the base (m) under a top offset `top` along and
/// across the wind: the offset times the square of the height share, the point then pulled
/// back to its distance from the base.
pub fn bend(w: &WindState, q: Vec3, height: f32, top: Vec2) -> Vec3 {
    let x = (q.y / height.max(0.05)).clamp(0.0, 1.5);
    let k = x * x;
    let t = w.toward;
    let shift = Vec3::new(t.x * top.x - t.y * top.y, 0.0, t.y * top.x + t.x * top.y) * k;
    let moved = q + shift;
    let len = q.length();
    let ml = moved.length();
    if ml.is_nan() || ml <= 1e-9 {
        return Vec3::ZERO;
    }
    moved * (len / ml) - q
}

/// A branch's sway at anchor `qa` (relative to the base): more the farther out from the
/// stem, its phase the anchor's own.
pub fn branch(w: &WindState, p: &PlantSway, qa: Vec3, s: f32) -> Vec3 {
    let r = Vec2::new(qa.x, qa.z).length();
    let amp = (0.015 * r * (s * s / 36.0)).min(0.08 * r);
    let f = (1.8 * frequency(p)).min(2.0);
    let phase = plant_phase(p.world) + 0.9 * qa.x + 0.6 * qa.y + 0.8 * qa.z;
    let t = w.toward;
    Vec3::new(0.6 * t.x, 0.8, 0.6 * t.y) * (amp * (TAU * f * w.time + phase).sin())
}

/// A leaf's flutter angle (radians) at anchor `qa` under speed `s`.
pub fn flutter_angle(w: &WindState, p: &PlantSway, qa: Vec3, s: f32) -> f32 {
    let psi = plant_phase(p.world) + 3.1 * qa.x + 2.3 * qa.y + 2.9 * qa.z;
    (0.025 * s).min(0.3) * (TAU * FLUTTER_HZ * w.time + psi).sin()
}

/// `v` rotated by `angle` about the horizontal axis across the wind (Rodrigues).
pub fn flutter_rotate(w: &WindState, v: Vec3, angle: f32) -> Vec3 {
    // Exactly `v` where nothing flutters (a calm frame is the frame without wind).
    if angle == 0.0 {
        return v;
    }
    let k = Vec3::new(-w.toward.y, 0.0, w.toward.x);
    let (s, c) = angle.sin_cos();
    v * c + k.cross(v) * s + k * (k.dot(v) * (1.0 - c))
}

/// A plant's vertex under the wind: `p` the vertex and `a` its anchor (camera-relative; a
/// point or a line's end is its own anchor), `organ` whether it flutters (leaves and
/// petals). Returns the moved vertex and the flutter angle (its normal turns with it).
pub fn displace(w: &WindState, plant: &PlantSway, p: Vec3, a: Vec3, organ: bool) -> (Vec3, f32) {
    if w.speed.is_nan() || w.speed <= 0.0 {
        return (p, 0.0);
    }
    let s = speed_at(w, plant.world);
    let top = sway(w, plant);
    let qa = a - plant.base;
    let moved = p + bend(w, p - plant.base, plant.height, top) + branch(w, plant, qa, s);
    if !organ {
        return (moved, 0.0);
    }
    let angle = flutter_angle(w, plant, qa, s);
    let o = p - a;
    (moved + flutter_rotate(w, o, angle) - o, angle)
}

/// How fast (m/s) the wind moves a slender tree's crown at most (a 12 m birch of 15 cm stem
/// whose branches reach 2.7 m out, [`crown_speed`]): the bound of a map whose casters are
/// not known yet (0 in calm air).
pub fn sway_speed(wind: &Wind) -> f32 {
    let birch = PlantSway { base: Vec3::ZERO, world: Vec2::ZERO, height: 12.0, stem: 0.15, crown: 5.4 };
    crown_speed(wind, &birch, 2.7)
}

/// How fast (m/s) the wind moves the crown of plant `p` at most, whose anchors lie up to
/// `reach` (m) from its stem: its top's sway about its lean in the strongest gust (along and
/// across the wind), the change of that lean as a gust rises over the time the wind takes
/// to cross a gust cell, and a branch's sway at `reach`. Leaves' flutter about their
/// anchors is left out: it turns each leaf within its place in the crown, a phase of its
/// own, changing the dapple inside a crown's shadow rather than moving the shadow (a cached
/// map holds the flutter of the moment it was drawn). 0 in calm air.
pub fn crown_speed(wind: &Wind, p: &PlantSway, reach: f32) -> f32 {
    if wind.is_calm() {
        return 0.0;
    }
    let (u, g) = (wind.speed, 0.9 * 1.25 * wind.gustiness);
    let (high, low) = (u * (1.0 + g), u * (1.0 - g).max(0.0));
    let f = frequency(p);
    let sway = lean(p, high) * (0.25 + 0.12 * 1.37) * TAU * f;
    let gusts = 1.25 * (lean(p, high) - lean(p, low)) * u / GUST_CELL;
    let branches = (0.015 * reach * (high * high / 36.0)).min(0.08 * reach) * TAU * (1.8 * f).min(2.0);
    sway + gusts + branches
}

/// The farthest (m) the wind moves any part of plant `p`, whose anchors lie up to `reach`
/// (m) from its stem, from where it stands in calm air: its top's lean in the strongest
/// gust, swaying a quarter beyond it along the wind and 0.12 of it across, and an outer
/// branch's sway. What culling allows for.
pub fn displacement(wind: &Wind, p: &PlantSway, reach: f32) -> f32 {
    if wind.is_calm() {
        return 0.0;
    }
    let high = wind.speed * (1.0 + 0.9 * 1.25 * wind.gustiness);
    lean(p, high) * 1.25f32.hypot(0.12) + (0.015 * reach * (high * high / 36.0)).min(0.08 * reach)
}

/// A blade's lean under the wind at its base's world (x, z): (x, z) of the tip's added
/// reach over the blade's height, toward the wind, with a ripple of its own.
pub fn blade_lean(w: &WindState, xz: Vec2) -> Vec2 {
    if w.speed.is_nan() || w.speed <= 0.0 {
        return Vec2::ZERO;
    }
    let s = speed_at(w, xz);
    let ripple = 0.15 * (w.speed / 6.0).min(1.0) * (TAU * 1.1 * w.time + 2.1 * xz.x + 1.7 * xz.y).sin();
    let reach = (0.06 * s + ripple).clamp(0.0, 0.9);
    w.toward * reach
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(speed: f32, time: f32) -> WindState {
        WindState::new(Wind::new(speed, 240.0).unwrap(), time)
    }

    fn tree(height: f32, stem: f32) -> PlantSway {
        PlantSway { base: Vec3::ZERO, world: Vec2::new(3.0, -7.0), height, stem, crown: 0.45 * height }
    }

    #[test]
    fn a_thick_stem_sways_less_than_a_slender_one_of_the_same_height() {
        let (oak, birch) = (tree(12.0, 0.6), tree(12.0, 0.15));
        let top = Vec3::new(0.0, 12.0, 0.0);
        let mut most = [0.0f32; 2];
        for i in 0..300 {
            let w = state(6.0, i as f32 / 30.0);
            for (k, t) in [oak, birch].iter().enumerate() {
                let (moved, _) = displace(&w, t, top, top, false);
                most[k] = most[k].max((moved - top).length());
            }
        }
        assert!(most[0] < 0.25 * most[1], "oak {} m, birch {} m", most[0], most[1]);
        assert!((0.1..2.0).contains(&most[1]), "birch {} m", most[1]);
    }

    #[test]
    fn calm_moves_nothing_and_a_wind_moves_from_the_first_frame() {
        let t = tree(10.0, 0.2);
        let p = Vec3::new(1.0, 8.0, 0.5);
        assert_eq!(displace(&state(0.0, 3.0), &t, p, p, true).0, p);
        let (moved, _) = displace(&state(6.0, 0.0), &t, p, p, true);
        assert!((moved - p).length() > 0.01, "{moved} {p}");
        // The lean is downwind: toward 60° (east-north-east).
        let toward = state(6.0, 0.0).toward;
        assert!(Vec2::new(moved.x - p.x, moved.z - p.z).dot(toward) > 0.0);
    }

    #[test]
    fn the_bend_keeps_the_distance_from_the_base_and_the_base_fixed() {
        let w = state(10.0, 1.3);
        for q in [Vec3::new(0.3, 9.0, -0.2), Vec3::new(2.0, 4.0, 1.0), Vec3::ZERO] {
            let moved = q + bend(&w, q, 10.0, Vec2::new(1.5, 0.3));
            assert!((moved.length() - q.length()).abs() < 1e-4, "{q} → {moved}");
        }
        assert_eq!(bend(&w, Vec3::new(0.5, 0.0, 0.0), 10.0, Vec2::new(1.5, 0.3)), Vec3::ZERO);
    }

    #[test]
    fn gusts_vary_the_speed_across_the_landscape_and_travel_downwind() {
        let w = state(6.0, 0.0);
        let speeds: Vec<f32> = (0..200).map(|i| speed_at(&w, Vec2::new(i as f32 * 7.0, 0.0))).collect();
        let (lo, hi) = speeds.iter().fold((f32::MAX, 0.0f32), |(a, b), &s| (a.min(s), b.max(s)));
        assert!(lo < 4.5 && hi > 7.5, "{lo}..{hi}");
        // What is at x now is found 6 m/s · 5 s downwind five seconds later (changed a
        // little on the way), not at x.
        let later = state(6.0, 5.0);
        let (mut travelled, mut stayed) = (0.0f32, 0.0f32);
        for i in 0..100 {
            let x = Vec2::new(i as f32 * 11.0, 30.0);
            travelled += (gust(&w, x) - gust(&later, x + later.toward * 30.0)).abs();
            stayed += (gust(&w, x) - gust(&later, x)).abs();
        }
        assert!(travelled < 0.5 * stayed, "travelled {travelled}, stayed {stayed}");
    }

    #[test]
    fn leaves_flutter_about_their_anchors() {
        let w = state(8.0, 0.7);
        let t = tree(10.0, 0.2);
        let a = Vec3::new(2.0, 7.0, 0.0);
        let p = a + Vec3::new(0.05, 0.01, 0.03);
        let (moved_leaf, angle) = displace(&w, &t, p, a, true);
        let (moved_anchor, _) = displace(&w, &t, a, a, true);
        assert!(angle.abs() > 0.0);
        assert!(((moved_leaf - moved_anchor).length() - (p - a).length()).abs() < 0.01);
    }

    #[test]
    fn the_crown_speed_grows_with_the_wind_and_bounds_the_crowns_motion() {
        assert_eq!(sway_speed(&Wind::CALM), 0.0);
        let (breeze, gale) = (sway_speed(&Wind::new(3.0, 0.0).unwrap()), sway_speed(&Wind::new(15.0, 0.0).unwrap()));
        assert!(0.05 < breeze && breeze < gale && gale < 5.0, "{breeze} {gale}");
        // The top's and an outer branch's measured speed stay under it, for a slender birch
        // and a thick broadleaf whose branches reach 7 m out.
        let w = Wind::new(6.0, 240.0).unwrap();
        let birch = PlantSway { base: Vec3::ZERO, world: Vec2::new(40.0, 9.0), height: 12.0, stem: 0.15, crown: 5.4 };
        let oak = PlantSway { base: Vec3::ZERO, world: Vec2::new(-13.0, 50.0), height: 13.0, stem: 0.55, crown: 14.0 };
        let dt = 1.0 / 120.0;
        for (plant, reach) in [(birch, 2.7), (oak, 7.0)] {
            let bound = crown_speed(&w, &plant, reach);
            let mut measured = 0.0f32;
            for anchor in [Vec3::new(0.0, plant.height, 0.0), Vec3::new(reach * 0.6, 0.7 * plant.height, reach * 0.8)] {
                let mut fastest = 0.0f32;
                for i in 0..3600 {
                    let at = |t: f32| displace(&WindState::new(w, t), &plant, anchor, anchor, false).0;
                    fastest = fastest.max((at((i + 1) as f32 * dt) - at(i as f32 * dt)).length() / dt);
                }
                assert!(fastest < bound, "{fastest} m/s at {anchor} against {bound}");
                measured = measured.max(fastest);
            }
            // A bound, not a guess far above: the peaks of the sway, the gusts and the
            // branches rarely meet.
            assert!(measured > 0.3 * bound, "{measured} m/s: the bound {bound} is loose");
        }
    }

    /// No part of a tree, whatever its stem, moves farther than culling allows; a thick
    /// stem allows for less.
    #[test]
    fn culling_allows_for_the_farthest_a_plant_moves() {
        let w = Wind::new(10.0, 240.0).unwrap();
        let tree = |stem| PlantSway { base: Vec3::ZERO, world: Vec2::new(5.0, -3.0), height: 12.0, stem, crown: 6.0 };
        assert_eq!(displacement(&Wind::CALM, &tree(0.1), 3.0), 0.0);
        assert!(displacement(&w, &tree(0.6), 3.0) < 0.5 * displacement(&w, &tree(0.1), 3.0));
        for stem in [0.0, 0.05, 0.15, 0.6] {
            let p = tree(stem);
            let bound = displacement(&w, &p, 3.0);
            for i in 0..600 {
                let state = WindState::new(w, i as f32 * 0.05);
                for q in [Vec3::new(0.0, 12.0, 0.0), Vec3::new(3.0, 9.0, 0.0), Vec3::new(-2.0, 11.0, 2.0)] {
                    let (moved, _) = displace(&state, &p, q, q, false);
                    assert!((moved - q).length() <= bound, "{} m against {bound} (stem {stem})", (moved - q).length());
                }
            }
        }
    }

    #[test]
    fn blades_lean_downwind_more_in_a_stronger_wind() {
        let xz = Vec2::new(4.0, 2.0);
        let (weak, strong) = (blade_lean(&state(2.0, 0.5), xz), blade_lean(&state(9.0, 0.5), xz));
        assert!(strong.length() > weak.length());
        assert!(strong.dot(state(9.0, 0.5).toward) > 0.0);
        assert_eq!(blade_lean(&state(0.0, 0.5), xz), Vec2::ZERO);
    }
}
