//! How frames of a scene are set up: the renderer's size, shadows and anti-aliasing, the
//! level of detail, the far cells and the ground vegetation.

use sylva_lighting::RendererConfig;
use sylva_population::LodSettings;
use sylva_population::ground::GroundSettings;
use sylva_scene::CELL_SIZE;

/// How frames of a scene are set up: the renderer (size, shadow map, HDR) and the level of
/// detail (quality, on/off, cell size). `FramesConfig::new(w, h)` is the default view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FramesConfig {
    /// Frame size, shadow map size and the HDR path.
    pub renderer: RendererConfig,
    /// Level-of-detail settings (`viewport_height` follows the frame height).
    pub lod: LodSettings,
    /// Side of the far cells in metres.
    pub cell_size: f32,
    /// Ground vegetation: on or off, its bands and budget (`viewport_height` follows the
    /// frame height).
    pub ground: GroundSettings,
}

impl FramesConfig {
    /// A `width` × `height` HDR frame with default LOD and cells.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            renderer: RendererConfig::new(width, height),
            lod: LodSettings::default(),
            cell_size: CELL_SIZE,
            ground: GroundSettings::default(),
        }
    }

    /// The same with the HDR path on or off.
    pub fn hdr(mut self, on: bool) -> Self {
        self.renderer.hdr = on;
        self
    }

    /// The same with these LOD settings (`enabled: false` draws full polygons).
    pub fn lod(mut self, lod: LodSettings) -> Self {
        self.lod = lod;
        self
    }

    /// The same with the shadow maps cached (redrawn when needed) or drawn every frame.
    pub fn shadow_cache(mut self, on: bool) -> Self {
        self.renderer.shadow_cache = on;
        self
    }

    /// The same with these shadow cascades.
    pub fn cascades(mut self, cascades: sylva_lighting::CascadeConfig) -> Self {
        self.renderer.cascades = cascades;
        self
    }

    /// The same with what a scene file's `[shadows]` sets (the rest as it is).
    pub fn shadows(mut self, s: &sylva_scene::Shadows) -> Self {
        let c = &mut self.renderer.cascades;
        c.count = s.cascades.unwrap_or(c.count);
        c.first_far = s.first_far.unwrap_or(c.first_far);
        c.max_distance = s.max_distance.unwrap_or(c.max_distance);
        c.overlap = s.overlap.unwrap_or(c.overlap);
        self.renderer.shadow_size = s.map_size.unwrap_or(self.renderer.shadow_size);
        self
    }

    /// The same with `samples` per pixel (1: no MSAA; masked foliage uses alpha-to-coverage).
    pub fn msaa(mut self, samples: u32) -> Self {
        self.renderer.msaa = samples;
        self
    }

    /// The same with this anti-aliasing: `samples` per pixel (MSAA), or TAA (`temporal`,
    /// one sample a pixel).
    pub fn antialias(mut self, samples: u32, temporal: bool) -> Self {
        self.renderer.msaa = samples;
        self.renderer.taa = temporal;
        self
    }

    /// The same with a depth pre-pass of the view's polygons or not.
    pub fn depth_prepass(mut self, on: bool) -> Self {
        self.renderer.depth_prepass = on;
        self
    }

    /// The same with LOD quads of 4 indexed vertices (the default) or 6 unindexed ones.
    pub fn indexed_quads(mut self, on: bool) -> Self {
        self.renderer.indexed_quads = on;
        self
    }

    /// The same with LOD points shaded once per point in the vertex stage, or per fragment.
    pub fn points_shaded_once(mut self, on: bool) -> Self {
        self.renderer.points_shaded_once = on;
        self
    }

    /// The same with view points at the least size drawn as one-pixel point primitives (the
    /// default) or as triangles.
    pub fn pixel_points(mut self, on: bool) -> Self {
        self.renderer.pixel_points = on;
        self
    }

    /// The same with ground vegetation on or off.
    pub fn ground(mut self, on: bool) -> Self {
        self.ground.enabled = on;
        self
    }

    /// The same with these ground vegetation settings.
    pub fn ground_settings(mut self, g: GroundSettings) -> Self {
        self.ground = g;
        self
    }

    /// The same with far cells of `size` metres.
    pub fn cell_size(mut self, size: f32) -> Self {
        self.cell_size = size;
        self
    }
}
