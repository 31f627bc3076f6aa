// Test harness: evaluates every model function over a buffer of inputs so that a GPU test
// can compare them with the CPU reference. Needs model.wgsl before it.

struct EvalInput {
    a: vec4<f32>,   // p (xyz), diameter (w)
    b: vec4<f32>,   // center (xyz), n_dot_l (w)
    c: vec4<f32>,   // to_sun (xyz), shift (w)
    d: vec4<f32>,   // normal (xyz), shadow (w)
    e: vec4<f32>,   // to_eye (xyz), lum (w)
    f: vec4<f32>,   // colour (xyz), shininess (w)
};

struct EvalOutput {
    translucency: vec4<f32>,   // xyz; w = luminance
    aligned: vec4<f32>,        // xyz; w = wrap_diffuse
    scalars: vec4<f32>,        // sun_visibility, phong_specular, falloff lin, falloff quad
    shaded: vec4<f32>,         // shade (xyz), falloff sqrt (w)
    fitted: vec4<f32>,         // fitted_falloff with params.fit (x), sh_irradiance (yzw)
    toned: vec4<f32>,          // aces_tonemap of colour × 8 (xyz)
};

@group(0) @binding(0) var<storage, read> inputs: array<EvalInput>;
@group(0) @binding(1) var<storage, read_write> outputs: array<EvalOutput>;
@group(0) @binding(2) var<uniform> params: ShadeParams;
@group(0) @binding(3) var<uniform> sky_sh: array<vec4<f32>, 9>;

@compute @workgroup_size(64)
fn eval_model(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i >= arrayLength(&inputs)) { return; }
    let x = inputs[i];
    var o: EvalOutput;
    o.translucency = vec4<f32>(translucency(x.f.xyz), luminance(x.a.xyz, x.b.xyz, x.a.w, x.c.xyz));
    o.aligned = vec4<f32>(align_normal(x.d.xyz, x.e.xyz), wrap_diffuse(x.b.w, x.c.w));
    o.scalars = vec4<f32>(
        sun_visibility(x.d.w, x.e.w),
        phong_specular(x.d.xyz, x.c.xyz, x.e.xyz, x.f.w),
        falloff_apply(0u, x.e.w),
        falloff_apply(1u, x.e.w),
    );
    o.shaded = vec4<f32>(shade(params, x.f.xyz, x.d.xyz, x.c.xyz, x.e.xyz, x.d.w, x.e.w), falloff_apply(2u, x.e.w));
    o.fitted = vec4<f32>(fitted_falloff(x.e.w, params.fit.x, params.fit.y, params.fit.z), sh_irradiance(x.d.xyz, sky_sh));
    o.toned = vec4<f32>(aces_tonemap(x.f.xyz * 8.0), 0.0);
    outputs[i] = o;
}
