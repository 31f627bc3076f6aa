// Bindings of the polygon lighting pass.

// Storage, not uniform: lavapipe recompiles a shader for each new value of uniform words that
// decide its branches (see layouts.rs, frame_entry).
@group(0) @binding(0) var<storage, read> frame: Frame;
@group(0) @binding(1) var shadow_map: texture_depth_2d_array;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;
// The ground cover's colour over the terrain (alpha: share of cover).
@group(0) @binding(3) var cover_tint: texture_2d<f32>;
@group(0) @binding(4) var cover_sampler: sampler;
@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var base_texture: texture_2d<f32>;
@group(1) @binding(2) var base_sampler: sampler;

