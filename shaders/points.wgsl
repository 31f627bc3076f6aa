// Points and lines of the level of detail, drawn as camera-facing quads (WebGPU has no point
// size or line width; shadow points as single triangles) and lit with the same model as polygons. Needs model.wgsl and
// frame.wgsl before it. A draw covers a bucket of instances with one vertex count; each
// instance stops at its own prefix length (vertices past it collapse outside the clip volume)
// and starts at its own first point (0, or a chunk's run in a leaf set's chunked copy).

// Twin of gpu_types::GpuPoint.
struct LodPoint {
    position: vec3<f32>,
    size: f32,
    normal: vec3<f32>,
    color: u32,
};

// Twin of gpu_types::GpuLine.
struct LodLine {
    a: vec3<f32>,
    width: f32,
    b: vec3<f32>,
    color: u32,
};

// Twin of gpu_types::GpuLodInstance.
struct LodInstance {
    @location(3) m0: vec4<f32>,
    @location(4) m1: vec4<f32>,
    @location(5) m2: vec4<f32>,
    @location(6) m3: vec4<f32>,
    @location(7) sphere: vec4<f32>,
    // Points or lines drawn: a prefix of the set.
    @location(8) prefix: u32,
    // 1 for two-sided organ points.
    @location(9) two_sided: u32,
    // Point size factor √(total / drawn).
    @location(10) point_scale: f32,
    // First point read: 0, or a chunk's run in the set's chunked copy.
    @location(11) first: u32,
    // The plant's leaves: colour factor (xyz), share kept (w).
    @location(12) foliage: vec4<f32>,
};

// A point's organ code: its colour's alpha is 255 − the code (255: always drawn).
fn point_code(p: LodPoint) -> u32 {
    return 255u - (p.color >> 24u);
}

@group(0) @binding(0) var<storage, read> frame: Frame;
@group(0) @binding(1) var shadow_map: texture_depth_2d_array;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;
@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var<storage, read> points: array<LodPoint>;
@group(1) @binding(2) var<storage, read> lines: array<LodLine>;

// What a point's (line corner's) vertex hands its fragments, packed into four slots: the
// software rasteriser keeps every slot's plane equations for each primitive binned in a
// pass, so a forest's million points cost memory and setup by the slot (packing seven slots
// into four took a tenth off the 10 M forest's frame and 100 MB off its peak). Lighting
// looks from the point's centre: across a splat of a few pixels only the view vector would
// change.
struct LodOut {
    @builtin(position) clip: vec4<f32>,
    // The point's (line corner's) centre, camera-relative: its shadow is looked up and its
    // lighting seen from there, once for the splat; w: the luminance term.
    @location(0) center_lum: vec4<f32>,
    // Normal; w: the corner's x across the splat (−1..1).
    @location(1) normal_cx: vec4<f32>,
    // Colour (lit, with VERTEX_SHADED); w: the corner's y.
    @location(2) color_cy: vec4<f32>,
    // What the wind moved the point's (line's) centre since the last frame (NDC).
    @location(3) motion: vec2<f32>,
};

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

// Vertices a quad costs: 4 with an index buffer making its two triangles (0, 1, 2),
// (0, 2, 3), so each corner is shaded once; 6 for unindexed triangles (each corner shared
// by both is shaded twice). Set per pipeline.
override QUAD_VERTICES: u32 = 4u;

const CORNERS4 = array<vec2<f32>, 4>(
    vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
);
const CORNERS6 = array<vec2<f32>, 6>(
    vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
    vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
);

// Shade each point (and each line corner) once in the vertex stage, at its centre, with one
// shadow tap, instead of every fragment of its quad: a quad covers a few pixels, and across
// it only the view vector would change. Set per pipeline.
override VERTEX_SHADED: bool = false;

// A point as one triangle (3 vertices, 1 primitive) about the unit disc (the shadow pass
// scales it to the square's area).
const CORNERS3 = array<vec2<f32>, 3>(
    vec2<f32>(0.0, 2.0), vec2<f32>(-1.7320508, -1.0), vec2<f32>(1.7320508, -1.0),
);

fn quad_corner(vi: u32) -> vec2<f32> {
    if (QUAD_VERTICES == 3u) { return CORNERS3[vi % 3u]; }
    if (QUAD_VERTICES == 6u) { return CORNERS6[vi % 6u]; }
    return CORNERS4[vi % 4u];
}

fn culled() -> LodOut {
    var out: LodOut;
    out.clip = vec4<f32>(0.0, 0.0, 2.0, 1.0);
    return out;
}

fn finish(world: vec3<f32>, center: vec3<f32>, n: vec3<f32>, color: vec3<f32>, inst: LodInstance, corner: vec2<f32>, motion: vec2<f32>) -> LodOut {
    let l = frame.to_sun;
    var out: LodOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    var lum = 0.0;
    if (material.luminance_on != 0u) {
        lum = mix(1.0, luminance(center, inst.sphere.xyz, inst.sphere.w, l), inst.foliage.w);
    }
    var lit = color;
    if (VERTEX_SHADED) {
        lit = lod_lit(center, n, color, lum);
    }
    out.center_lum = vec4<f32>(center, lum);
    out.normal_cx = vec4<f32>(n, corner.x);
    out.color_cy = vec4<f32>(lit, corner.y);
    out.motion = motion;
    return out;
}

// The lit colour of a point (line corner) at `center` (camera-relative): its shadow looked up
// and its lighting seen from there, once for the splat.
fn lod_lit(center: vec3<f32>, n: vec3<f32>, color: vec3<f32>, lum: f32) -> vec3<f32> {
    let effects = frame.effects & ~EFFECT_ALIGN;
    var shadow = 1.0;
    if ((effects & EFFECT_SHADOWS) != 0u) { shadow = sun_shadow_by_depth(center, n); }
    if (frame.view != VIEW_LIT) {
        var c = color * debug_view_term(material, shadow, lum);
        if (frame.view == VIEW_CASCADES) { c = c * cascade_tint(center); }
        if (frame.view == VIEW_DISTANCE) { c = distance_code(center); }
        if (frame.view == VIEW_SURFACE) { c = surface_code(false); }
        return c;
    }
    let p = shade_params(material, effects, n);
    let c = shade(p, color, n, frame.to_sun, -center, shadow, lum);
    return aerial(c, center);
}

// A point stands for `size`² of leaf; seen from direction `d` (unit) a leaf facing `n` covers
// |n·d| of its area, so a point's disc in the view is drawn with that share of it: drawn
// whole, edge-on leaves cover as much as face-on ones and far crowns come out too dense.
// (In the shadow map a point is a square in its leaf's plane, which projects the same way.)
// Without a normal (stem points on a zero-length axis), the mean over directions, ½.
fn facing_area(n: vec3<f32>, d: vec3<f32>) -> f32 {
    if (dot(n, n) == 0.0) { return 0.5; }
    return max(abs(dot(n, d)), 0.05);
}

// A disc of diameter D covers π/4 D²: drawn with this factor on the area, it covers the area.
const FOUR_OVER_PI: f32 = 1.2732395;

// Quad side in world units: the point's own size, never under one pixel.
fn quad_size(size: f32, dist: f32) -> f32 {
    return max(size, dist * frame.pixel_angle * 1.2);
}

// A point's size factor under a shape: organs by the crown's volume scale, stems by the stem's.
fn part_scale(shape: vec4<f32>, organ: bool) -> f32 {
    if (all(shape == vec4<f32>(1.0))) { return 1.0; }
    return select(shape.w, organ_scale(shape), organ);
}

// A view point's centre, normal (aligned toward the viewer), linear colour and half its
// quad's side: the same for every vertex of its triangle.
struct PointFacts {
    center: vec3<f32>,
    n: vec3<f32>,
    color: vec3<f32>,
    half_size: f32,
    motion: vec2<f32>,
};

fn point_facts(k: u32, inst: LodInstance) -> PointFacts {
    let p = points[inst.first + k];
    let m = columns_matrix(inst.m0, inst.m1, inst.m2, inst.m3);
    let shape = vec4<f32>(inst.m0.w, inst.m1.w, inst.m2.w, inst.m3.w);
    let placed = (m * vec4<f32>(shape_warp(p.position, vec3<f32>(0.0), material.knee, shape, inst.two_sided != 0u), 1.0)).xyz;
    let moved = lod_wind(inst, placed, inst.two_sided != 0u, wind_state());
    let center = moved.xyz;
    let motion = lod_motion(inst, placed, center, inst.two_sided != 0u);
    let leaf_n = flutter_rotate(wind_state(), safe_unit(normal_to_world(m, p.normal)), moved.w);
    var n = leaf_n;
    let to_eye = -center;
    // Points have no facing: the vertex test aligns two-sided organs toward the viewer.
    if (inst.two_sided != 0u && (frame.effects & EFFECT_ALIGN) != 0u) { n = align_normal(n, to_eye); }
    let scale = length(inst.m0.xyz) * part_scale(shape, inst.two_sided != 0u);
    // The disc shows the area its leaf shows the viewer (see `facing_area`).
    let facing = facing_area(leaf_n, safe_unit(to_eye)) * FOUR_OVER_PI;
    let s = quad_size(p.size * scale * inst.point_scale * sqrt(facing), length(center)) * 0.5;
    let tint = organ_tint(point_code(p), inst.foliage);
    return PointFacts(center, n, srgb_to_linear(unpack4x8unorm(p.color).rgb) * tint, s, motion);
}

// A point or a line's end `p` (camera-relative) of a plant under the wind, anchored at
// itself: moved (xyz) and its leaf's flutter angle (w). Far cells' merged points (a stem
// below 0: no single plant) stay still.
fn lod_wind(inst: LodInstance, p: vec3<f32>, organ: bool, w: WindState) -> vec4<f32> {
    if (!(w.speed > 0.0) || material.stem < 0.0) { return vec4<f32>(p, 0.0); }
    let stem = material.stem * length(inst.m0.xyz) * inst.m3.w;
    return displace(w, plant_sway(inst.m3.xyz, inst.sphere, stem), p, p, organ);
}

// What the wind moved point or line end `p` (placed, before the wind) since the last frame.
fn lod_motion(inst: LodInstance, p: vec3<f32>, now: vec3<f32>, organ: bool) -> vec2<f32> {
    if (!wind_moves()) { return vec2<f32>(0.0); }
    return wind_motion(now, lod_wind(inst, p, organ, wind_then()).xyz);
}

// Whether point `k` of the instance's set lies on a leaf the plant keeps.
fn point_kept(k: u32, inst: LodInstance) -> bool {
    return organ_kept(point_code(points[inst.first + k]), inst.foliage.w);
}

@vertex
fn vs_points(@builtin(vertex_index) vi: u32, inst: LodInstance) -> LodOut {
    let k = vi / QUAD_VERTICES;
    if (k >= inst.prefix || !point_kept(k, inst)) { return culled(); }
    let f = point_facts(k, inst);
    let c = quad_corner(vi);
    let world = f.center + (frame.cam_right * c.x + frame.cam_up * c.y) * f.half_size;
    return finish(world, f.center, f.n, f.color, inst, c, f.motion);
}

// A point whose disc would take the least size (`quad_size`: 1.2 pixels) as one pixel: a
// point-list primitive, one vertex instead of the triangle's three (the software
// rasteriser's vertex stage runs on one thread, and a walker's forest frame draws most of
// its points at that size). The renderer chooses it for instances whose every point is at
// the least size (passes/points/batch.rs).
@vertex
fn vs_points_pixel(@builtin(vertex_index) vi: u32, inst: LodInstance) -> LodOut {
    if (vi >= inst.prefix || !point_kept(vi, inst)) { return culled(); }
    let f = point_facts(vi, inst);
    return finish(f.center, f.center, f.n, f.color, inst, vec2<f32>(0.0), f.motion);
}

@vertex
fn vs_lines(@builtin(vertex_index) vi: u32, inst: LodInstance) -> LodOut {
    let k = vi / QUAD_VERTICES;
    if (k >= inst.prefix) { return culled(); }
    let ln = lines[k];
    let m = columns_matrix(inst.m0, inst.m1, inst.m2, inst.m3);
    let shape = vec4<f32>(inst.m0.w, inst.m1.w, inst.m2.w, inst.m3.w);
    let pa = (m * vec4<f32>(shape_warp(ln.a, vec3<f32>(0.0), material.knee, shape, false), 1.0)).xyz;
    let pb = (m * vec4<f32>(shape_warp(ln.b, vec3<f32>(0.0), material.knee, shape, false), 1.0)).xyz;
    let a = lod_wind(inst, pa, false, wind_state()).xyz;
    let b = lod_wind(inst, pb, false, wind_state()).xyz;
    let c = quad_corner(vi);
    let t = c.y * 0.5 + 0.5;
    let p = mix(a, b, t);
    let axis = safe_unit(b - a);
    let to_eye = safe_unit(-p);
    var side = safe_unit(cross(axis, to_eye));
    if (dot(side, side) == 0.0) { side = frame.cam_right; }
    let w = quad_size(ln.width * length(inst.m0.xyz) * shape.w, length(p)) * 0.5;
    let world = p + side * (c.x * w);
    // A tube seen from the side: its normal points at the viewer, bent by the side offset.
    let n = safe_unit(to_eye - axis * dot(to_eye, axis) + side * (c.x * 0.7));
    let motion = lod_motion(inst, mix(pa, pb, t), p, false);
    return finish(world, p, n, srgb_to_linear(unpack4x8unorm(ln.color).rgb), inst, vec2<f32>(0.0, c.y), motion);
}

@fragment
fn fs_lod(in: LodOut) -> LitOut {
    // Round points: leaves are not square.
    let corner = vec2<f32>(in.normal_cx.w, in.color_cy.w);
    if (dot(corner, corner) > 1.0) { discard; }
    if (VERTEX_SHADED) { return lit_out(vec4<f32>(in.color_cy.xyz, 1.0), in.motion); }
    return lit_out(vec4<f32>(lod_lit(in.center_lum.xyz, in.normal_cx.xyz, in.color_cy.xyz, in.center_lum.w), 1.0), in.motion);
}

// Shadow pass: the same quads facing the sun.
struct LodShadowOut {
    @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_points_shadow(@builtin(vertex_index) vi: u32, inst: LodInstance) -> LodShadowOut {
    var out: LodShadowOut;
    let k = vi / QUAD_VERTICES;
    if (k >= inst.prefix || !point_kept(k, inst)) { out.clip = vec4<f32>(0.0, 0.0, 2.0, 1.0); return out; }
    let p = points[inst.first + k];
    let m = columns_matrix(inst.m0, inst.m1, inst.m2, inst.m3);
    let shape = vec4<f32>(inst.m0.w, inst.m1.w, inst.m2.w, inst.m3.w);
    let moved = lod_wind(inst, (m * vec4<f32>(shape_warp(p.position, vec3<f32>(0.0), material.knee, shape, inst.two_sided != 0u), 1.0)).xyz, inst.two_sided != 0u, wind_state());
    let center = moved.xyz;
    // The point's leaf area in its leaf's plane: it shows the sun the area the leaf shows
    // (edge-on leaves almost none) and has the leaf's depth across it, so that it does not
    // shadow the rest of its own leaf as a sun-facing one would. Drawn as one triangle of the
    // square's area (3 vertices and 1 primitive instead of 4 and 2: a forest's shadow pass
    // is bound by the points' vertices and setup, and a map's texels cannot tell the shape
    // of a leaf point), with no discarding fragment stage. Without a normal: facing the sun,
    // half size.
    let n = flutter_rotate(wind_state(), safe_unit(normal_to_world(m, p.normal)), moved.w);
    var a = frame.light_right;
    var b = frame.light_up;
    var side = p.size * length(inst.m0.xyz) * part_scale(shape, inst.two_sided != 0u) * inst.point_scale * 0.5;
    if (dot(n, n) == 0.0) {
        side = side * sqrt(0.5);
    } else {
        let helper = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(n.x) > 0.7);
        a = safe_unit(cross(n, helper));
        b = cross(n, a);
    }
    let c = quad_corner(vi) * select(1.0, 0.8774, QUAD_VERTICES == 3u);
    let world = center + (a * c.x + b * c.y) * side;
    out.clip = frame.light_view_proj * vec4<f32>(world, 1.0);
    return out;
}

@vertex
fn vs_lines_shadow(@builtin(vertex_index) vi: u32, inst: LodInstance) -> LodShadowOut {
    var out: LodShadowOut;
    let k = vi / QUAD_VERTICES;
    if (k >= inst.prefix) { out.clip = vec4<f32>(0.0, 0.0, 2.0, 1.0); return out; }
    let ln = lines[k];
    let m = columns_matrix(inst.m0, inst.m1, inst.m2, inst.m3);
    let shape = vec4<f32>(inst.m0.w, inst.m1.w, inst.m2.w, inst.m3.w);
    let a = lod_wind(inst, (m * vec4<f32>(shape_warp(ln.a, vec3<f32>(0.0), material.knee, shape, false), 1.0)).xyz, false, wind_state()).xyz;
    let b = lod_wind(inst, (m * vec4<f32>(shape_warp(ln.b, vec3<f32>(0.0), material.knee, shape, false), 1.0)).xyz, false, wind_state()).xyz;
    let c = quad_corner(vi);
    let p = mix(a, b, c.y * 0.5 + 0.5);
    var side = safe_unit(cross(b - a, frame.to_sun));
    if (dot(side, side) == 0.0) { side = frame.light_right; }
    let world = p + side * (c.x * ln.width * length(inst.m0.xyz) * shape.w * 0.5);
    out.clip = frame.light_view_proj * vec4<f32>(world, 1.0);
    return out;
}
