// Depth pass from the sun. Alpha-masked parts discard outside their texture's outline, so
// leaves cast leaf-shaped shadows. Needs frame.wgsl before it.

@group(0) @binding(0) var<storage, read> frame: Frame;
@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var base_texture: texture_2d<f32>;
@group(1) @binding(2) var base_sampler: sampler;

struct ShadowOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_shadow(v: Vertex, inst: Instance) -> ShadowOut {
    var out: ShadowOut;
    let placed = (instance_matrix(inst) * vec4<f32>(shaped_position(v, inst, material), 1.0)).xyz;
    out.clip = frame.light_view_proj * vec4<f32>(polygon_wind(v, inst, material, placed, wind_state()).xyz, 1.0);
    out.uv = v.uv;
    return out;
}

// The outline test reads level 0's nearest texel (the depth pass has no useful derivatives
// for distant, tiny leaves), wrapping or clamping its UVs as the part's sampler does. A
// filtered tap would only smooth the outline within a leaf texture's texel, far finer than
// a map's (a 7 cm leaf on 2 cm texels at the walker's feet); a forest's nearest map is bound
// by these fragments (its leaves cover each texel many times over), and the tap's filtering
// was about a quarter of their cost on lavapipe (docs/PERFORMANCE.md).
fn outside_outline(tex_uv: vec2<f32>) -> bool {
    let size = textureDimensions(base_texture, 0);
    let uv = select(clamp(tex_uv, vec2<f32>(0.0), vec2<f32>(1.0)), fract(tex_uv), material.repeat != 0u);
    let texel = min(vec2<u32>(uv * vec2<f32>(size)), size - vec2<u32>(1u));
    return textureLoad(base_texture, texel, 0).a < material.alpha_cutoff;
}

@fragment
fn fs_shadow_masked(in: ShadowOut) {
    if (outside_outline(in.uv)) { discard; }
}

// Light through the plants toward the sun (`sun_map/`): the colour target multiplies by
// what each fragment lets through, set by the pipeline's blend (a leaf's transmittance as
// the blend constant, a stem's zero), so the fragment's own colour is unused. Masked parts
// keep their outline as in the depth pass.
@fragment
fn fs_transmit(in: ShadowOut) -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}

@fragment
fn fs_transmit_masked(in: ShadowOut) -> @location(0) vec4<f32> {
    if (outside_outline(in.uv)) { discard; }
    return vec4<f32>(0.0);
}
