// Test harness: evaluates the wind's displacements over a buffer of inputs so that a GPU test
// can compare them with their CPU twins (sylva_lighting::wind). The wind is the frame
// uniform's. Needs model.wgsl, frame.wgsl and wind.wgsl before it.

struct WindInput {
    // The vertex (camera-relative, xyz), 1 if it is a leaf's (w).
    p: vec4<f32>,
    // Its anchor (xyz), the plant's stem diameter (w).
    a: vec4<f32>,
    // The plant's bounding sphere: camera-relative centre, diameter.
    sphere: vec4<f32>,
    // The plant's base (xyz), unused.
    base: vec4<f32>,
};

struct WindOutput {
    // The moved vertex (xyz) and its flutter angle (w).
    moved: vec4<f32>,
    // gust and speed_at at the plant's base, its lean at that speed, its frequency.
    field: vec4<f32>,
    // sway (xy), blade_lean at the vertex's (x, z) (zw).
    sway: vec4<f32>,
};

@group(0) @binding(0) var<storage, read> wind_inputs: array<WindInput>;
@group(0) @binding(1) var<storage, read_write> wind_outputs: array<WindOutput>;
@group(0) @binding(2) var<uniform> frame: Frame;

@compute @workgroup_size(64)
fn eval_wind(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i >= arrayLength(&wind_inputs)) { return; }
    let x = wind_inputs[i];
    let w = wind_state();
    let plant = plant_sway(x.base.xyz, x.sphere, x.a.w);
    var out: WindOutput;
    out.moved = displace(w, plant, x.p.xyz, x.a.xyz, x.p.w > 0.5);
    let s = speed_at(w, plant.world);
    out.field = vec4<f32>(gust(w, plant.world), s, wind_lean(plant, s), wind_frequency(plant));
    out.sway = vec4<f32>(sway(w, plant), blade_lean(w, wind_world(x.p.xz)));
    wind_outputs[i] = out;
}
