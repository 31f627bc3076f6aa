//! WGSL sources of the passes, each composed from `shaders/` files at build time. The one
//! `shaders!` list declares every composition and [`ALL`] at once, so no shader can miss
//! validation; a test also checks that every file in `shaders/` is part of a composition.

/// A composed WGSL shader: the files it is made of (in order) and their concatenation.
#[derive(Debug, Clone, Copy)]
pub struct Shader {
    /// Name for labels and error messages.
    pub name: &'static str,
    /// Files of `shaders/`, in the order they are concatenated.
    pub files: &'static [&'static str],
    /// The WGSL source.
    pub source: &'static str,
}

impl Shader {
    /// Creates the wgpu shader module.
    pub fn module(&self, device: &wgpu::Device) -> wgpu::ShaderModule {
        device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(self.name),
            source: wgpu::ShaderSource::Wgsl(self.source.into()),
        })
    }
}

macro_rules! shaders {
    ($($(#[$m:meta])* $name:ident = [$($file:literal),+];)+) => {
        $($(#[$m])* pub const $name: Shader = Shader {
            name: stringify!($name),
            files: &[$($file),+],
            source: concat!($(include_str!(concat!("../../../shaders/", $file)), "\n"),+),
        };)+
        /// Every composed shader, for validation.
        pub const ALL: &[Shader] = &[$($name),+];
    };
}

shaders! {
    /// Lighting pass over polygons.
    SCENE = ["model.wgsl", "frame.wgsl", "scene_bindings.wgsl", "atmosphere_common.wgsl", "aerial.wgsl", "shadow_lookup.wgsl", "sward.wgsl", "wind.wgsl", "scene.wgsl"];
    /// Lighting and shadow passes over points and lines.
    POINTS = ["model.wgsl", "frame.wgsl", "atmosphere_common.wgsl", "aerial.wgsl", "wind.wgsl", "points.wgsl", "shadow_lookup.wgsl"];
    /// Depth pass from the sun.
    SHADOW = ["model.wgsl", "frame.wgsl", "wind.wgsl", "shadow.wgsl"];
    /// Sky background.
    SKY = ["model.wgsl", "frame.wgsl", "atmosphere_common.wgsl", "aerial.wgsl", "fullscreen.wgsl", "sky.wgsl"];
    /// Automatic exposure and tone mapping of the HDR frame.
    TONEMAP = ["model.wgsl", "fullscreen.wgsl", "tonemap.wgsl"];
    /// Temporal anti-aliasing: reprojected, neighbourhood-clamped history.
    TAA = ["fullscreen.wgsl", "taa.wgsl"];
    /// Copy of the frame into a texture of another format (a window surface).
    BLIT = ["fullscreen.wgsl", "blit.wgsl"];
    /// Choosing the frame's blades of ground vegetation (compute).
    GRASS_SELECT = ["model.wgsl", "frame.wgsl", "atmosphere_common.wgsl", "aerial.wgsl", "grass_common.wgsl", "sward.wgsl", "wind.wgsl", "grass_shape.wgsl", "grass_select.wgsl", "shadow_lookup.wgsl"];
    /// Drawing the chosen blades: strips near, lines further out.
    GRASS = ["model.wgsl", "frame.wgsl", "atmosphere_common.wgsl", "aerial.wgsl", "grass_common.wgsl", "sward.wgsl", "wind.wgsl", "grass_shape.wgsl", "grass.wgsl", "shadow_lookup.wgsl"];
    /// Compute harness that evaluates the model functions (used by the GPU twin test).
    MODEL_EVAL = ["model.wgsl", "frame.wgsl", "model_eval.wgsl"];
    /// Compute harness that evaluates the wind's displacements (used by its GPU twin test).
    WIND_EVAL = ["model.wgsl", "frame.wgsl", "wind.wgsl", "wind_eval.wgsl"];
    /// Compute harness that evaluates the pre-integrated sward (used by its GPU twin test).
    SWARD_EVAL = ["model.wgsl", "frame.wgsl", "sward.wgsl", "sward_eval.wgsl"];
    /// The atmosphere's transmittance, sky-view and aerial-perspective tables (compute).
    ATMOSPHERE = ["atmosphere_common.wgsl", "atmosphere.wgsl"];
    /// Direct sun on ground cells for one sun position (compute).
    SUN_MAP = ["sun_map.wgsl"];
}

#[cfg(test)]
mod tests {
    /// Every WGSL source parses and validates with naga, so a shader error fails CI even
    /// on a machine without any GPU adapter.
    #[test]
    fn all_shaders_validate_with_naga() {
        for s in super::ALL {
            let module = naga::front::wgsl::parse_str(s.source)
                .unwrap_or_else(|e| panic!("{}: {}", s.name, e.emit_to_string(s.source)));
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
                .validate(&module)
                .unwrap_or_else(|e| panic!("{}: {}", s.name, e.emit_to_string(s.source)));
        }
    }

    /// No file in `shaders/` is left out of every validated composition.
    #[test]
    fn every_wgsl_file_is_validated() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shaders");
        let mut files: Vec<String> = std::fs::read_dir(&dir)
            .expect("shaders/")
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.ends_with(".wgsl"))
            .collect();
        files.sort();
        assert!(files.len() >= 10, "{files:?}");
        for f in &files {
            assert!(
                super::ALL.iter().any(|s| s.files.contains(&f.as_str())),
                "shaders/{f} is in no composition of ALL"
            );
        }
    }
}
