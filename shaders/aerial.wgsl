// The physical atmosphere in the lighting passes: the sky drawn from the sky-view table and
// distant surfaces seen through the aerial-perspective volume (atmosphere.wgsl makes both);
// the fixed fog and gradient sky when `frame.atmosphere.x` is 0. Needs frame.wgsl and
// atmosphere_common.wgsl before it. frame.atmosphere: x the sky's gain (radiance per unit
// sun irradiance to the frame's units), y the tables' camera altitude (km), z the volume's
// reach (m), w Mie's g.

@group(0) @binding(12) var atm_sky_view: texture_2d_array<f32>;
@group(0) @binding(13) var atm_aerial_scatter: texture_3d<f32>;
@group(0) @binding(14) var atm_aerial_transmit: texture_3d<f32>;
@group(0) @binding(15) var atm_sampler: sampler;

// Sky radiance toward unit direction `d`, in the frame's units (twin of
// reference::sky_from_view).
fn atm_sky_radiance(d: vec3<f32>) -> vec3<f32> {
    let a = atm_view_angles(d, frame.to_sun);
    let uv = atm_sky_view_uv(frame.atmosphere.y, a.x, a.y);
    let nu = dot(d, frame.to_sun);
    let r = textureSampleLevel(atm_sky_view, atm_sampler, uv, 0, 0.0).rgb;
    let m = textureSampleLevel(atm_sky_view, atm_sampler, uv, 1, 0.0).rgb;
    let ms = textureSampleLevel(atm_sky_view, atm_sampler, uv, 2, 0.0).rgb;
    return (r * atm_rayleigh_phase(nu) + m * atm_mie_phase(frame.atmosphere.w, nu) + ms) * frame.atmosphere.x;
}

// Colour `c` of a surface at camera-relative `p` (metres) as seen through the air between:
// attenuated and lit by the air's in-scattering, or faded into the fixed fog without the
// atmosphere.
fn aerial(c: vec3<f32>, p: vec3<f32>) -> vec3<f32> {
    let dist = length(p);
    if (frame.atmosphere.x <= 0.0) {
        let fog = 1.0 - exp(-dist * frame.fog_density);
        return mix(c, frame.sky_horizon, fog);
    }
    let a = atm_view_angles(p / max(dist, 1e-6), frame.to_sun);
    let uv = atm_aerial_uv(a.x, a.y);
    let w = (clamp(dist / frame.atmosphere.z, 0.0, 1.0) * f32(ATM_AERIAL.z - 1u) + 0.5) / f32(ATM_AERIAL.z);
    let s = textureSampleLevel(atm_aerial_scatter, atm_sampler, vec3<f32>(uv, w), 0.0).rgb;
    let t = textureSampleLevel(atm_aerial_transmit, atm_sampler, vec3<f32>(uv, w), 0.0).rgb;
    return c * t + s * frame.atmosphere.x;
}
