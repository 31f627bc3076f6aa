// The lighting model (after Colditz): WGSL twins of sylva_lighting::model, same names and
// the same defined answers for zero vectors and degenerate spheres. Prepended to each pass.

const EFFECT_AMBIENT: u32 = 1u;
const EFFECT_DIFFUSE: u32 = 2u;
const EFFECT_SHIFT: u32 = 4u;
const EFFECT_SPECULAR: u32 = 8u;
const EFFECT_ALIGN: u32 = 16u;
const EFFECT_SHADOWS: u32 = 32u;
const EFFECT_LUMINANCE: u32 = 64u;
const EFFECT_TRANSLUCENCY: u32 = 128u;
const EFFECT_SKY_SH: u32 = 256u;

// Luminance falloff kinds (Falloff::index; FALLOFF_FITTED is the fitted family).
const FALLOFF_LINEAR: u32 = 0u;
const FALLOFF_QUADRATIC: u32 = 1u;
const FALLOFF_SQRT: u32 = 2u;
const FALLOFF_FITTED: u32 = 3u;

fn clamp01(x: f32) -> f32 {
    // clamp() of NaN is implementation-defined; max(NaN, 0) is not guaranteed either, so
    // test explicitly (x != x is true only for NaN).
    if (x != x) { return 0.0; }
    return clamp(x, 0.0, 1.0);
}

// Unit vector, or zero for a zero or non-finite input.
fn safe_unit(v: vec3<f32>) -> vec3<f32> {
    let l2 = dot(v, v);
    if (!(l2 > 1e-30) || l2 > 3.0e38) { return vec3<f32>(0.0); }
    return v * inverseSqrt(l2);
}

fn translucency(c_in: vec3<f32>) -> vec3<f32> {
    let r = clamp01(c_in.x);
    let g = clamp01(c_in.y);
    let b = clamp01(c_in.z);
    var o: vec3<f32>;
    if (g >= r && g >= b) {
        o = vec3<f32>(r + (1.0 - g), 1.0, b);
    } else if (r >= b) {
        o = vec3<f32>(1.0, g + (1.0 - r), b);
    } else {
        let d = 1.0 - b;
        o = vec3<f32>(r + d * 0.5, g + d * 0.5, 1.0);
    }
    return clamp(o, vec3<f32>(0.0), vec3<f32>(1.0));
}

fn luminance(p: vec3<f32>, center: vec3<f32>, diameter: f32, to_sun: vec3<f32>) -> f32 {
    let l = safe_unit(to_sun);
    if (dot(l, l) == 0.0 || !(diameter > 0.0) || diameter > 3.0e38) { return 0.5; }
    let o = p - center;
    let len_o = length(o);
    if (!(len_o > 0.0) || len_o > 3.0e38) { return 0.5; }
    // len_ak = |O|·|cos α|; its sign is that of cos α, so Lum = 0.5 + (O·L)/D.
    return clamp01(0.5 + dot(o, l) / diameter);
}

fn falloff_apply(kind: u32, x_in: f32) -> f32 {
    let x = clamp01(x_in);
    if (kind == FALLOFF_QUADRATIC) { return x * x; }
    if (kind == FALLOFF_SQRT) { return sqrt(x); }
    return x;
}

fn fitted_falloff(x_in: f32, gamma: f32, scale: f32, offset: f32) -> f32 {
    let x = clamp01(x_in);
    var g = gamma;
    if (g != g) { g = 1.0; }
    g = max(g, 0.01);
    // pow(0, g) is undefined in WGSL for some backends: take x = 0 apart.
    var xg = 0.0;
    if (x > 0.0) { xg = exp2(g * log2(x)); }
    return clamp01(scale * xg + offset);
}

// Falloff by kind; FALLOFF_FITTED is the fitted family with `fit` = (gamma, scale, offset).
fn falloff_select(kind: u32, x: f32, fit: vec3<f32>) -> f32 {
    if (kind == FALLOFF_FITTED) { return fitted_falloff(x, fit.x, fit.y, fit.z); }
    return falloff_apply(kind, x);
}

fn wrap_diffuse(n_dot_l: f32, shift: f32) -> f32 {
    var s = shift;
    if (s != s) { s = 0.0; }
    s = max(s, 0.0);
    if (s > 3.0e38) {
        if (n_dot_l != n_dot_l) { return 0.0; }
        return 1.0;
    }
    return clamp01((n_dot_l + s) / (1.0 + s));
}

fn sun_visibility(shadow: f32, lum: f32) -> f32 {
    let s = clamp01(shadow);
    return clamp01(s + (1.0 - s) * clamp01(lum));
}

const SWARD_EXTINCTION: f32 = 0.5;

// Twin of sylva_lighting::model::sward_light: Beer–Lambert light `depth` of the way into a
// sward of leaf area index `lai`.
fn sward_light(depth_in: f32, lai: f32) -> f32 {
    let d = clamp01(depth_in);
    if (!(lai > 0.0) || d == 0.0) { return 1.0; }
    if (lai > 3.0e38) { return 0.0; }
    return exp(-SWARD_EXTINCTION * lai * d);
}

fn align_normal(n_in: vec3<f32>, to_eye: vec3<f32>) -> vec3<f32> {
    let n = safe_unit(n_in);
    if (dot(n, n) == 0.0) { return vec3<f32>(0.0, 1.0, 0.0); }
    let v = safe_unit(to_eye);
    if (dot(n, v) < 0.0) { return -n; }
    return n;
}

fn phong_specular(n_in: vec3<f32>, to_sun: vec3<f32>, to_eye: vec3<f32>, shininess: f32) -> f32 {
    let n = safe_unit(n_in);
    let l = safe_unit(to_sun);
    let v = safe_unit(to_eye);
    if (dot(n, n) == 0.0 || dot(l, l) == 0.0 || dot(v, v) == 0.0) { return 0.0; }
    let ndl = dot(n, l);
    if (ndl <= 0.0) { return 0.0; }
    let r = 2.0 * ndl * n - l;
    var e = shininess;
    if (e != e) { e = 1.0; }
    e = max(e, 1.0);
    let rv = dot(r, v);
    if (rv <= 0.0) { return 0.0; }
    // Near the highlight x^e amplifies the rounding of x by e; 1 − R·V = |R − V|²/2 is
    // computed without cancellation, and log(1 − t) by its series for small t.
    let dv = r - v;
    let t = 0.5 * dot(dv, dv);
    var lg: f32;
    if (t < 0.01) {
        lg = -t * (1.0 + t * (0.5 + t * (0.33333334 + t * 0.25)));
    } else {
        lg = log(rv);
    }
    return clamp01(exp(e * lg));
}

// Irradiance from order-2 SH radiance coefficients (xyz of each vec4), with the cosine-lobe
// convolution of Ramamoorthi & Hanrahan; twin of sylva_lighting::sky::Sh9::irradiance.
fn sh_irradiance(n_in: vec3<f32>, sh: array<vec4<f32>, 9>) -> vec3<f32> {
    var n = safe_unit(n_in);
    if (dot(n, n) == 0.0) { n = vec3<f32>(0.0, 1.0, 0.0); }
    let a0 = 3.14159265;
    let a1 = 2.09439510;
    let a2 = 0.78539816;
    var e = sh[0].xyz * (a0 * 0.28209479);
    e += sh[1].xyz * (a1 * 0.48860251 * n.y);
    e += sh[2].xyz * (a1 * 0.48860251 * n.z);
    e += sh[3].xyz * (a1 * 0.48860251 * n.x);
    e += sh[4].xyz * (a2 * 1.09254843 * n.x * n.y);
    e += sh[5].xyz * (a2 * 1.09254843 * n.y * n.z);
    e += sh[6].xyz * (a2 * 0.31539157 * (3.0 * n.z * n.z - 1.0));
    e += sh[7].xyz * (a2 * 1.09254843 * n.x * n.z);
    e += sh[8].xyz * (a2 * 0.54627422 * (n.x * n.x - n.y * n.y));
    return max(e, vec3<f32>(0.0));
}

// ACES filmic tone curve, Narkowicz's fit; NaN and negative input give 0.
fn aces_tonemap(c: vec3<f32>) -> vec3<f32> {
    var x = c;
    if (x.x != x.x) { x.x = 0.0; }
    if (x.y != x.y) { x.y = 0.0; }
    if (x.z != x.z) { x.z = 0.0; }
    x = clamp(x, vec3<f32>(0.0), vec3<f32>(6.0e4));
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
}

struct ShadeParams {
    effects: u32,
    two_sided: u32,
    falloff: u32,
    _pad0: u32,
    ambient: vec3<f32>,
    shift: f32,
    sun: vec3<f32>,
    specular: f32,
    shininess: f32,
    transmission: f32,
    _pad1: vec2<f32>,
    // Fitted falloff (gamma, scale, offset, _) for falloff kind 3.
    fit: vec4<f32>,
};

// The full model for one fragment; `normal` must already be aligned where the caller uses
// the rasteriser's facing (then EFFECT_ALIGN only repeats a no-op vertex-style test).
fn shade(p: ShadeParams, albedo: vec3<f32>, normal: vec3<f32>, to_sun: vec3<f32>, to_eye: vec3<f32>, shadow: f32, lum: f32) -> vec3<f32> {
    let e = p.effects;
    if ((e & (EFFECT_AMBIENT | EFFECT_DIFFUSE | EFFECT_SPECULAR | EFFECT_TRANSLUCENCY)) == 0u) {
        return albedo;
    }
    var n: vec3<f32>;
    if ((e & EFFECT_ALIGN) != 0u && p.two_sided != 0u) {
        n = align_normal(normal, to_eye);
    } else {
        n = safe_unit(normal);
        if (dot(n, n) == 0.0) { n = vec3<f32>(0.0, 1.0, 0.0); }
    }
    let l = safe_unit(to_sun);
    var c = vec3<f32>(0.0);
    if ((e & EFFECT_AMBIENT) != 0u) { c = albedo * p.ambient; }
    if (l.y > 0.0) {
        var s = 1.0;
        if ((e & EFFECT_SHADOWS) != 0u) { s = clamp01(shadow); }
        var vis = s;
        if ((e & EFFECT_LUMINANCE) != 0u) { vis = sun_visibility(s, falloff_select(p.falloff, lum, p.fit.xyz)); }
        let ndl = dot(n, l);
        if ((e & EFFECT_DIFFUSE) != 0u) {
            var shift = 0.0;
            if ((e & EFFECT_SHIFT) != 0u) { shift = p.shift; }
            c += albedo * p.sun * (wrap_diffuse(ndl, shift) * vis);
        }
        if ((e & EFFECT_SPECULAR) != 0u) {
            c += p.sun * (p.specular * phong_specular(n, l, to_eye, p.shininess) * s);
        }
        if ((e & EFFECT_TRANSLUCENCY) != 0u && p.two_sided != 0u && ndl < 0.0) {
            c += p.sun * translucency(albedo) * (-ndl * vis * p.transmission);
        }
    }
    let m = max(abs(c.x), max(abs(c.y), abs(c.z)));
    if (m != m || m > 3.0e38) { return vec3<f32>(0.0); }
    return c;
}
