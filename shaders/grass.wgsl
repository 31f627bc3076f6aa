// Drawing the chosen blades (see grass_select.wgsl): near blades as tapered, curved strips lit
// per vertex (a blade is a pixel or two wide, so across it only the view vector would change;
// along it the strip's vertices sample light every quarter of its height), far ones as one
// line each, lit by the choosing pass. With coverage on, both carry the share of each pixel
// they cover as alpha, blended back to front over the lit frame. With model.wgsl, frame.wgsl, grass_common.wgsl,
// grass_shape.wgsl and shadow_lookup.wgsl.

@group(0) @binding(0) var<storage, read> frame: Frame;
@group(0) @binding(1) var shadow_map: texture_depth_2d_array;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;
@group(1) @binding(0) var<storage, read> covers: array<Cover>;
@group(1) @binding(1) var<storage, read> blades: array<Blade>;
@group(1) @binding(2) var<storage, read> lines: array<LineBlade>;
@group(1) @binding(3) var<uniform> gf: GroundFrame;

// Segments of a near blade's strip: 2·(SEGMENTS + 1) vertices, the tip a pair of them.
const SEGMENTS: u32 = 4u;
// Alpha of a coverage line at the tip (1 at the base): a line stands for the blades whose
// base widths fill its pixel, and their taper (1 − t)^0.7 averages 0.59 over the height,
// as a linear ramp from 1 to 0.18 does.
const LINE_TIP_ALPHA: f32 = 0.18;

struct GrassOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec3<f32>,
    // Strips: (offset across in pixels, true half width in pixels, 1); lines: (0, −1, alpha).
    @location(1) cover: vec3<f32>,
    // What the wind moved the vertex since the last frame (NDC).
    @location(2) motion: vec2<f32>,
};

// What the wind moved point `t` of blade `b` (at `now`) since the last frame.
fn blade_motion(b: Blade, t: f32, now: vec3<f32>) -> vec2<f32> {
    if (!wind_moves()) { return vec2<f32>(0.0); }
    return wind_motion(now, curve(geometry_at(b, wind_then()), t));
}

@vertex
fn vs_blade(@builtin(vertex_index) vi: u32, @builtin(instance_index) ii: u32) -> GrassOut {
    let g = geometry(blades[ii]);
    let seg = vi / 2u;
    let t = f32(seg) / f32(SEGMENTS);
    let c = curve(g, t);
    // Tapered to the tip.
    let half = 0.5 * g.width * pow(max(1.0 - t, 0.0), 0.7);
    let s = select(-1.0, 1.0, (vi & 1u) == 1u);
    var out: GrassOut;
    out.cover = vec3<f32>(0.0, 0.0, 1.0);
    var drawn = half;
    if (gf.coverage != 0u) {
        // The strip's true half width in pixels across the view ray; drawn at least a pixel
        // each side, the fragment keeps the share of its pixel the true strip covers.
        let d = max(length(c), 1e-3);
        let across = length(g.side - c * (dot(g.side, c) / (d * d)));
        let px = d * frame.pixel_angle;
        let true_px = half * across / px;
        let drawn_px = max(true_px, 1.0);
        drawn = drawn_px * px / max(across, 1e-3);
        out.cover = vec3<f32>(s * drawn_px, true_px, 1.0);
    }
    let p = c + g.side * (s * drawn);
    out.clip = frame.view_proj * vec4<f32>(p, 1.0);
    out.color = blade_lit(g, p, curve_normal(g, t), t);
    out.motion = blade_motion(blades[ii], t, c);
    return out;
}

// Far blades, one line each, lit by the choosing pass and drawn without instancing (an
// instance of two vertices costs the rasteriser a draw of its own on CPU adapters): vertices
// 2i and 2i + 1 are line i's base and tip.
@vertex
fn vs_line(@builtin(vertex_index) vi: u32) -> GrassOut {
    let b = lines[vi / 2u];
    let g = geometry(Blade(b.base, b.shape));
    let top = (vi & 1u) == 1u;
    let p = curve(g, select(0.0, 1.0, top));
    var out: GrassOut;
    out.clip = frame.view_proj * vec4<f32>(p, 1.0);
    out.motion = blade_motion(Blade(b.base, b.shape), select(0.0, 1.0, top), p);
    let rg = unpack2x16float(b.color.x);
    let bt = unpack2x16float(b.color.y);
    let tg = unpack2x16float(b.color.z);
    out.color = select(vec3<f32>(rg, bt.x), vec3<f32>(bt.y, tg), top);
    var alpha = 1.0;
    if (gf.coverage != 0u) { alpha = select(1.0, LINE_TIP_ALPHA, top); }
    out.cover = vec3<f32>(0.0, -1.0, alpha);
    return out;
}

// The share of a pixel `x` pixels across from a strip's middle that a strip `half` pixels
// half-wide covers (a box filter of its cross-section), times the line alpha.
fn coverage(c: vec3<f32>) -> f32 {
    if (c.y < 0.0) { return c.z; }
    return clamp(min(c.x + 0.5, c.y) - max(c.x - 0.5, -c.y), 0.0, 1.0) * c.z;
}

@fragment
fn fs_grass(in: GrassOut) -> LitOut {
    if (gf.coverage == 0u) { return lit_out(vec4<f32>(in.color, 1.0), in.motion); }
    return lit_out(vec4<f32>(in.color, coverage(in.cover)), in.motion);
}
