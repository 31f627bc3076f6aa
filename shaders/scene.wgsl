// Lighting pass over polygons: every term of the model, per fragment, with the luminance
// term per vertex. Needs model.wgsl and frame.wgsl before it.

struct VsOut {
    // Invariant: the depth pre-pass and the lighting pass must compute the same depth.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) rel_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(4) lum: f32,
    // The plant's factor on this organ's colour (its leaves' season).
    @location(5) @interpolate(flat) tint: vec3<f32>,
    // What the wind moved the vertex since the last frame (NDC).
    @location(6) motion: vec2<f32>,
};

// The vertex placed, shaped and moved by the wind, and what the wind moved it since the last
// frame. The depth pre-pass runs it too: the same entry point gives the same depth.
@vertex
fn vs_main(v: Vertex, inst: Instance) -> VsOut {
    let m = instance_matrix(inst);
    let placed = (m * vec4<f32>(shaped_position(v, inst, material), 1.0)).xyz;
    let moved = polygon_wind(v, inst, material, placed, wind_state());
    let wp = vec4<f32>(moved.xyz, 1.0);
    // A fluttering leaf turns its normal with it.
    let n = flutter_rotate(wind_state(), safe_unit(normal_to_world(m, v.normal)), moved.w);
    let l = frame.to_sun;
    var out: VsOut;
    out.clip = frame.view_proj * wp;
    out.rel_pos = wp.xyz;
    out.normal = n;
    out.uv = v.uv;
    if (material.luminance_on != 0u) {
        // A crown with a share of its leaves lets that much more light through.
        out.lum = mix(1.0, luminance(wp.xyz, inst.sphere.xyz, inst.sphere.w, l), inst.foliage.w);
    } else {
        out.lum = 0.0;
    }
    out.tint = organ_tint(vertex_code(v), inst.foliage);
    out.motion = vec2<f32>(0.0);
    if (wind_moves()) {
        out.motion = wind_motion(moved.xyz, polygon_wind(v, inst, material, placed, wind_then()).xyz);
    }
    return out;
}


@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> LitOut {
    let tex = textureSampleBias(base_texture, base_sampler, in.uv, frame.mip_bias);
    if (tex.a < material.alpha_cutoff) { discard; }
    return lit_out(lit(in, front, tex), in.motion);
}

// MSAA with alpha-to-coverage: the outline's alpha, sharpened to about one pixel's width
// (Golus, "Anti-aliased alpha test"), chooses the samples covered instead of a hard discard.
@fragment
fn fs_main_a2c(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let tex = textureSampleBias(base_texture, base_sampler, in.uv, frame.mip_bias);
    let edge = max(fwidth(tex.a), 1e-4);
    var a = 1.0;
    if (material.alpha_cutoff > 0.0) {
        a = clamp((tex.a - material.alpha_cutoff) / edge + 0.5, 0.0, 1.0);
    }
    if (a <= 0.0) { discard; }
    return vec4<f32>(lit(in, front, tex).rgb, a);
}

// After a depth pre-pass: only the nearest fragment passes the Equal depth test, so there is
// nothing to discard (and without discard the rasteriser tests depth before shading).
@fragment
fn fs_main_prepassed(in: VsOut, @builtin(front_facing) front: bool) -> LitOut {
    return lit_out(lit(in, front, textureSampleBias(base_texture, base_sampler, in.uv, frame.mip_bias)), in.motion);
}

// Depth pre-pass of alpha-masked parts: the same outline test as fs_main.
@fragment
fn fs_depth_masked(in: VsOut) {
    let a = textureSampleBias(base_texture, base_sampler, in.uv, frame.mip_bias).a;
    if (a < material.alpha_cutoff) { discard; }
}

// The lit colour of a fragment with texture colour `tex`.
fn lit(in: VsOut, front: bool, tex: vec4<f32>) -> vec4<f32> {
    let geometric = safe_unit(in.normal);
    var n = geometric;
    // Two-sided parts light the side the viewer sees; the rasteriser's facing is stable
    // for edge-on leaves where an interpolated N·V test would flicker.
    var effects = frame.effects;
    if (material.two_sided != 0u && (effects & EFFECT_ALIGN) != 0u && !front) { n = -n; }
    effects = effects & ~EFFECT_ALIGN;
    var shadow = 1.0;
    if ((effects & EFFECT_SHADOWS) != 0u) { shadow = sun_shadow(in.rel_pos, geometric, true); }
    let p = shade_params(material, effects, n);
    var albedo = tex.rgb * in.tint;
    var cover = 0u;
    if (material.cover_tint > 0.0) {
        // Where a cover grows the ground shows the sward's base between the blades drawn,
        // and the sward's mean where they are not (below). The tint map's alpha is the cover
        // index over 15, read unfiltered.
        let uv = in.rel_pos.xz * frame.cover_map.xy + frame.cover_map.zw;
        let tint = textureSampleLevel(cover_tint, cover_sampler, uv, 0.0);
        let size = vec2<f32>(textureDimensions(cover_tint));
        let texel = vec2<i32>(clamp(floor(uv * size), vec2<f32>(0.0), size - 1.0));
        cover = u32(round(textureLoad(cover_tint, texel, 0).a * 15.0));
        // The season's colour, as far as this cover follows it (its sward row's shape z).
        let season = mix(vec3<f32>(1.0), frame.ground_season.xyz, frame.sward[3u * min(cover, 15u) + 2u].z);
        albedo = mix(albedo, tint.rgb * season, clamp(tint.a * 15.0, 0.0, 1.0));
    }
    if (frame.view != VIEW_LIT) {
        var c = albedo * debug_view_term(material, shadow, in.lum);
        if (frame.view == VIEW_CASCADES) { c = c * cascade_tint(in.rel_pos); }
        if (frame.view == VIEW_DISTANCE) { c = distance_code(in.rel_pos); }
        if (frame.view == VIEW_SURFACE) { c = surface_code(material.cover_tint > 0.0); }
        return vec4<f32>(c, 1.0);
    }
    var c = shade(p, albedo, n, frame.to_sun, -in.rel_pos, shadow, in.lum);
    if (cover > 0u) {
        let drawn = blades_drawn(length(in.rel_pos));
        if (drawn < 1.0) {
            var sc = sward_cover(cover);
            // The sward's sheen rolls with the gusts as its blades lean.
            if (frame.wind.z > 0.0) { sc.lean = blade_lean(wind_state(), wind_world(in.rel_pos.xz)); }
            let sward = sward_mean(sc, geometric, safe_unit(-in.rel_pos), shadow, c);
            c = mix(sward, c, drawn);
        }
    }
    // Aerial perspective: distant surfaces seen through the air.
    c = aerial(c, in.rel_pos);
    return vec4<f32>(c, 1.0);
}
