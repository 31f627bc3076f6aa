// Sky: a gradient from horizon to zenith with the sun's disc and glow, drawn behind
// everything as one full-screen triangle. Needs frame.wgsl before it.

@group(0) @binding(0) var<uniform> frame: Frame;

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
};

@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> SkyOut {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    var out: SkyOut;
    out.clip = vec4<f32>(xy, 0.0, 1.0);
    out.ndc = xy;
    return out;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    let far = frame.inv_view_proj * vec4<f32>(in.ndc, 1.0, 1.0);
    let dir = safe_unit(far.xyz / far.w);
    let up = max(dir.y, 0.0);
    var c = mix(frame.sky_horizon.rgb, frame.sky_zenith.rgb, pow(up, 0.6));
    // Below the horizon (seen past the terrain's edge): a darker haze.
    if (dir.y < 0.0) { c = frame.sky_horizon.rgb * mix(1.0, 0.7, min(-dir.y * 4.0, 1.0)); }
    let l = frame.to_sun.xyz;
    if (l.y > -0.05) {
        let cs = max(dot(dir, l), 0.0);
        c += frame.sun_color.rgb * (pow(cs, 600.0) * 2.0 + pow(cs, 12.0) * 0.12);
    }
    return vec4<f32>(c, 1.0);
}
