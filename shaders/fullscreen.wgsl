// One triangle covering the screen, for the full-screen passes (sky, tone mapping, blit).

struct FullscreenOut {
    @builtin(position) clip: vec4<f32>,
    // Normalised device coordinates (x right, y up, −1..1).
    @location(0) ndc: vec2<f32>,
};

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> FullscreenOut {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    var out: FullscreenOut;
    out.clip = vec4<f32>(xy, 0.0, 1.0);
    out.ndc = xy;
    return out;
}
