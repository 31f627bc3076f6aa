// Drawing the chosen blades (see grass_select.wgsl): near blades as tapered, curved strips,
// far ones as one line each, both lit by the model per vertex: a blade is a pixel or two
// wide, so across it only the view vector would change, and along it the strip's vertices
// sample light every fifth of its height. Needs model.wgsl, frame.wgsl, grass_common.wgsl
// before it and shadow_lookup.wgsl after the bindings.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;
@group(1) @binding(0) var<storage, read> covers: array<Cover>;
@group(1) @binding(1) var<storage, read> blades: array<Blade>;

// Interval shift, specular, Phong exponent and translucency weight of grass.
const GRASS_SHIFT: f32 = 0.35;
const GRASS_SPECULAR: f32 = 0.12;
const GRASS_SHININESS: f32 = 14.0;
const GRASS_TRANSMISSION: f32 = 0.35;

// Segments of a near blade's strip: 2·SEGMENTS + 1 vertices, the tip a point.
const SEGMENTS: u32 = 4u;

struct GrassOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec3<f32>,
};

// A blade's geometry: its cover, its curve, its width axis.
struct Geometry {
    cover: Cover,
    base: vec3<f32>,
    facing: vec3<f32>,
    side: vec3<f32>,
    height: f32,
    width: f32,
    bend: f32,
    tint: f32,
};

fn geometry(b: Blade) -> Geometry {
    let s = unpack_shape(b.shape);
    var g: Geometry;
    g.cover = covers[s.cover];
    g.base = b.base;
    let a = s.yaw * TAU;
    g.facing = vec3<f32>(cos(a), 0.0, sin(a));
    g.side = vec3<f32>(-sin(a), 0.0, cos(a));
    g.height = g.cover.height_min + (g.cover.height_max - g.cover.height_min) * s.height;
    g.width = g.cover.width * (0.7 + 0.6 * s.width);
    g.bend = g.cover.bend * (0.5 + s.bend);
    g.tint = s.tint;
    return g;
}

// Point `t` (0 base, 1 tip) of the blade's curve: a parabola leaning toward its facing.
fn curve(g: Geometry, t: f32) -> vec3<f32> {
    let up = g.height * t * (1.0 - 0.35 * g.bend * t);
    return g.base + g.facing * (g.bend * g.height * t * t) + vec3<f32>(0.0, up, 0.0);
}

// The curve's unit normal at `t`: across the tangent and the width axis.
fn curve_normal(g: Geometry, t: f32) -> vec3<f32> {
    let tangent = g.facing * (2.0 * g.bend * g.height * t) + vec3<f32>(0.0, g.height * (1.0 - 0.7 * g.bend * t), 0.0);
    return safe_unit(cross(g.side, tangent));
}

// The lit colour at point `p` (camera-relative) of the blade, `t` of the way up.
fn blade_lit(g: Geometry, p: vec3<f32>, n_in: vec3<f32>, t: f32) -> vec3<f32> {
    let to_eye = -p;
    let n = align_normal(n_in, to_eye);
    let l = frame.to_sun;
    var effects = frame.effects & ~(EFFECT_ALIGN | EFFECT_LUMINANCE);
    var shadow = 1.0;
    if ((effects & EFFECT_SHADOWS) != 0u && in_shadow_range(p)) {
        let ns = select(-n, n, dot(n, l) >= 0.0);
        let sp = frame.light_view_proj * vec4<f32>(p + ns * frame.shadow_normal_offset, 1.0);
        shadow = shadow_tap(vec3<f32>(sp.xy * vec2<f32>(0.5, -0.5) + vec2<f32>(0.5), sp.z));
    }
    let variation = 1.0 + (g.tint - 0.5) * g.cover.color_variation;
    let albedo = mix(g.cover.base_color, g.cover.tip_color, t) * variation;
    // Depth into the sward: from the cover's mean height down to the ground.
    let mean_h = 0.5 * (g.cover.height_min + g.cover.height_max);
    let depth = 1.0 - (p.y - g.base.y) / mean_h;
    let sward = sward_light(depth, g.cover.lai);
    if (frame.view != VIEW_LIT) {
        var term = mix(0.25, 1.0, shadow);
        if (frame.view == VIEW_LUMINANCE_TERM) { term = sward; }
        if (frame.view == VIEW_VISIBILITY) { term = shadow * sward; }
        return albedo * term;
    }
    var sp: ShadeParams;
    sp.effects = effects;
    sp.two_sided = 1u;
    sp.falloff = FALLOFF_LINEAR;
    sp.ambient = frame.ambient;
    if ((effects & EFFECT_SKY_SH) != 0u) { sp.ambient = sh_irradiance(n, frame.sh) * (frame.sh_scale / 3.14159265); }
    sp.shift = GRASS_SHIFT;
    sp.sun = frame.sun_color;
    sp.specular = GRASS_SPECULAR;
    sp.shininess = GRASS_SHININESS;
    sp.transmission = GRASS_TRANSMISSION;
    let c = shade(sp, albedo, n, l, to_eye, shadow, 1.0) * sward;
    let fog = 1.0 - exp(-length(p) * frame.fog_density);
    return mix(c, frame.sky_horizon, fog);
}

@vertex
fn vs_blade(@builtin(vertex_index) vi: u32, @builtin(instance_index) ii: u32) -> GrassOut {
    let g = geometry(blades[ii]);
    let seg = vi / 2u;
    let t = f32(seg) / f32(SEGMENTS);
    let c = curve(g, t);
    // Tapered to the tip; the last vertex is the tip itself.
    let half = 0.5 * g.width * pow(max(1.0 - t, 0.0), 0.7);
    let s = select(-1.0, 1.0, (vi & 1u) == 1u);
    let p = c + g.side * (s * half);
    var out: GrassOut;
    out.clip = frame.view_proj * vec4<f32>(p, 1.0);
    out.color = blade_lit(g, p, curve_normal(g, t), t);
    return out;
}

// Far blades, one line each, drawn without instancing (an instance of two vertices costs the
// rasteriser a draw of its own on CPU adapters): vertices 2i and 2i + 1 are blade i's base
// and tip.
@vertex
fn vs_line(@builtin(vertex_index) vi: u32) -> GrassOut {
    let g = geometry(blades[vi / 2u]);
    let t = f32(vi & 1u);
    let p = curve(g, t);
    var out: GrassOut;
    out.clip = frame.view_proj * vec4<f32>(p, 1.0);
    out.color = blade_lit(g, p, curve_normal(g, 0.5), t);
    return out;
}

@fragment
fn fs_grass(in: GrassOut) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color, 1.0);
}
