// Per-frame and per-material data shared by the scene, shadow and sky passes.

// Twin of gpu_types::FrameUniform (a test compares every field's offset).
struct Frame {
    // Camera-relative world position → clip space of the camera.
    view_proj: mat4x4<f32>,
    // Camera-relative world position → clip space of the shadow map a shadow pass draws.
    light_view_proj: mat4x4<f32>,
    // Inverse of view_proj, for the sky's view rays.
    inv_view_proj: mat4x4<f32>,
    // Camera-relative world position → each cascade's shadow clip space.
    cascades: array<mat4x4<f32>, 4>,
    // Each cascade's far bound (view depth, metres) and normal offset of lookups (metres).
    cascade_far: vec4<f32>,
    cascade_offset: vec4<f32>,
    // Share of its layer each cascade's map fills a side (1, or less for a tight map).
    cascade_extent: vec4<f32>,
    cascade_extent_y: vec4<f32>,
    // Unit vector toward the sun, and the share of a far bound blended with the next cascade.
    to_sun: vec3<f32>,
    cascade_overlap: f32,
    // Sun colour, and one shadow-map texel in uv units.
    sun_color: vec3<f32>,
    shadow_texel: f32,
    // Constant ambient light, and the fog density (1/m).
    ambient: vec3<f32>,
    fog_density: f32,
    // Sky colour overhead, and the scale of the SH ambient (irradiance / π).
    sky_zenith: vec3<f32>,
    sh_scale: f32,
    // Sky colour at the horizon (the fog colour), and the EFFECT_* bits.
    sky_horizon: vec3<f32>,
    effects: u32,
    pcf_radius: u32,
    // VIEW_* (see DebugView).
    view: u32,
    // Shadow cascades in use (1 to 4).
    cascade_count: u32,
    _pad0: u32,
    // Camera right, and the angle of one pixel (radians).
    cam_right: vec3<f32>,
    pixel_angle: f32,
    // Camera up, and the mip bias of the plants' and ground's textures (negative with
    // TAA, whose jittered frames average what a finer mip shows).
    cam_up: vec3<f32>,
    mip_bias: f32,
    // Camera forward: a camera-relative position's view depth is its projection on it.
    cam_forward: vec3<f32>,
    _pad1: f32,
    // The sun's right and up, for quads in the shadow pass.
    light_right: vec3<f32>,
    _pad2: f32,
    light_up: vec3<f32>,
    _pad3: f32,
    // Sky radiance as order-2 SH (xyz).
    sh: array<vec4<f32>, 9>,
    // Camera-relative (x, z) → uv of the cover tint map: scale (xy), offset (zw).
    cover_map: vec4<f32>,
    // Where the terrain shows its sward (see sward.wgsl): blades drawn over it as far as x,
    // fewer to none at y; z: 1 where blades are drawn at all.
    sward_band: vec4<f32>,
    // Per cover type (index 0: none), three rows of SwardCover.
    sward: array<vec4<f32>, 48>,
    // The physical atmosphere (aerial.wgsl): x the sky's gain (0: the analytic sky and the
    // fixed fog), y the tables' camera altitude (km), z the aerial volume's reach (m), w
    // Mie's g.
    atmosphere: vec4<f32>,
    // The season's factor on the ground cover's colours (xyz, linear; 1: its own green).
    ground_season: vec4<f32>,
    // The wind (wind.wgsl): unit (x, z) it blows toward, mean speed, gustiness.
    wind: vec4<f32>,
    // Time (s), the eye's world x and z, the time of the frame TAA's history holds.
    wind_clock: vec4<f32>,
};

// Weight of cascade `k` (not the last) at view depth `depth`: 1 up to where its blend band
// begins, falling to 0 at its far bound; the last cascade's is the fade of all shadows.
// CPU twin: sylva_lighting::cascades::depth_weight.
fn cascade_depth_weight(k: u32, depth: f32) -> f32 {
    let far = frame.cascade_far[k];
    if (!(depth <= far)) { return 0.0; }
    let start = far * (1.0 - frame.cascade_overlap);
    return min((far - depth) / max(far - start, 1e-6), 1.0);
}

// Weight of a cascade's map for a lookup at `clip` in its clip space: 1 inside, falling to
// 0 over the outer `cascade_overlap` of its half-width, 0 outside.
// CPU twin: sylva_lighting::cascades::map_weight.
fn cascade_map_weight(clip: vec3<f32>) -> f32 {
    let a = abs(clip.xy);
    if (!(a.x < 1.0 && a.y < 1.0 && clip.z >= 0.0 && clip.z < 1.0)) { return 0.0; }
    return min((1.0 - max(a.x, a.y)) / max(frame.cascade_overlap, 1e-6), 1.0);
}

// One step of the cascades' shares: a cascade of weight `w` takes `rest · w` (x) of what
// the nearer ones left (`rest`), leaving `rest · (1 − w)` (y).
fn cascade_share_step(rest: f32, w: f32) -> vec2<f32> {
    return vec2<f32>(rest * w, rest * (1.0 - w));
}

// Each cascade's share from the weights `w` (nearest first): the nearest takes its weight,
// each farther one its weight of what is left.
// CPU twin: sylva_lighting::cascades::cascade_shares.
fn cascade_shares(w: vec4<f32>) -> vec4<f32> {
    let a = cascade_share_step(1.0, w.x);
    let b = cascade_share_step(a.y, w.y);
    let c = cascade_share_step(b.y, w.z);
    let d = cascade_share_step(c.y, w.w);
    return vec4<f32>(a.x, b.x, c.x, d.x);
}

// Camera-relative `p` in cascade `k`'s clip space, looked up `ns` × its normal offset away.
fn cascade_clip(k: u32, p: vec3<f32>, ns: vec3<f32>) -> vec3<f32> {
    let sp = frame.cascades[k] * vec4<f32>(p + ns * frame.cascade_offset[k], 1.0);
    return sp.xyz;
}

// Cascade `k`'s weight at view depth `depth` for a lookup at `clip` in its map (of `count`
// cascades): the larger of its depth and map weights, 1 for the last (it takes whatever
// the nearer ones leave). CPU twin: sylva_lighting::cascades::cascade_weights.
fn cascade_weight(k: u32, count: u32, depth: f32, clip: vec3<f32>) -> f32 {
    if (k + 1u >= count) { return 1.0; }
    return max(cascade_depth_weight(k, depth), cascade_map_weight(clip));
}

// What the lighting pass's fragments write: the lit colour, and what the wind moved their
// surface since the last frame, in NDC (the motion target's, with TAA; ignored without).
struct LitOut {
    @location(0) color: vec4<f32>,
    @location(1) motion: vec2<f32>,
};

fn lit_out(color: vec4<f32>, motion: vec2<f32>) -> LitOut {
    return LitOut(color, motion);
}

// What the lighting pass shows (DebugView).
const VIEW_LIT: u32 = 0u;
const VIEW_SHADOW_TERM: u32 = 1u;
const VIEW_LUMINANCE_TERM: u32 = 2u;
const VIEW_VISIBILITY: u32 = 3u;
const VIEW_CASCADES: u32 = 4u;
const VIEW_DISTANCE: u32 = 5u;
const VIEW_SURFACE: u32 = 6u;

// VIEW_SURFACE: pure green for the terrain and its ground cover, pure red for plants.
fn surface_code(ground: bool) -> vec3<f32> {
    return select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), ground);
}

// VIEW_DISTANCE: the distance of camera-relative `p` from the eye in whole metres (0 to 255)
// as the red byte of the 8-bit sRGB target (written linear, so that the target's encoding
// gives back d / 255), green and blue 0; benches read it to split pixels by distance.
fn distance_code(p: vec3<f32>) -> vec3<f32> {
    let v = clamp(round(length(p)) / 255.0, 0.0, 1.0);
    let lin = select(pow((v + 0.055) / 1.055, 2.4), v / 12.92, v <= 0.04045);
    return vec3<f32>(lin, 0.0, 0.0);
}

// Twin of gpu_types::MaterialUniform.
struct Material {
    alpha_cutoff: f32,
    two_sided: u32,
    luminance_on: u32,
    // FALLOFF_*.
    falloff: u32,
    shift: f32,
    specular: f32,
    shininess: f32,
    transmission: f32,
    // Fitted falloff (gamma, scale, offset) when falloff is FALLOFF_FITTED.
    fit: vec3<f32>,
    // 1 for the terrain (tinted by the ground cover).
    cover_tint: f32,
    // The species' crown base in model space (shaping's knee).
    knee: f32,
    // 1 for leaves and petals.
    organ: u32,
    // 1 where the texture repeats (its sampler wraps), 0 where it is clamped.
    repeat: u32,
    // The stem's diameter at the base in model units (0: none), for the wind.
    stem: f32,
};

struct Vertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // Offset from the vertex's anchor: three half floats (x, y | z, organ code).
    @location(3) offset: vec2<u32>,
};

// Per instance (twin of gpu_types::GpuInstance): model matrix columns (camera-relative
// translation; their w components hold the shape's factors: bole, crown height, crown width,
// stem), the world bounding sphere (camera-relative centre, diameter) that the luminance
// term needs, and the plant's foliage: its leaves' colour factor (xyz) and share kept (w).
struct Instance {
    @location(4) m0: vec4<f32>,
    @location(5) m1: vec4<f32>,
    @location(6) m2: vec4<f32>,
    @location(7) m3: vec4<f32>,
    @location(8) sphere: vec4<f32>,
    @location(9) foliage: vec4<f32>,
};

// Leaf ranks run 1..RANK_LEVELS (twin of sylva_plants::phenology::RANK_LEVELS).
const RANK_LEVELS: f32 = 127.0;

// Whether an organ of `code` (0: a stem; 1..127: a leaf of that rank; 129..255: a petal of
// rank code − 128) is drawn at leaf share `share`: the leaves of rank within the share, so
// every level of detail keeps the same ones. Twin of sylva_plants::phenology::organ_kept.
fn organ_kept(code: u32, share: f32) -> bool {
    let rank = select(code, code - 128u, code > 128u);
    return code == 0u || f32(rank) <= share * RANK_LEVELS;
}

// The factor on an organ's colour: the plant's leaf tint on leaves, none on stems and petals.
fn organ_tint(code: u32, foliage: vec4<f32>) -> vec3<f32> {
    return select(vec3<f32>(1.0), foliage.xyz, code > 0u && code < 128u);
}

// A vertex's organ code (the high half of its offset's second word).
fn vertex_code(v: Vertex) -> u32 {
    return u32(unpack2x16float(v.offset.y).y);
}

// The model matrix of four columns whose w components carry the shape.
fn columns_matrix(m0: vec4<f32>, m1: vec4<f32>, m2: vec4<f32>, m3: vec4<f32>) -> mat4x4<f32> {
    return mat4x4<f32>(vec4<f32>(m0.xyz, 0.0), vec4<f32>(m1.xyz, 0.0), vec4<f32>(m2.xyz, 0.0), vec4<f32>(m3.xyz, 1.0));
}

fn instance_matrix(i: Instance) -> mat4x4<f32> {
    return columns_matrix(i.m0, i.m1, i.m2, i.m3);
}

fn instance_shape(i: Instance) -> vec4<f32> {
    return vec4<f32>(i.m0.w, i.m1.w, i.m2.w, i.m3.w);
}

fn vertex_offset(v: Vertex) -> vec3<f32> {
    let xy = unpack2x16float(v.offset.x);
    return vec3<f32>(xy, unpack2x16float(v.offset.y).x);
}

// A leaf's scale under a shape: the crown's volume scale (width² · height)^⅓.
fn organ_scale(s: vec4<f32>) -> f32 {
    return pow(s.z * s.z * s.y, 1.0 / 3.0);
}

// Shapes a model-space vertex (twin of sylva_population::Shape::warp): its anchor
// `p - offset` is stretched by the bole's factor below the crown base `knee` and by the
// crown's above it, and widened by the crown's width; the offset is scaled by the part's own
// factor (organs: organ_scale; stems: the stem's). The model's own proportions pass p as is.
fn shape_warp(p: vec3<f32>, offset: vec3<f32>, knee: f32, s: vec4<f32>, organ: bool) -> vec3<f32> {
    if (all(s == vec4<f32>(1.0))) { return p; }
    let a = p - offset;
    let y = select(knee * s.x + (a.y - knee) * s.y, a.y * s.x, a.y < knee);
    let k = select(s.w, organ_scale(s), organ);
    return vec3<f32>(a.x * s.z, y, a.z * s.z) + offset * k;
}

// A vertex of a material's part under an instance's shape, in model space. A leaf the plant
// has not (or no longer) kept collapses onto its anchor: no area, no fragments, no shadow.
fn shaped_position(v: Vertex, inst: Instance, m: Material) -> vec3<f32> {
    if (!organ_kept(vertex_code(v), inst.foliage.w)) { return shaped_anchor(v, inst, m); }
    return shape_warp(v.position, vertex_offset(v), m.knee, instance_shape(inst), m.organ != 0u);
}

// A vertex's anchor under the instance's shape, in model space.
fn shaped_anchor(v: Vertex, inst: Instance, m: Material) -> vec3<f32> {
    return shape_warp(v.position - vertex_offset(v), vec3<f32>(0.0), m.knee, instance_shape(inst), m.organ != 0u);
}

// A model normal in world space, unnormalised. For m = T·R·S the inverse transpose is
// m·S⁻²; a uniform S needs none of that (and skips it, so those frames stay bit for bit).
fn normal_to_world(m: mat4x4<f32>, n: vec3<f32>) -> vec3<f32> {
    let s2 = vec3<f32>(dot(m[0].xyz, m[0].xyz), dot(m[1].xyz, m[1].xyz), dot(m[2].xyz, m[2].xyz));
    let uniform_scale = all(abs(s2 - vec3<f32>(s2.x)) <= vec3<f32>(1e-5 * s2.x));
    return (m * vec4<f32>(select(n / s2, n, uniform_scale), 0.0)).xyz;
}

// The model's parameters for a material under this frame's light (reads the pass's `frame`
// uniform, which every pass including this module declares). With EFFECT_SKY_SH the ambient
// is the sky's SH irradiance for the aligned normal `n` (crown tops facing the sky get more
// than undersides); materials without a crown (the ground) drop the luminance term. Twin of
// sylva_lighting::model::shade_params.
fn shade_params(m: Material, effects: u32, n: vec3<f32>) -> ShadeParams {
    var p: ShadeParams;
    p.effects = effects;
    p.two_sided = m.two_sided;
    p.falloff = m.falloff;
    p.ambient = frame.ambient;
    p.shift = m.shift;
    p.sun = frame.sun_color;
    p.specular = m.specular;
    p.shininess = m.shininess;
    p.transmission = m.transmission;
    p.fit = vec4<f32>(m.fit, 0.0);
    if ((effects & EFFECT_SKY_SH) != 0u) {
        p.ambient = sh_irradiance(n, frame.sh) * (frame.sh_scale / 3.14159265);
    }
    if (m.luminance_on == 0u) { p.effects = p.effects & ~EFFECT_LUMINANCE; }
    return p;
}

// The colour of the shadow cascades shading camera-relative `p` (VIEW_CASCADES): red, green,
// blue, yellow from the nearest, blended as the cascades are; white past the last.
fn cascade_tint(p: vec3<f32>) -> vec3<f32> {
    var colors = array<vec3<f32>, 4>(
        vec3<f32>(1.0, 0.35, 0.35), vec3<f32>(0.35, 1.0, 0.35), vec3<f32>(0.4, 0.5, 1.0),
        vec3<f32>(1.0, 0.95, 0.3));
    let count = clamp(frame.cascade_count, 1u, 4u);
    let depth = dot(p, frame.cam_forward);
    var c = vec3<f32>(0.0);
    var rest = 1.0;
    for (var k = 0u; k < count && rest > 0.0; k++) {
        let step = cascade_share_step(rest, cascade_weight(k, count, depth, cascade_clip(k, p, vec3<f32>(0.0))));
        c += colors[k] * step.x;
        rest = step.y;
    }
    return mix(vec3<f32>(1.0), c, cascade_depth_weight(count - 1u, depth));
}

// What a debug view (VIEW_*, not VIEW_LIT) multiplies the texture colour by: the shadow
// term S (with a little ambient), the luminance term after falloff Lum', or the sun
// visibility Vis = S + (1 − S)·Lum'. Reads the pass's `frame` uniform.
fn debug_view_term(m: Material, shadow: f32, lum: f32) -> f32 {
    let l = falloff_select(m.falloff, lum, m.fit);
    var term = mix(0.25, 1.0, shadow);
    if (frame.view == VIEW_LUMINANCE_TERM) { term = select(1.0, l, m.luminance_on != 0u); }
    if (frame.view == VIEW_VISIBILITY) { term = select(shadow, sun_visibility(shadow, l), m.luminance_on != 0u); }
    return term;
}
