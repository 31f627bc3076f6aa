// Test harness: evaluates sward_mean over a buffer of inputs so that a GPU test can compare
// it with its CPU twin (sylva_lighting::sward::sward_mean with grass_params). Needs
// model.wgsl, frame.wgsl and sward.wgsl before it.

struct SwardInput {
    up: vec4<f32>,       // the ground's normal (xyz), the wind's lean along x (w)
    to_eye: vec4<f32>,   // toward the eye (xyz, unit), sun visibility (w)
    soil: vec4<f32>,     // the lit soil between the blades (xyz), cover index (w)
};

@group(0) @binding(0) var<storage, read> sward_inputs: array<SwardInput>;
@group(0) @binding(1) var<storage, read_write> sward_outputs: array<vec4<f32>>;
@group(0) @binding(2) var<uniform> frame: Frame;

@compute @workgroup_size(64)
fn eval_sward(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i >= arrayLength(&sward_inputs)) { return; }
    let x = sward_inputs[i];
    var c = sward_cover(u32(x.soil.w));
    c.lean = vec2<f32>(x.up.w, 0.0);
    sward_outputs[i] = vec4<f32>(sward_mean(c, x.up.xyz, x.to_eye.xyz, x.to_eye.w, x.soil.xyz), 0.0);
}
