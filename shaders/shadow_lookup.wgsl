// Cascaded shadow-map lookups shared by the lighting passes. Needs frame.wgsl and the
// bindings `frame`, `shadow_map` (one layer a cascade) and `shadow_sampler` before it.

// Fraction of the sun visible at camera-relative `p` on a surface facing `n`: each point
// takes the finest map that holds it well inside, else the cascade of its view depth,
// blended across the bands between them, and faded out past the last cascade (the
// luminance term is left there). `filtered`: PCF over (2r+1)² 2×2 hardware-filtered taps
// (polygons); else one tap (points, lines and blades, which cover a few pixels).
fn sun_shadow(p: vec3<f32>, n: vec3<f32>, filtered: bool) -> f32 {
    let count = clamp(frame.cascade_count, 1u, 4u);
    let depth = dot(p, frame.cam_forward);
    let fade = cascade_depth_weight(count - 1u, depth);
    if (fade <= 0.0) { return 1.0; }
    // Normal offset toward the lit side, so both faces of a leaf look up the right depth.
    let ns = select(-n, n, dot(n, frame.to_sun) >= 0.0);
    // The cascades' shares (cascade_shares), nearest first, until nothing is left; one
    // lookup site, so SIMD lanes in different cascades share it.
    var s = 0.0;
    var rest = 1.0;
    for (var k = 0u; k < count && rest > 0.0; k++) {
        let clip = cascade_clip(k, p, ns);
        let step = cascade_share_step(rest, cascade_weight(k, count, depth, clip));
        if (step.x > 0.0) { s += step.x * cascade_term(k, clip, filtered); }
        rest = step.y;
    }
    return mix(1.0, s, fade);
}

// `sun_shadow` by view depth alone, one tap: the cascade of the point's depth, blended into
// the next across its band (the shares with every map weight 0). For LOD points, lines and
// grass blades, lit per vertex in the vertex stage, which software rasterisers run on one
// thread: trying every map there cost 12 % of the default fly's frame on lavapipe, and
// each of them covers centimetres to decimetres, more than the finer map's texels.
fn sun_shadow_by_depth(p: vec3<f32>, n: vec3<f32>) -> f32 {
    let count = clamp(frame.cascade_count, 1u, 4u);
    let depth = dot(p, frame.cam_forward);
    let fade = cascade_depth_weight(count - 1u, depth);
    if (fade <= 0.0) { return 1.0; }
    let ns = select(-n, n, dot(n, frame.to_sun) >= 0.0);
    var k = 0u;
    while (k + 1u < count && cascade_depth_weight(k, depth) <= 0.0) { k++; }
    let w = select(cascade_depth_weight(k, depth), 1.0, k + 1u >= count);
    var s = w * cascade_term(k, cascade_clip(k, p, ns), false);
    if (w < 1.0) { s += (1.0 - w) * cascade_term(k + 1u, cascade_clip(k + 1u, p, ns), false); }
    return mix(1.0, s, fade);
}

// One cascade's visibility at `sp`, the lookup's position in its clip space. A map fills
// the share `cascade_extent[k]` of its layer's width and `cascade_extent_y[k]` of its
// height, from the layer's first texel.
fn cascade_term(k: u32, sp: vec3<f32>, filtered: bool) -> f32 {
    let local = sp.xy * vec2<f32>(0.5, -0.5) + vec2<f32>(0.5);
    if (local.x <= 0.0 || local.x >= 1.0 || local.y <= 0.0 || local.y >= 1.0 || sp.z >= 1.0) { return 1.0; }
    let uv = local * vec2<f32>(frame.cascade_extent[k], frame.cascade_extent_y[k]);
    let layer = i32(k);
    if (!filtered) { return textureSampleCompareLevel(shadow_map, shadow_sampler, uv, layer, sp.z); }
    let r = i32(frame.pcf_radius);
    let texel = frame.shadow_texel;
    var sum = 0.0;
    var count = 0.0;
    for (var y = -r; y <= r; y++) {
        for (var x = -r; x <= r; x++) {
            let o = vec2<f32>(f32(x), f32(y)) * texel;
            sum += textureSampleCompareLevel(shadow_map, shadow_sampler, uv + o, layer, sp.z);
            count += 1.0;
        }
    }
    return sum / count;
}
