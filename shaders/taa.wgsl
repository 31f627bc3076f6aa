// Temporal anti-aliasing. Each frame is drawn with a sub-pixel jitter of the projection; a
// pixel's history is found in the previous frame by its depth (the camera's motion) and the
// motion target (what the wind moved its surface), limited to the colour range of the current 3×3 neighbourhood (so
// that what was uncovered or changed does not ghost), and blended with the new sample.
// Colours are blended as YCoCg of c / (1 + luma): a bright sample weighs no more than a dim
// one, which keeps sun glints on leaves from flickering. Needs fullscreen.wgsl before it.

struct TaaUniform {
    // This frame's NDC (x, y, depth, 1) on the unjittered pixel grid → position relative
    // to this frame's eye (homogeneous).
    unproject: mat4x4<f32>,
    // Position relative to the previous frame's eye → its clip space.
    prev_view_proj: mat4x4<f32>,
    // This frame's eye less the previous frame's.
    eye_delta: vec3<f32>,
    // Relative difference of distances beyond which the history shows another surface.
    depth_tolerance: f32,
    // Weight of the new sample (1: no history, the frame as drawn).
    alpha: f32,
    // Half-width of the neighbourhood box in standard deviations.
    gamma: f32,
};

@group(0) @binding(0) var taa_current: texture_2d<f32>;
// The depth buffer as an unfilterable float texture (GL has no textureLoad of depth).
@group(0) @binding(1) var taa_depth: texture_2d<f32>;
@group(0) @binding(2) var taa_history: texture_2d<f32>;
@group(0) @binding(3) var taa_linear: sampler;
@group(0) @binding(4) var<uniform> taa: TaaUniform;
// What the wind moved each pixel's surface since the last frame (NDC, RG).
@group(0) @binding(5) var taa_motion: texture_2d<f32>;

struct TaaOut {
    // The anti-aliased frame (the lit target).
    @location(0) color: vec4<f32>,
    // The same, kept for the next frame, with the distance of the pixel's surface from the
    // eye in alpha (to tell a surface just uncovered from the one the history shows).
    @location(1) history: vec4<f32>,
};

fn taa_luma(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

fn taa_encode(c: vec3<f32>) -> vec3<f32> {
    let k = max(c, vec3<f32>(0.0)) / (1.0 + taa_luma(max(c, vec3<f32>(0.0))));
    return vec3<f32>(dot(k, vec3<f32>(0.25, 0.5, 0.25)), dot(k, vec3<f32>(0.5, 0.0, -0.5)), dot(k, vec3<f32>(-0.25, 0.5, -0.25)));
}

fn taa_decode(y: vec3<f32>) -> vec3<f32> {
    let k = max(vec3<f32>(y.x + y.y - y.z, y.x + y.z, y.x - y.y - y.z), vec3<f32>(0.0));
    return k / max(1.0 - taa_luma(k), 1e-4);
}

// The history at `uv` by a Catmull-Rom filter in five bilinear taps (sharper than one
// bilinear tap, which would blur a little more with every frame the history is moved).
fn taa_history_at(uv: vec2<f32>) -> vec3<f32> {
    let size = vec2<f32>(textureDimensions(taa_history));
    let pos = uv * size;
    let c = floor(pos - 0.5) + 0.5;
    let f = pos - c;
    let w0 = f * (-0.5 + f * (1.0 - 0.5 * f));
    let w1 = 1.0 + f * f * (-2.5 + 1.5 * f);
    let w2 = f * (0.5 + f * (2.0 - 1.5 * f));
    let w3 = f * f * (-0.5 + 0.5 * f);
    let w12 = w1 + w2;
    let t0 = (c - 1.0) / size;
    let t3 = (c + 2.0) / size;
    let t12 = (c + w2 / w12) / size;
    let s = textureSampleLevel(taa_history, taa_linear, vec2<f32>(t12.x, t0.y), 0.0).rgb * (w12.x * w0.y)
        + textureSampleLevel(taa_history, taa_linear, vec2<f32>(t0.x, t12.y), 0.0).rgb * (w0.x * w12.y)
        + textureSampleLevel(taa_history, taa_linear, t12, 0.0).rgb * (w12.x * w12.y)
        + textureSampleLevel(taa_history, taa_linear, vec2<f32>(t3.x, t12.y), 0.0).rgb * (w3.x * w12.y)
        + textureSampleLevel(taa_history, taa_linear, vec2<f32>(t12.x, t3.y), 0.0).rgb * (w12.x * w3.y);
    let w = w12.x * w0.y + w0.x * w12.y + w12.x * w12.y + w3.x * w12.y + w12.x * w3.y;
    return max(s / w, vec3<f32>(0.0));
}

@fragment
fn fs_taa(in: FullscreenOut) -> TaaOut {
    let dims = vec2<i32>(textureDimensions(taa_current));
    let p = vec2<i32>(in.clip.xy);
    var m1 = vec3<f32>(0.0);
    var m2 = vec3<f32>(0.0);
    var here = vec3<f32>(0.0);
    var depth = 1.0;
    var nearest = p;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let q = clamp(p + vec2<i32>(dx, dy), vec2<i32>(0), dims - 1);
            let c = taa_encode(textureLoad(taa_current, q, 0).rgb);
            m1 += c;
            m2 += c * c;
            if (dx == 0 && dy == 0) {
                here = c;
            }
            // The nearest depth around: a thin twig's pixel follows the twig, not the sky.
            let d = textureLoad(taa_depth, q, 0).r;
            if (d < depth) {
                depth = d;
                nearest = q;
            }
        }
    }
    let mean = m1 / 9.0;
    let sigma = sqrt(max(m2 / 9.0 - mean * mean, vec3<f32>(0.0)));
    var blended = here;
    // The history is kept on the unjittered pixel grid: reproject this pixel's centre (the
    // depth was sampled at the jittered position, close enough for a static scene).
    let h4 = taa.unproject * vec4<f32>(in.ndc, depth, 1.0);
    let pos = h4.xyz / h4.w;
    let then = pos + taa.eye_delta;
    let prev = taa.prev_view_proj * vec4<f32>(then, 1.0);
    if (taa.alpha < 1.0 && prev.w > 0.0) {
        // The camera's motion from depth, then the wind's own (of the nearest surface).
        let ndc = prev.xy / prev.w - textureLoad(taa_motion, nearest, 0).xy;
        let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
        if (all(uv >= vec2<f32>(0.0)) && all(uv <= vec2<f32>(1.0))) {
            // Where the history saw a surface at another distance than this pixel's was
            // then, it shows something this pixel no longer does (or not yet did): drop it.
            let hdims = vec2<i32>(textureDimensions(taa_history));
            let stored = textureLoad(taa_history, clamp(vec2<i32>(uv * vec2<f32>(hdims)), vec2<i32>(0), hdims - 1), 0).a;
            let expected = length(then);
            let miss = abs(stored - expected) / max(expected, 1e-3);
            let keep = clamp(2.0 - miss / taa.depth_tolerance, 0.0, 1.0);
            let h = clamp(taa_encode(taa_history_at(uv)), mean - taa.gamma * sigma, mean + taa.gamma * sigma);
            // Fast motion: a history resampled far each frame blurs, and what moves fast
            // shimmers less visibly; the new sample weighs more (up to a half at 32 px).
            let here_uv = in.clip.xy / vec2<f32>(dims);
            let speed = length((uv - here_uv) * vec2<f32>(dims));
            let alpha = mix(taa.alpha, max(taa.alpha, 0.5), clamp(speed / 32.0, 0.0, 1.0));
            blended = mix(here, h, (1.0 - alpha) * keep);
        }
    }
    let rgb = taa_decode(blended);
    var out: TaaOut;
    out.color = vec4<f32>(rgb, 1.0);
    out.history = vec4<f32>(rgb, length(pos));
    return out;
}
