// The physical atmosphere's geometry, phase functions and table coordinates, shared by its
// compute passes (atmosphere.wgsl) and the lighting passes' lookups (aerial.wgsl). Lengths
// in km. CPU twins: sylva_lighting::atmosphere (mod.rs, reference.rs, multiple.rs).

const ATM_BOTTOM: f32 = 6360.0;
const ATM_TOP: f32 = 6460.0;
const ATM_PI: f32 = 3.14159265;
// Each half of a split elevation grid keeps this far (radians) off the horizon itself.
const ATM_HORIZON_EPS: f32 = 1e-5;
// Table sizes (twins of atmosphere::size and multiple::Grid::TABLE).
const ATM_TRANSMITTANCE: vec2<u32> = vec2<u32>(256u, 64u);
const ATM_SKY_VIEW: vec3<u32> = vec3<u32>(96u, 128u, 3u);
const ATM_AERIAL: vec3<u32> = vec3<u32>(32u, 32u, 32u);
// Multiple-scattering grid: altitudes, sun elevations, view elevations, azimuths.
const ATM_MS: vec4<u32> = vec4<u32>(16u, 32u, 32u, 12u);
const ATM_SUN_MIN: f32 = -0.20943951;
const ATM_SUN_SPLIT: f32 = 0.3;

// Elevation (radians) of the horizon seen from altitude `h`.
fn atm_horizon(h: f32) -> f32 {
    let hh = max(h, 0.0);
    return -atan(sqrt(hh * (2.0 * ATM_BOTTOM + hh)) / ATM_BOTTOM);
}

// Continuous texel coordinate (0 to n − 1) of `elevation` seen from altitude `h` on a grid
// of `n` elevations split at the horizon (twin of reference::split_coord).
fn atm_split_coord(h: f32, elevation: f32, n: f32) -> f32 {
    let half = floor(n * 0.5);
    let e_h = atm_horizon(h);
    if (elevation >= e_h) {
        let t = clamp((elevation - e_h) / (0.5 * ATM_PI - e_h), 0.0, 1.0);
        return half + sqrt(t) * (half - 1.0);
    }
    let t = clamp((e_h - elevation) / (e_h + 0.5 * ATM_PI), 0.0, 1.0);
    return half - 1.0 - sqrt(t) * (half - 1.0);
}

// The elevation of texel `y` of that grid (twin of reference::split_elevation).
fn atm_split_elevation(h: f32, y: u32, n: u32) -> f32 {
    let half = n / 2u;
    let e_h = atm_horizon(h);
    if (y >= half) {
        let s = f32(y - half) / f32(half - 1u);
        return e_h + ATM_HORIZON_EPS + s * s * (0.5 * ATM_PI - e_h - ATM_HORIZON_EPS);
    }
    let s = f32(half - 1u - y) / f32(half - 1u);
    return e_h - ATM_HORIZON_EPS - s * s * (e_h + 0.5 * ATM_PI - ATM_HORIZON_EPS);
}

fn atm_rayleigh_phase(nu: f32) -> f32 {
    return 3.0 / (16.0 * ATM_PI) * (1.0 + nu * nu);
}

fn atm_mie_phase(g: f32, nu: f32) -> f32 {
    let k = 3.0 / (8.0 * ATM_PI) * (1.0 - g * g) / (2.0 + g * g);
    return k * (1.0 + nu * nu) / pow(max(1.0 + g * g - 2.0 * g * nu, 1e-6), 1.5);
}

// Sky-view texture coordinates of a view at `elevation`, `azimuth` from the sun (0 to π),
// from altitude `h` (twin of reference::sky_view_uv).
fn atm_sky_view_uv(h: f32, elevation: f32, azimuth: f32) -> vec2<f32> {
    let y = atm_split_coord(h, elevation, f32(ATM_SKY_VIEW.y));
    let x = clamp(azimuth / ATM_PI, 0.0, 1.0) * f32(ATM_SKY_VIEW.x - 1u);
    return (vec2<f32>(x, y) + 0.5) / vec2<f32>(ATM_SKY_VIEW.xy);
}

// Aerial-perspective texture coordinates (u, v) of a view (twin of reference::aerial_uv).
fn atm_aerial_uv(elevation: f32, azimuth: f32) -> vec2<f32> {
    let e = clamp(elevation / (0.5 * ATM_PI), -1.0, 1.0);
    let y = 0.5 * f32(ATM_AERIAL.y - 1u) * (1.0 + sign(e) * sqrt(abs(e)));
    let x = clamp(azimuth / ATM_PI, 0.0, 1.0) * f32(ATM_AERIAL.x - 1u);
    return (vec2<f32>(x, y) + 0.5) / vec2<f32>(ATM_AERIAL.xy);
}

// Elevation and azimuth from the sun (radians) of unit world direction `d` (+Y up) under
// the sun at unit `to_sun`.
fn atm_view_angles(d: vec3<f32>, to_sun: vec3<f32>) -> vec2<f32> {
    let e = asin(clamp(d.y, -1.0, 1.0));
    let a = d.xz;
    let s = to_sun.xz;
    let la = length(a);
    let ls = length(s);
    var az = 0.0;
    if (la > 1e-6 && ls > 1e-6) { az = acos(clamp(dot(a, s) / (la * ls), -1.0, 1.0)); }
    return vec2<f32>(e, az);
}
