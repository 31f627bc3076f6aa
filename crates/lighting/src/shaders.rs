//! WGSL sources of the passes, each with the shared modules prepended at build time.

macro_rules! shader {
    ($($file:literal),+) => {
        concat!($(include_str!(concat!("../../../shaders/", $file)), "\n"),+)
    };
}

/// Lighting pass over polygons.
pub const SCENE: &str = shader!("model.wgsl", "frame.wgsl", "scene_bindings.wgsl", "shadow_lookup.wgsl", "scene.wgsl");
/// Lighting and shadow passes over points and lines.
pub const POINTS: &str = shader!("model.wgsl", "frame.wgsl", "points.wgsl", "shadow_lookup.wgsl");
/// Depth pass from the sun.
pub const SHADOW: &str = shader!("model.wgsl", "frame.wgsl", "shadow.wgsl");
/// Sky background.
pub const SKY: &str = shader!("model.wgsl", "frame.wgsl", "sky.wgsl");
/// Automatic exposure and tone mapping of the HDR frame.
pub const TONEMAP: &str = shader!("model.wgsl", "tonemap.wgsl");
/// Copy of the offscreen frame to a window surface.
pub const BLIT: &str = shader!("blit.wgsl");
/// Compute harness that evaluates the model functions (used by the GPU twin test).
pub const MODEL_EVAL: &str = shader!("model.wgsl", "model_eval.wgsl");

/// Every composed shader with a name, for validation.
pub const ALL: [(&str, &str); 6] = [
    ("scene", SCENE),
    ("points", POINTS),
    ("shadow", SHADOW),
    ("sky", SKY),
    ("blit", BLIT),
    ("model_eval", MODEL_EVAL),
];

#[cfg(test)]
mod tests {
    /// Every WGSL source parses and validates with naga, so a shader error fails CI even
    /// on a machine without any GPU adapter.
    #[test]
    fn all_shaders_validate_with_naga() {
        for (name, src) in super::ALL {
            let module =
                naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
                .validate(&module)
                .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
        }
    }
}
