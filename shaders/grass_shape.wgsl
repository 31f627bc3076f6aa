// A blade's shape and light, shared by the choosing pass (which lights far blades once) and
// the drawing pass (which lights near blades per vertex). Needs model.wgsl, frame.wgsl,
// grass_common.wgsl, shadow_lookup.wgsl and the bindings `frame`, `shadow_map`,
// `shadow_sampler` and `covers` in the same module, and sward.wgsl and wind.wgsl before it.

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
    // The wind's lean (blade_lean: the tip's added horizontal reach over the height), and
    // the length of the whole reach, the blade's own bend toward its facing with it.
    wind: vec3<f32>,
    reach: f32,
};

fn geometry(b: Blade) -> Geometry {
    return geometry_at(b, wind_state());
}

// The blade's geometry in wind `w` (this frame's, or the last frame's for its motion).
fn geometry_at(b: Blade, w: WindState) -> Geometry {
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
    g.wind = vec3<f32>(0.0);
    g.reach = g.bend;
    if (w.speed > 0.0) {
        let l = blade_lean(w, wind_world(b.base.xz));
        g.wind = vec3<f32>(l.x, 0.0, l.y);
        g.reach = length(g.facing.xz * g.bend + l);
    }
    return g;
}

// Point `t` (0 base, 1 tip) of the blade's curve: a parabola leaning toward its facing.
// (The wind's lean bends the curve the same way, so the blade keeps about its length.)
fn curve(g: Geometry, t: f32) -> vec3<f32> {
    let up = g.height * t * (1.0 - 0.35 * g.reach * t);
    return g.base + g.facing * (g.bend * g.height * t * t) + g.wind * (g.height * t * t) + vec3<f32>(0.0, up, 0.0);
}

// The curve's unit normal at `t`: across the tangent and the width axis.
fn curve_normal(g: Geometry, t: f32) -> vec3<f32> {
    let tangent = g.facing * (2.0 * g.bend * g.height * t) + g.wind * (2.0 * g.height * t)
        + vec3<f32>(0.0, g.height * (1.0 - 0.7 * g.reach * t), 0.0);
    return safe_unit(cross(g.side, tangent));
}

// The sun's visibility at point `p` (camera-relative) of a blade facing `n`: one
// hardware-filtered tap of the cascade of its depth.
fn blade_shadow(p: vec3<f32>, n: vec3<f32>) -> f32 {
    if ((frame.effects & EFFECT_SHADOWS) == 0u) { return 1.0; }
    return sun_shadow_by_depth(p, n);
}

// The lit colour of the blade `t` of the way up (0 base, 1 tip), at height `y` above its
// base, seen from `to_eye`, with the aligned normal `n`, its parameters and shadow.
fn blade_color(g: Geometry, sp: ShadeParams, n: vec3<f32>, to_eye: vec3<f32>, t: f32, y: f32, shadow: f32) -> vec3<f32> {
    let variation = 1.0 + (g.tint - 0.5) * g.cover.color_variation;
    let season = mix(vec3<f32>(1.0), frame.ground_season.xyz, g.cover.season_weight);
    let albedo = mix(g.cover.base_color, g.cover.tip_color, t) * variation * season;
    // Depth into the sward: from the cover's mean height down to the ground.
    let mean_h = 0.5 * (g.cover.height_min + g.cover.height_max);
    let sward = sward_light(1.0 - y / mean_h, g.cover.lai);
    if (frame.view == VIEW_SURFACE) { return surface_code(true); }
    if (frame.view != VIEW_LIT) {
        var term = mix(0.25, 1.0, shadow);
        if (frame.view == VIEW_LUMINANCE_TERM) { term = sward; }
        if (frame.view == VIEW_VISIBILITY) { term = shadow * sward; }
        return albedo * term;
    }
    let c = shade(sp, albedo, n, frame.to_sun, to_eye, shadow, 1.0) * sward;
    return aerial(c, -to_eye);
}

// The lit colour at point `p` (camera-relative) of the blade, `t` of the way up, facing `n_in`.
fn blade_lit(g: Geometry, p: vec3<f32>, n_in: vec3<f32>, t: f32) -> vec3<f32> {
    let n = align_normal(n_in, -p);
    return blade_color(g, grass_params(n), n, -p, t, p.y - g.base.y, blade_shadow(p, n));
}
