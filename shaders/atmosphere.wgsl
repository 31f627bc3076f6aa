// The atmosphere's tables on the GPU (after Hillaire 2020's passes): the transmittance
// table (as optical depth), the sky-view table and the aerial-perspective volume, from the multiple-scattering
// density the CPU iterates (atmosphere::multiple). Needs atmosphere_common.wgsl before it.
// CPU twin: sylva_lighting::atmosphere::reference.

// Twin of atmosphere::gpu::AtmosphereUniform.
struct AtmosphereParams {
    // Scattering (Rayleigh, Mie) and extinction (Mie) at the ground, per km.
    rayleigh: vec4<f32>,
    // w: Mie phase asymmetry g.
    mie_scattering: vec4<f32>,
    // w: ground albedo.
    mie_extinction: vec4<f32>,
    // Ozone absorption at its peak; w: the camera's altitude (km).
    ozone: vec4<f32>,
    // x: the sun's cos zenith at the camera; y: the aerial volume's reach (km).
    view: vec4<f32>,
    // The sky's irradiance on the ground by sun grid index (per unit sun irradiance).
    ground_sky: array<vec4<f32>, 32>,
};

@group(0) @binding(0) var<uniform> atm: AtmosphereParams;
@group(0) @binding(1) var transmittance_lut: texture_2d<f32>;
@group(0) @binding(2) var lut_sampler: sampler;
@group(0) @binding(3) var ms_rayleigh: texture_3d<f32>;
@group(0) @binding(4) var ms_mie: texture_3d<f32>;
@group(0) @binding(10) var transmittance_out: texture_storage_2d<rgba32float, write>;
// The sky view and the aerial volume are written as packed half floats into buffers and
// copied into their textures (GL binds one layer of a layered storage image only).
@group(0) @binding(11) var<storage, read_write> sky_view_out: array<vec2<u32>>;
@group(0) @binding(12) var<storage, read_write> aerial_scatter_out: array<vec2<u32>>;
@group(0) @binding(13) var<storage, read_write> aerial_transmit_out: array<vec2<u32>>;

// An RGB texel as RGBA half floats (alpha 1), as the copy into the texture reads it.
fn atm_pack(c: vec3<f32>) -> vec2<u32> {
    return vec2<u32>(pack2x16float(c.rg), pack2x16float(vec2<f32>(c.b, 1.0)));
}

const SKY_STEPS: u32 = 64u;
const AERIAL_STEPS: u32 = 16u;
const TRANSMITTANCE_STEPS: u32 = 64u;

struct AtmMedium {
    rayleigh: vec3<f32>,
    mie: vec3<f32>,
    extinction: vec3<f32>,
};

// The medium at altitude `h` (twin of Coefficients::medium).
fn atm_medium(h: f32) -> AtmMedium {
    let hh = max(h, 0.0);
    let dr = exp(-hh / 8.0);
    let dm = exp(-hh / 1.2);
    let doz = max(1.0 - abs(hh - 25.0) / 15.0, 0.0);
    var m: AtmMedium;
    m.rayleigh = atm.rayleigh.xyz * dr;
    m.mie = atm.mie_scattering.xyz * dm;
    m.extinction = m.rayleigh + atm.mie_extinction.xyz * dm + atm.ozone.xyz * doz;
    return m;
}

// Length of the ray from altitude `h` at cos zenith `mu` inside the air (x) and 1 where it
// ends on the ground (y) (twin of atmosphere::ray_length).
fn atm_ray_length(h: f32, mu: f32) -> vec2<f32> {
    let r = ATM_BOTTOM + h;
    let disc_g = r * r * mu * mu - h * (2.0 * ATM_BOTTOM + h);
    if (mu < 0.0 && disc_g >= 0.0) {
        return vec2<f32>(max(-r * mu - sqrt(disc_g), 0.0), 1.0);
    }
    let disc_t = r * r * mu * mu + (ATM_TOP - r) * (ATM_TOP + r);
    return vec2<f32>(max(-r * mu + sqrt(max(disc_t, 0.0)), 0.0), 0.0);
}

fn atm_hits_ground(h: f32, mu: f32) -> bool {
    let r = ATM_BOTTOM + h;
    return mu < 0.0 && r * r * mu * mu - h * (2.0 * ATM_BOTTOM + h) >= 0.0;
}

// Altitude and cos zenith `t` km along the ray from (h, mu) (twin of atmosphere::advance).
fn atm_advance(h: f32, mu: f32, t: f32) -> vec2<f32> {
    let r = ATM_BOTTOM + h;
    let r_t = sqrt(max(t * t + 2.0 * r * mu * t + r * r, 0.0));
    return vec2<f32>(r_t - ATM_BOTTOM, clamp((r * mu + t) / max(r_t, 1e-6), -1.0, 1.0));
}

// Midpoint and length of step `i` of `n` over `len`, spaced quadratically (twin of
// reference::march_step).
fn atm_march_step(i: u32, n: u32, len: f32) -> vec2<f32> {
    let a = f32(i) / f32(n);
    let b = f32(i + 1u) / f32(n);
    let m = 0.5 * (a + b);
    return vec2<f32>(len * m * m, len * (b * b - a * a));
}

fn atm_unit_to_uv(x: f32, n: u32) -> f32 {
    return 0.5 / f32(n) + clamp(x, 0.0, 1.0) * (1.0 - 1.0 / f32(n));
}

// Transmittance-table coordinates of (h, mu) (twin of reference::transmittance_uv).
fn atm_transmittance_uv(h: f32, mu: f32) -> vec2<f32> {
    let r = ATM_BOTTOM + h;
    let big_h = sqrt(ATM_TOP * ATM_TOP - ATM_BOTTOM * ATM_BOTTOM);
    let rho = sqrt(max(h * (2.0 * ATM_BOTTOM + h), 0.0));
    let d = max(-r * mu + sqrt(max(r * r * mu * mu + (ATM_TOP - r) * (ATM_TOP + r), 0.0)), 0.0);
    let d_min = ATM_TOP - r;
    let d_max = rho + big_h;
    let x_mu = (d - d_min) / max(d_max - d_min, 1e-6);
    return vec2<f32>(atm_unit_to_uv(x_mu, ATM_TRANSMITTANCE.x), atm_unit_to_uv(rho / big_h, ATM_TRANSMITTANCE.y));
}

// Transmittance to the sun from (h, mu_s): zero where the planet hides it.
fn atm_sun_transmittance(h: f32, mu_s: f32) -> vec3<f32> {
    if (atm_hits_ground(h, mu_s)) { return vec3<f32>(0.0); }
    // The table holds optical depth (f32, not filterable: blended here), smooth where the
    // transmittance bends between texels.
    let size = vec2<f32>(ATM_TRANSMITTANCE);
    let x = clamp(atm_transmittance_uv(h, mu_s) * size - 0.5, vec2<f32>(0.0), size - 1.0);
    let i0 = vec2<u32>(floor(x));
    let i1 = min(i0 + 1u, ATM_TRANSMITTANCE - 1u);
    let f = x - floor(x);
    let a = mix(textureLoad(transmittance_lut, i0, 0).rgb, textureLoad(transmittance_lut, vec2<u32>(i1.x, i0.y), 0).rgb, f.x);
    let b = mix(textureLoad(transmittance_lut, vec2<u32>(i0.x, i1.y), 0).rgb, textureLoad(transmittance_lut, i1, 0).rgb, f.x);
    return exp(-mix(a, b, f.y));
}

// Azimuth from the sun of a direction at cos zenith `mu` and cos `nu` from a sun at cos
// zenith `mu_s` (twin of multiple::azimuth_from_sun).
fn atm_azimuth_from_sun(mu: f32, mu_s: f32, nu: f32) -> f32 {
    let d = sqrt(max((1.0 - mu * mu) * (1.0 - mu_s * mu_s), 0.0));
    if (d < 1e-6) { return 0.0; }
    return acos(clamp((nu - mu * mu_s) / d, -1.0, 1.0));
}

// Continuous sun grid coordinate of `mu_s` (twin of Grid::sun_coord).
fn atm_sun_coord(mu_s: f32) -> f32 {
    let e = asin(clamp(mu_s, -1.0, 1.0));
    var x = ATM_SUN_SPLIT + (1.0 - ATM_SUN_SPLIT) * sqrt(clamp(e / (0.5 * ATM_PI), 0.0, 1.0));
    if (e < 0.0) { x = ATM_SUN_SPLIT * (1.0 - sqrt(clamp(e / ATM_SUN_MIN, 0.0, 1.0))); }
    return x * f32(ATM_MS.y - 1u);
}

// The density of scattering orders two and up toward a viewer looking along cos zenith
// `mu`, azimuth `phi` from the sun, at altitude `h` under a sun at `mu_s` (twin of
// Multiple::density): the volume's azimuth blocks blended by hand, the rest by the sampler.
fn atm_ms_density(m: AtmMedium, h: f32, mu_s: f32, mu: f32, phi: f32) -> vec3<f32> {
    let ch = sqrt(clamp(h / (ATM_TOP - ATM_BOTTOM), 0.0, 1.0)) * f32(ATM_MS.x - 1u);
    let cs = atm_sun_coord(mu_s);
    let cm = atm_split_coord(h, asin(clamp(mu, -1.0, 1.0)), f32(ATM_MS.z));
    let cp = clamp(phi / ATM_PI, 0.0, 1.0) * f32(ATM_MS.w - 1u);
    let p0 = floor(cp);
    let p1 = min(p0 + 1.0, f32(ATM_MS.w - 1u));
    let size = vec3<f32>(f32(ATM_MS.z * ATM_MS.w), f32(ATM_MS.y), f32(ATM_MS.x));
    let a = (vec3<f32>(p0 * f32(ATM_MS.z) + cm, cs, ch) + 0.5) / size;
    let b = (vec3<f32>(p1 * f32(ATM_MS.z) + cm, cs, ch) + 0.5) / size;
    let f = cp - p0;
    let r = mix(textureSampleLevel(ms_rayleigh, lut_sampler, a, 0.0).rgb, textureSampleLevel(ms_rayleigh, lut_sampler, b, 0.0).rgb, f);
    let s = mix(textureSampleLevel(ms_mie, lut_sampler, a, 0.0).rgb, textureSampleLevel(ms_mie, lut_sampler, b, 0.0).rgb, f);
    return m.rayleigh * r + m.mie * s;
}

// The sky's irradiance on the ground under a sun at `mu_s` (twin of
// Multiple::ground_irradiance).
fn atm_ground_sky(mu_s: f32) -> vec3<f32> {
    let x = clamp(atm_sun_coord(mu_s), 0.0, f32(ATM_MS.y - 1u));
    let i0 = u32(floor(x));
    let i1 = min(i0 + 1u, ATM_MS.y - 1u);
    return mix(atm.ground_sky[i0].xyz, atm.ground_sky[i1].xyz, x - f32(i0));
}

struct AtmGathered {
    rayleigh: vec3<f32>,
    mie: vec3<f32>,
    multiple: vec3<f32>,
    ground: vec3<f32>,
    transmittance: vec3<f32>,
};

// A march from (h, mu) over `len` km under a sun at cos zenith `mu_s`, cos `nu` from the
// ray (twin of Tables::gather with the multiple scattering).
fn atm_gather(h: f32, mu: f32, mu_s: f32, nu: f32, len: f32, ground: bool, steps: u32) -> AtmGathered {
    var out: AtmGathered;
    out.rayleigh = vec3<f32>(0.0);
    out.mie = vec3<f32>(0.0);
    out.multiple = vec3<f32>(0.0);
    out.ground = vec3<f32>(0.0);
    let r = ATM_BOTTOM + h;
    var tau = vec3<f32>(0.0);
    for (var k = 0u; k < steps; k++) {
        let st = atm_march_step(k, steps, len);
        let at = atm_advance(h, mu, st.x);
        let m = atm_medium(at.x);
        let mu_st = clamp((r * mu_s + st.x * nu) / (ATM_BOTTOM + at.x), -1.0, 1.0);
        let sun = atm_sun_transmittance(at.x, mu_st);
        let weight = exp(-tau) * (1.0 - exp(-m.extinction * st.y)) / max(m.extinction, vec3<f32>(1e-12));
        out.rayleigh += m.rayleigh * sun * weight;
        out.mie += m.mie * sun * weight;
        out.multiple += atm_ms_density(m, at.x, mu_st, at.y, atm_azimuth_from_sun(at.y, mu_st, nu)) * weight;
        tau += m.extinction * st.y;
    }
    out.transmittance = exp(-tau);
    if (ground) {
        let mu_sg = clamp((r * mu_s + len * nu) / ATM_BOTTOM, -1.0, 1.0);
        let lit = atm_sun_transmittance(0.0, mu_sg) * max(mu_sg, 0.0) + atm_ground_sky(mu_sg);
        out.ground = out.transmittance * lit * (atm.mie_extinction.w / ATM_PI);
    }
    return out;
}

// (cos zenith, cos from the sun) of a view at elevation `e`, azimuth `az` from a sun at
// cos zenith `mu_s` (twin of reference::direction_cosines).
fn atm_direction_cosines(e: f32, az: f32, mu_s: f32) -> vec2<f32> {
    let mu = sin(e);
    let sin_s = sqrt(max(1.0 - mu_s * mu_s, 0.0));
    return vec2<f32>(mu, clamp(cos(e) * cos(az) * sin_s + mu * mu_s, -1.0, 1.0));
}

@compute @workgroup_size(8, 8)
fn cs_transmittance(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= ATM_TRANSMITTANCE.x || id.y >= ATM_TRANSMITTANCE.y) { return; }
    let big_h = sqrt(ATM_TOP * ATM_TOP - ATM_BOTTOM * ATM_BOTTOM);
    let rho = big_h * f32(id.y) / f32(ATM_TRANSMITTANCE.y - 1u);
    let r = sqrt(rho * rho + ATM_BOTTOM * ATM_BOTTOM);
    let h = rho * rho / (r + ATM_BOTTOM);
    let d_min = ATM_TOP - r;
    let d_max = rho + big_h;
    let d = d_min + f32(id.x) / f32(ATM_TRANSMITTANCE.x - 1u) * (d_max - d_min);
    var mu = 1.0;
    if (d > 0.0) { mu = clamp((big_h * big_h - rho * rho - d * d) / (2.0 * r * d), -1.0, 1.0); }
    let len = max(-r * mu + sqrt(max(r * r * mu * mu + (ATM_TOP - r) * (ATM_TOP + r), 0.0)), 0.0);
    var tau = vec3<f32>(0.0);
    for (var k = 0u; k < TRANSMITTANCE_STEPS; k++) {
        let st = atm_march_step(k, TRANSMITTANCE_STEPS, len);
        tau += atm_medium(atm_advance(h, mu, st.x).x).extinction * st.y;
    }
    textureStore(transmittance_out, id.xy, vec4<f32>(tau, 1.0));
}

@compute @workgroup_size(8, 8)
fn cs_sky_view(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= ATM_SKY_VIEW.x || id.y >= ATM_SKY_VIEW.y) { return; }
    let h = max(atm.ozone.w, 1e-4);
    let mu_s = atm.view.x;
    let e = atm_split_elevation(h, id.y, ATM_SKY_VIEW.y);
    let dc = atm_direction_cosines(e, f32(id.x) / f32(ATM_SKY_VIEW.x - 1u) * ATM_PI, mu_s);
    let ray = atm_ray_length(h, dc.x);
    let g = atm_gather(h, dc.x, mu_s, dc.y, ray.x, ray.y > 0.5, SKY_STEPS);
    let layer = ATM_SKY_VIEW.x * ATM_SKY_VIEW.y;
    let i = id.y * ATM_SKY_VIEW.x + id.x;
    sky_view_out[i] = atm_pack(g.rayleigh);
    sky_view_out[layer + i] = atm_pack(g.mie);
    sky_view_out[2u * layer + i] = atm_pack(g.multiple + g.ground);
}

@compute @workgroup_size(4, 4, 4)
fn cs_aerial(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id >= ATM_AERIAL)) { return; }
    let h = max(atm.ozone.w, 1e-4);
    let mu_s = atm.view.x;
    let s = 2.0 * f32(id.y) / f32(ATM_AERIAL.y - 1u) - 1.0;
    let e = sign(s) * s * s * 0.5 * ATM_PI;
    let dc = atm_direction_cosines(e, f32(id.x) / f32(ATM_AERIAL.x - 1u) * ATM_PI, mu_s);
    // The air up to the surface the lighting pass draws there: the planet's own ground
    // (below the scene's terrain) neither stops the ray nor shows.
    let d = f32(id.z) / f32(ATM_AERIAL.z - 1u) * atm.view.y;
    let g = atm_gather(h, dc.x, mu_s, dc.y, d, false, AERIAL_STEPS);
    let radiance = g.rayleigh * atm_rayleigh_phase(dc.y) + g.mie * atm_mie_phase(atm.mie_scattering.w, dc.y) + g.multiple;
    let i = (id.z * ATM_AERIAL.y + id.y) * ATM_AERIAL.x + id.x;
    aerial_scatter_out[i] = atm_pack(radiance);
    aerial_transmit_out[i] = atm_pack(g.transmittance);
}
