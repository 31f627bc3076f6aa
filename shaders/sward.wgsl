// Grass lit by the model, for blades and for the sward the terrain shows where blades are not
// drawn: the grass constants, its shading parameters and the pre-integrated sward (twin of
// sylva_lighting::model::sward_mean). Needs model.wgsl and frame.wgsl before it.

// Interval shift, specular, Phong exponent and translucency weight of grass.
const GRASS_SHIFT: f32 = 0.35;
const GRASS_SPECULAR: f32 = 0.12;
const GRASS_SHININESS: f32 = 14.0;
const GRASS_TRANSMISSION: f32 = 0.35;

// The model's parameters for grass facing `n` (aligned toward the viewer): two-sided and
// translucent, no crown, the SH ambient where the sky light is on.
fn grass_params(n: vec3<f32>) -> ShadeParams {
    var sp: ShadeParams;
    sp.effects = frame.effects & ~(EFFECT_ALIGN | EFFECT_LUMINANCE);
    sp.two_sided = 1u;
    sp.falloff = FALLOFF_LINEAR;
    sp.ambient = frame.ambient;
    if ((sp.effects & EFFECT_SKY_SH) != 0u) { sp.ambient = sh_irradiance(n, frame.sh) * (frame.sh_scale / 3.14159265); }
    sp.shift = GRASS_SHIFT;
    sp.sun = frame.sun_color;
    sp.specular = GRASS_SPECULAR;
    sp.shininess = GRASS_SHININESS;
    sp.transmission = GRASS_TRANSMISSION;
    return sp;
}

// A cover type as the terrain's sward shading needs it (rows of Frame::sward, filled by
// gpu_types::sward_rows).
struct SwardCover {
    // Linear base colour, and the blades' side-on optical depth (density × mean width ×
    // taper × 2/π × mean height: blades crossed per unit of tan(view zenith)).
    base: vec4<f32>,
    // Linear tip colour, and the optical depth seen from straight above (the lean).
    tip: vec4<f32>,
    // Leaf area index, mean bend, unused, unused.
    shape: vec4<f32>,
    // The wind's lean of the blades ((x, z) of the tip's added reach over the height; zero
    // as the table gives it, set where the wind blows).
    lean: vec2<f32>,
};

fn sward_cover(i: u32) -> SwardCover {
    let k = 3u * min(i, 15u);
    return SwardCover(frame.sward[k], frame.sward[k + 1u], frame.sward[k + 2u], vec2<f32>(0.0));
}

// Share of the sward drawn as blades `d` metres from the eye (the terrain shows the rest
// as its mean): all of it within sward_band.x, none from sward_band.y.
fn blades_drawn(d: f32) -> f32 {
    let b = frame.sward_band;
    if (b.z == 0.0) { return 0.0; }
    return clamp((b.y - d) / max(b.y - b.x, 1e-3), 0.0, 1.0);
}

// Depth samples of the hit distribution and blade yaws of the sward's mean.
const SWARD_DEPTHS: u32 = 3u;
const SWARD_YAWS: u32 = 4u;

// The depth above which a share `d` of the blades' area lies (they taper as (1 − t)^0.7:
// the area above z is z^1.7). Twin of sylva_lighting::sward::taper_depth.
fn taper_depth(d: f32) -> f32 {
    if (d <= 0.0) { return 0.0; }
    return exp2(log2(d) / 1.7);
}

// The mean radiance of a sward of cover `c` over the ground of normal `up`, seen from
// `to_eye` (unit) with sun visibility `shadow`, over `soil` (the lit ground between the
// blades): what a pixel covering many blades shows. A view ray descending through the sward
// crosses blades with optical depth τ = side·tan θ + top per sward height, spread over the
// depth as the tapering blades' area is (z^1.7 of it above depth z); it ends on a blade at
// normalised depth z (in quantiles here), on the soil with the gap fraction e^(−τ). A blade there has the colour between base and tip of its height,
// darkened by the Beer–Lambert light of the blades above, lit as the blades are (two-sided,
// translucent, aligned toward the viewer), averaged over its yaw.
fn sward_mean(c: SwardCover, up: vec3<f32>, to_eye: vec3<f32>, shadow: f32, soil: vec3<f32>) -> vec3<f32> {
    let cos_t = clamp(dot(to_eye, up), 0.02, 1.0);
    let tan_t = sqrt(max(1.0 - cos_t * cos_t, 0.0)) / cos_t;
    let tau = max(c.base.w * tan_t + c.tip.w, 1e-4);
    let gap = exp(-tau);
    var albedo = vec3<f32>(0.0);
    for (var i = 0u; i < SWARD_DEPTHS; i++) {
        let u = (f32(i) + 0.5) / f32(SWARD_DEPTHS);
        let z = taper_depth(clamp(-log(1.0 - u * (1.0 - gap)) / tau, 0.0, 1.0));
        albedo += mix(c.base.xyz, c.tip.xyz, 1.0 - z) * sward_light(z, c.shape.x);
    }
    albedo = albedo / f32(SWARD_DEPTHS);
    let bend = c.shape.y;
    var lit = vec3<f32>(0.0);
    for (var k = 0u; k < SWARD_YAWS; k++) {
        let a = (f32(k) + 0.5) / f32(SWARD_YAWS) * TAU_SWARD;
        let facing = vec3<f32>(cos(a), 0.0, sin(a));
        let side = vec3<f32>(-sin(a), 0.0, cos(a));
        // The blade's normal half way up (curve_normal at t = 0.5).
        // Each yaw's blade leans by its own bend and the wind's (grass_shape.wgsl's curve).
        let lean = facing * bend + vec3<f32>(c.lean.x, 0.0, c.lean.y);
        let reach = select(length(lean.xz), bend, all(c.lean == vec2<f32>(0.0)));
        let tangent = lean + vec3<f32>(0.0, 1.0 - 0.35 * reach, 0.0);
        let n = align_normal(cross(side, tangent), to_eye);
        lit += shade(grass_params(n), albedo, n, frame.to_sun, to_eye, shadow, 1.0);
    }
    return lit / f32(SWARD_YAWS) * (1.0 - gap) + soil * gap;
}

const TAU_SWARD: f32 = 6.2831853;
