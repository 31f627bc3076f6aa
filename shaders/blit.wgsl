// Copies the renderer's frame to a texture of any format (a window surface). Needs
// fullscreen.wgsl before it.

@group(0) @binding(0) var frame_texture: texture_2d<f32>;
@group(0) @binding(1) var frame_sampler: sampler;

@fragment
fn fs_blit(in: FullscreenOut) -> @location(0) vec4<f32> {
    let uv = vec2<f32>(in.ndc.x * 0.5 + 0.5, 0.5 - in.ndc.y * 0.5);
    return textureSample(frame_texture, frame_sampler, uv);
}
