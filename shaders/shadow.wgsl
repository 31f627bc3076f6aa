// Depth pass from the sun. Alpha-masked parts discard outside their texture's outline, so
// leaves cast leaf-shaped shadows. Needs frame.wgsl before it.

@group(0) @binding(0) var<uniform> frame: Frame;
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
    out.clip = frame.light_view_proj * (instance_matrix(inst) * vec4<f32>(shaped_position(v, inst, material), 1.0));
    out.uv = v.uv;
    return out;
}

// The outline test reads level 0's nearest texel (the depth pass has no useful derivatives
// for distant, tiny leaves), wrapping or clamping its UVs as the part's sampler does. A
// filtered tap would only smooth the outline within a leaf texture's texel, far finer than
// a map's (a 7 cm leaf on 2 cm texels at the walker's feet); a forest's nearest map is bound
// by these fragments (its leaves cover each texel many times over), and the tap's filtering
// was about a quarter of their cost on lavapipe (docs/PERFORMANCE.md).
@fragment
fn fs_shadow_masked(in: ShadowOut) {
    let size = textureDimensions(base_texture, 0);
    let uv = select(clamp(in.uv, vec2<f32>(0.0), vec2<f32>(1.0)), fract(in.uv), material.repeat != 0u);
    let texel = min(vec2<u32>(uv * vec2<f32>(size)), size - vec2<u32>(1u));
    let a = textureLoad(base_texture, texel, 0).a;
    if (a < material.alpha_cutoff) { discard; }
}
