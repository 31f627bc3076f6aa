// Wind on plants and grass: twin of sylva_lighting::wind (same names, same order of
// operations; see there for the model). Reads the pass's `frame` uniform (wind, wind_clock).
// Needs frame.wgsl before it.

const GUST_CELL: f32 = 35.0;
const GUST_EVOLVE: f32 = 0.05;
const WIND_AIR_DENSITY: f32 = 1.2;
const WIND_CROWN_DRAG: f32 = 0.3;
const WIND_CROWN_AREA: f32 = 0.5;
const WIND_GREEN_WOOD: f32 = 9.0e9;
const WIND_FLEX: f32 = 6.0;
const WIND_PRESSURE_HEIGHT: f32 = 0.7;
const WIND_FREQUENCY_PER_SLENDERNESS: f32 = 400.0;
const WIND_FREQUENCY_MIN: f32 = 0.15;
const WIND_FREQUENCY_MAX: f32 = 2.0;
const WIND_FLUTTER_HZ: f32 = 2.6;
const WIND_TAU: f32 = 6.2831853;

struct WindState {
    toward: vec2<f32>,
    speed: f32,
    gustiness: f32,
    time: f32,
};

fn wind_state() -> WindState {
    return WindState(frame.wind.xy, frame.wind.z, frame.wind.w, frame.wind_clock.x);
}

// The wind as it was at the last frame (wind_clock.w; the frame's own time where no motion
// is wanted).
fn wind_then() -> WindState {
    return WindState(frame.wind.xy, frame.wind.z, frame.wind.w, frame.wind_clock.w);
}

// Whether this frame's vertices need their motion: a wind blows and time has passed since
// the last frame that is kept (TAA's history).
fn wind_moves() -> bool {
    return frame.wind.z > 0.0 && frame.wind_clock.w != frame.wind_clock.x;
}

// The motion in NDC of a vertex the wind has at `now` and had at `then` (camera-relative),
// both through this frame's camera: its jitter cancels.
fn wind_motion(now: vec3<f32>, then: vec3<f32>) -> vec2<f32> {
    let a = frame.view_proj * vec4<f32>(now, 1.0);
    let b = frame.view_proj * vec4<f32>(then, 1.0);
    if (!(a.w > 1e-6) || !(b.w > 1e-6)) { return vec2<f32>(0.0); }
    return a.xy / a.w - b.xy / b.w;
}

// Camera-relative (x, z) → world (x, z).
fn wind_world(rel_xz: vec2<f32>) -> vec2<f32> {
    return rel_xz + frame.wind_clock.yz;
}

fn wind_pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn wind_lattice(i: i32, j: i32) -> f32 {
    let h = wind_pcg(wind_pcg(bitcast<u32>(i)) ^ (bitcast<u32>(j) * 0x9e3779b9u));
    return f32(h >> 8u) * (2.0 / 16777216.0) - 1.0;
}

fn value_noise(p: vec2<f32>) -> f32 {
    let c = floor(p);
    let f = p - c;
    let i = i32(c.x);
    let j = i32(c.y);
    let u = f * f * (vec2<f32>(3.0) - 2.0 * f);
    let a = wind_lattice(i, j);
    let b = wind_lattice(i + 1, j);
    let c0 = wind_lattice(i, j + 1);
    let d = wind_lattice(i + 1, j + 1);
    let top = a + (b - a) * u.x;
    let bottom = c0 + (d - c0) * u.x;
    return top + (bottom - top) * u.y;
}

fn gust(w: WindState, xz: vec2<f32>) -> f32 {
    let q = (xz - w.toward * (w.speed * w.time)) / GUST_CELL;
    let e = GUST_EVOLVE * w.time;
    return 0.65 * value_noise(vec2<f32>(q.x, q.y + e)) + 0.35 * value_noise(vec2<f32>(2.03 * q.x + 17.3, 2.03 * q.y - 5.1 - e));
}

fn speed_at(w: WindState, xz: vec2<f32>) -> f32 {
    return w.speed * max(1.0 + 1.25 * w.gustiness * gust(w, xz), 0.0);
}

struct PlantSway {
    base: vec3<f32>,
    world: vec2<f32>,
    height: f32,
    stem: f32,
    crown: f32,
};

// A plant's sway parameters from its instance: base (camera-relative column 3), bounding
// sphere, uniform scale and stem factor, and its model's stem diameter at the base.
fn plant_sway(base: vec3<f32>, sphere: vec4<f32>, model_stem: f32) -> PlantSway {
    let height = max(sphere.y + 0.5 * sphere.w - base.y, 0.05);
    return PlantSway(base, wind_world(base.xz), height, model_stem, sphere.w);
}

fn plant_phase(world: vec2<f32>) -> f32 {
    return 0.37 * world.x + 0.61 * world.y + 2.0 * sin(0.23 * world.x - 0.19 * world.y);
}

fn wind_lean(p: PlantSway, s: f32) -> f32 {
    let h = max(p.height, 0.05);
    let cap = 0.2 * h * (1.0 - exp(-s / 8.0));
    let d = p.stem;
    if (!(d > 0.0)) { return cap; }
    let force = 0.5 * WIND_AIR_DENSITY * WIND_CROWN_DRAG * WIND_CROWN_AREA * p.crown * p.crown * s * s;
    let l = WIND_PRESSURE_HEIGHT * h;
    let inertia = 3.14159265 * d * d * d * d / 64.0;
    let bent = WIND_FLEX * force * l * l * l / (3.0 * WIND_GREEN_WOOD * inertia) / (WIND_PRESSURE_HEIGHT * WIND_PRESSURE_HEIGHT);
    return bent * cap / max(bent + cap, 1e-12);
}

fn wind_frequency(p: PlantSway) -> f32 {
    let h = max(p.height, 0.05);
    if (!(p.stem > 0.0)) { return WIND_FREQUENCY_MAX; }
    return clamp(WIND_FREQUENCY_PER_SLENDERNESS * p.stem / (h * h), WIND_FREQUENCY_MIN, WIND_FREQUENCY_MAX);
}

fn sway(w: WindState, p: PlantSway) -> vec2<f32> {
    let s = speed_at(w, p.world);
    let l = wind_lean(p, s);
    let f = wind_frequency(p);
    let phi = plant_phase(p.world);
    let along = l * (1.0 + 0.25 * sin(WIND_TAU * f * w.time + phi));
    let across = 0.12 * l * sin(WIND_TAU * 1.37 * f * w.time + 2.1 * phi);
    return vec2<f32>(along, across);
}

fn bend(w: WindState, q: vec3<f32>, height: f32, top: vec2<f32>) -> vec3<f32> {
    let x = clamp(q.y / max(height, 0.05), 0.0, 1.5);
    let k = x * x;
    let t = w.toward;
    let shift = vec3<f32>(t.x * top.x - t.y * top.y, 0.0, t.y * top.x + t.x * top.y) * k;
    let moved = q + shift;
    let len = length(q);
    let ml = length(moved);
    if (!(ml > 1e-9)) { return vec3<f32>(0.0); }
    return moved * (len / ml) - q;
}

fn branch(w: WindState, p: PlantSway, qa: vec3<f32>, s: f32) -> vec3<f32> {
    let r = length(qa.xz);
    let amp = min(0.015 * r * (s * s / 36.0), 0.08 * r);
    let f = min(1.8 * wind_frequency(p), 2.0);
    let phase = plant_phase(p.world) + 0.9 * qa.x + 0.6 * qa.y + 0.8 * qa.z;
    let t = w.toward;
    return vec3<f32>(0.6 * t.x, 0.8, 0.6 * t.y) * (amp * sin(WIND_TAU * f * w.time + phase));
}

fn flutter_angle(w: WindState, p: PlantSway, qa: vec3<f32>, s: f32) -> f32 {
    let psi = plant_phase(p.world) + 3.1 * qa.x + 2.3 * qa.y + 2.9 * qa.z;
    return min(0.025 * s, 0.3) * sin(WIND_TAU * WIND_FLUTTER_HZ * w.time + psi);
}

fn flutter_rotate(w: WindState, v: vec3<f32>, angle: f32) -> vec3<f32> {
    if (angle == 0.0) { return v; }
    let k = vec3<f32>(-w.toward.y, 0.0, w.toward.x);
    let s = sin(angle);
    let c = cos(angle);
    return v * c + cross(k, v) * s + k * (dot(k, v) * (1.0 - c));
}

// A vertex under the wind and its flutter angle (x: the moved vertex in xyz, w: the angle).
fn displace(w: WindState, plant: PlantSway, p: vec3<f32>, a: vec3<f32>, organ: bool) -> vec4<f32> {
    if (!(w.speed > 0.0)) { return vec4<f32>(p, 0.0); }
    let s = speed_at(w, plant.world);
    let top = sway(w, plant);
    let qa = a - plant.base;
    let moved = p + bend(w, p - plant.base, plant.height, top) + branch(w, plant, qa, s);
    if (!organ) { return vec4<f32>(moved, 0.0); }
    let angle = flutter_angle(w, plant, qa, s);
    let o = p - a;
    return vec4<f32>(moved + flutter_rotate(w, o, angle) - o, angle);
}

fn blade_lean(w: WindState, xz: vec2<f32>) -> vec2<f32> {
    if (!(w.speed > 0.0)) { return vec2<f32>(0.0); }
    let s = speed_at(w, xz);
    let ripple = 0.15 * min(w.speed / 6.0, 1.0) * sin(WIND_TAU * 1.1 * w.time + 2.1 * xz.x + 1.7 * xz.y);
    let reach = clamp(0.06 * s + ripple, 0.0, 0.9);
    return w.toward * reach;
}

// A polygon vertex under the wind: `wp` the shaped, placed vertex (camera-relative) moved
// (xyz), and its leaf's flutter angle (w). Its anchor is placed the same way; its plant's
// stem is the model's (`m.stem`) times the instance's scale and stem factor. A material
// whose stem is below 0 is no plant's (the terrain) and stays still.
fn polygon_wind(v: Vertex, inst: Instance, m: Material, wp: vec3<f32>, w: WindState) -> vec4<f32> {
    if (!(w.speed > 0.0) || m.stem < 0.0) { return vec4<f32>(wp, 0.0); }
    let anchor = (instance_matrix(inst) * vec4<f32>(shaped_anchor(v, inst, m), 1.0)).xyz;
    let stem = m.stem * length(inst.m0.xyz) * inst.m3.w;
    return displace(w, plant_sway(inst.m3.xyz, inst.sphere, stem), wp, anchor, m.organ != 0u);
}
