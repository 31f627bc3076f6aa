// Per-frame and per-material data shared by the scene, shadow and sky passes.

struct Frame {
    // Camera-relative world position → clip space of the camera.
    view_proj: mat4x4<f32>,
    // Camera-relative world position → clip space of the sun's shadow map.
    light_view_proj: mat4x4<f32>,
    // Inverse of view_proj, for the sky's view rays.
    inv_view_proj: mat4x4<f32>,
    // xyz: unit vector toward the sun; w: normal offset for shadow lookups (metres).
    to_sun: vec4<f32>,
    // rgb: sun colour; w: one shadow-map texel in uv units.
    sun_color: vec4<f32>,
    // rgb: ambient light; w: fog density (1/m).
    ambient: vec4<f32>,
    sky_zenith: vec4<f32>,
    sky_horizon: vec4<f32>,
    effects: u32,
    pcf_radius: u32,
    // 0 lit, 1 shadow term, 2 luminance term, 3 sun visibility (see DebugView).
    view: u32,
    _pad: u32,
    // Camera right and up (xyz); w of cam_right: angle of one pixel (radians).
    cam_right: vec4<f32>,
    cam_up: vec4<f32>,
    // The sun's right and up, for quads in the shadow pass.
    light_right: vec4<f32>,
    light_up: vec4<f32>,
    // Sky radiance as order-2 SH (xyz); sh_scale.x scales the SH ambient (irradiance / π).
    sh: array<vec4<f32>, 9>,
    sh_scale: vec4<f32>,
};

struct Material {
    alpha_cutoff: f32,
    two_sided: u32,
    luminance_on: u32,
    falloff: u32,
    shift: f32,
    specular: f32,
    shininess: f32,
    transmission: f32,
    // Fitted falloff (gamma, scale, offset, _) when falloff is 3.
    fit: vec4<f32>,
};

struct Vertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
};

// Per instance: model matrix (camera-relative translation) and the world bounding sphere
// (camera-relative centre, diameter) that the luminance term needs.
struct Instance {
    @location(3) m0: vec4<f32>,
    @location(4) m1: vec4<f32>,
    @location(5) m2: vec4<f32>,
    @location(6) m3: vec4<f32>,
    @location(7) sphere: vec4<f32>,
};

fn instance_matrix(i: Instance) -> mat4x4<f32> {
    return mat4x4<f32>(i.m0, i.m1, i.m2, i.m3);
}

// The model's parameters for a material under this frame's light (reads the pass's `frame`
// uniform, which every pass including this module declares). With EFFECT_SKY_SH the ambient
// is the sky's SH irradiance for the aligned normal `n` (crown tops facing the sky get more
// than undersides); materials without a crown (the ground) drop the luminance term.
fn shade_params(m: Material, effects: u32, n: vec3<f32>) -> ShadeParams {
    var p: ShadeParams;
    p.effects = effects;
    p.two_sided = m.two_sided;
    p.falloff = m.falloff;
    p.ambient = frame.ambient.rgb;
    p.shift = m.shift;
    p.sun = frame.sun_color.rgb;
    p.specular = m.specular;
    p.shininess = m.shininess;
    p.transmission = m.transmission;
    p.fit = m.fit;
    if ((frame.effects & EFFECT_SKY_SH) != 0u) {
        p.ambient = sh_irradiance(n, frame.sh) * (frame.sh_scale.x / 3.14159265);
    }
    if (m.luminance_on == 0u) { p.effects = p.effects & ~EFFECT_LUMINANCE; }
    return p;
}
