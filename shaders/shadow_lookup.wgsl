// Shadow-map lookup shared by the lighting passes. Needs frame.wgsl and the bindings
// `frame`, `shadow_map` and `shadow_sampler` before it.

// Fraction of the sun visible: PCF over a (2r+1)² grid of 2×2 hardware-filtered taps.
fn shadow_factor(p: vec3<f32>) -> f32 {
    if (p.x <= 0.0 || p.x >= 1.0 || p.y <= 0.0 || p.y >= 1.0 || p.z >= 1.0) { return 1.0; }
    let r = i32(frame.pcf_radius);
    let texel = frame.shadow_texel;
    var sum = 0.0;
    var count = 0.0;
    for (var y = -r; y <= r; y++) {
        for (var x = -r; x <= r; x++) {
            let o = vec2<f32>(f32(x), f32(y)) * texel;
            sum += textureSampleCompareLevel(shadow_map, shadow_sampler, p.xy + o, p.z);
            count += 1.0;
        }
    }
    return sum / count;
}


// One hardware-filtered 2×2 tap: enough for points and lines, which cover only a few pixels.
fn shadow_tap(p: vec3<f32>) -> f32 {
    if (p.x <= 0.0 || p.x >= 1.0 || p.y <= 0.0 || p.y >= 1.0 || p.z >= 1.0) { return 1.0; }
    return textureSampleCompareLevel(shadow_map, shadow_sampler, p.xy, p.z);
}
