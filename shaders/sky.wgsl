// Sky: the physical atmosphere's sky-view table, or without it a gradient from horizon to
// zenith, with the sun's disc, drawn behind everything as one full-screen triangle. Needs
// frame.wgsl, atmosphere_common.wgsl, aerial.wgsl and fullscreen.wgsl before it.

@group(0) @binding(0) var<storage, read> frame: Frame;

@fragment
fn fs_sky(in: FullscreenOut) -> LitOut {
    let far = frame.inv_view_proj * vec4<f32>(in.ndc, 1.0, 1.0);
    let dir = safe_unit(far.xyz / far.w);
    let l = frame.to_sun;
    let cs = max(dot(dir, l), 0.0);
    if (frame.atmosphere.x > 0.0) {
        // The disc: the sun's transmitted colour (the table holds the aureole around it).
        var c = atm_sky_radiance(dir);
        if (dir.y >= atm_horizon(frame.atmosphere.y)) { c += frame.sun_color * (pow(cs, 600.0) * 2.0); }
        return lit_out(vec4<f32>(c, 1.0), vec2<f32>(0.0));
    }
    let up = max(dir.y, 0.0);
    var c = mix(frame.sky_horizon, frame.sky_zenith, pow(up, 0.6));
    // Below the horizon (seen past the terrain's edge): a darker haze.
    if (dir.y < 0.0) { c = frame.sky_horizon * mix(1.0, 0.7, min(-dir.y * 4.0, 1.0)); }
    if (l.y > -0.05) {
        c += frame.sun_color * (pow(cs, 600.0) * 2.0 + pow(cs, 12.0) * 0.12);
    }
    return lit_out(vec4<f32>(c, 1.0), vec2<f32>(0.0));
}
