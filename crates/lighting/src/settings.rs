//! Per-frame settings and statistics of the renderer.

use glam::Vec3;
use image::RgbaImage;
use sylva_plants::lod_sets::LodSets;
use sylva_plants::{Optics, PlantModel};
use sylva_population::{Camera, TerrainMesh, TerrainTiles};

use crate::model::{Effects, Falloff};

/// A species to upload: its model, optics and level-of-detail sets.
pub struct SpeciesAsset<'a> {
    /// Polygons and textures.
    pub model: &'a PlantModel,
    /// Lighting parameters.
    pub optics: Optics,
    /// Point and line sets (none: the species is always drawn with polygons).
    pub lod: Option<&'a LodSets>,
}

/// The ground a renderer draws.
pub enum TerrainAsset<'a> {
    /// One mesh, uploaded once, whose vertices are relative to `origin` (a world position).
    Mesh {
        /// The mesh.
        mesh: &'a TerrainMesh,
        /// World position of the mesh's origin.
        origin: Vec3,
    },
    /// A DEM's tiles, chosen per frame by the view and uploaded as needed.
    Tiles(&'a TerrainTiles),
}

/// What a renderer draws: the species (indexed by `SpeciesId`), the terrain and the ground
/// texture.
pub struct SceneAssets<'a> {
    /// Species in `SpeciesId` order.
    pub species: &'a [SpeciesAsset<'a>],
    /// The ground.
    pub terrain: TerrainAsset<'a>,
    /// Ground texture (repeated).
    pub ground: &'a RgbaImage,
    /// Ground vegetation's cover types (index 0: none) and the cover tint of the terrain;
    /// `None`: bare ground.
    pub ground_cover: Option<GroundCoverAsset<'a>>,
}

/// The ground vegetation a renderer draws: its cover types and the terrain's tint map.
#[derive(Debug, Clone, Copy)]
pub struct GroundCoverAsset<'a> {
    /// Cover types (index 0: none), as `sylva_population::ground::GroundCover::covers`.
    pub covers: &'a [sylva_population::ground::CoverParams],
    /// The cover's colour over the terrain (sRGB; alpha the cover's index over 15), seen where the
    /// blades end and between them.
    pub tint: &'a RgbaImage,
    /// World (x, z) of the tint map's corners: the first pixel's outer corner and the last's.
    pub tint_bounds: ([f32; 2], [f32; 2]),
}

/// How a renderer is set up: frame size, shadow maps and the HDR path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RendererConfig {
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// Side of each cascade's square shadow map in texels (clamped to 16..the adapter's
    /// limit).
    pub shadow_size: u32,
    /// How the sun's shadow cascades split the view (count, far bounds, overlap).
    pub cascades: crate::CascadeConfig,
    /// HDR target with exposure and tone mapping (`false`: the 8-bit path).
    pub hdr: bool,
    /// Cache the sun's shadow maps: each cascade's map fitted to its slice with 12.5 % more
    /// texels a side, drawn again only when the sun, the plants or the shadow settings change
    /// or the slice is about to leave the region it covers, at most one cascade a frame
    /// unless more must (`false`: every cascade fitted to the view, every frame).
    pub shadow_cache: bool,
    /// Depth pre-pass of the view's polygons, so that foliage overdraw is shaded once.
    pub depth_prepass: bool,
    /// LOD quads as 4 indexed vertices, each corner shaded once (`false`: 6 unindexed
    /// vertices, as before; for comparisons).
    pub indexed_quads: bool,
    /// LOD points and lines shaded once per point (line corner) in the vertex stage, with
    /// one shadow tap at the centre (`false`: every fragment of the quad).
    pub points_shaded_once: bool,
    /// View points that would take the least size (a disc of 1.2 pixels) drawn as one-pixel
    /// point primitives, one vertex each instead of a triangle's three (`false`: every point
    /// a triangle; for comparisons).
    pub pixel_points: bool,
    /// Samples per pixel of the lighting pass (1: no MSAA); masked leaves and petals use
    /// alpha-to-coverage. The shadow map keeps one sample.
    pub msaa: u32,
    /// Temporal anti-aliasing: frames drawn with a sub-pixel jitter and blended with the
    /// reprojected history (not together with MSAA).
    pub taa: bool,
}

impl RendererConfig {
    /// A `width` × `height` HDR frame with a 2048² shadow map.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            shadow_size: 2048,
            cascades: crate::CascadeConfig::default(),
            hdr: true,
            shadow_cache: false,
            depth_prepass: false,
            indexed_quads: true,
            points_shaded_once: false,
            pixel_points: true,
            msaa: 1,
            taa: false,
        }
    }
}

/// Light, view and effect settings of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameSettings {
    /// The camera.
    pub camera: Camera,
    /// Unit vector toward the sun.
    pub to_sun: Vec3,
    /// Sun colour (linear).
    pub sun_color: Vec3,
    /// Ambient light (linear).
    pub ambient: Vec3,
    /// Sky colour overhead.
    pub sky_zenith: Vec3,
    /// Sky colour at the horizon (also the fog colour).
    pub sky_horizon: Vec3,
    /// Aerial-perspective density per metre (0: none), without the physical atmosphere.
    pub fog_density: f32,
    /// The physical atmosphere: with it the sun's colour is its transmittance, the sky and
    /// its SH light come from the sky-view table and distant surfaces from the
    /// aerial-perspective volume (`sky_zenith`, `sky_horizon`, `fog_density` and
    /// `sun_color` are then unused); `None` keeps the analytic sky.
    pub atmosphere: Option<crate::atmosphere::Atmosphere>,
    /// Effects switched on.
    pub effects: Effects,
    /// Replaces every species' luminance falloff when set.
    pub falloff_override: Option<Falloff>,
    /// Interval shift of the diffuse term.
    pub shift: f32,
    /// How far beyond the view slice, toward the sun, casters are taken (metres).
    pub shadow_reach: f32,
    /// PCF kernel radius in texels (0: one 2×2 tap).
    pub pcf_radius: u32,
    /// What the lighting pass shows.
    pub view: DebugView,
    /// Scale of the SH sky ambient (irradiance / π) when `effects.sky_sh` is on.
    pub sky_scale: f32,
    /// Fixed exposure (HDR only); `None` adapts to the frame's log-average luminance.
    pub exposure: Option<f32>,
    /// The wind that moves plants and blades (calm: nothing moves).
    pub wind: sylva_population::Wind,
    /// Seconds since the walk began: where the gusts and every sway are.
    pub time: f32,
}

/// Views of single terms, for figures and debugging.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DebugView {
    /// The lit frame.
    #[default]
    Lit,
    /// Texture colour times the shadow-map term S (with a little ambient).
    ShadowTerm,
    /// Texture colour times the luminance term after falloff, Lum'.
    LuminanceTerm,
    /// Texture colour times the sun visibility Vis = S + (1 − S)·Lum'.
    Visibility,
    /// The shadow term tinted by the cascade that shades each pixel (red, green, blue,
    /// yellow from the nearest; white past the last).
    Cascades,
    /// Each pixel's distance from the eye in whole metres (0–255) as its red byte on the
    /// 8-bit path (green and blue 0; the sky keeps its colour): for benches that judge
    /// pixels by distance.
    Distance,
    /// What each pixel shows, on the 8-bit path: pure green where the terrain or its ground
    /// cover is nearest, pure red where a plant is, the sky its own colour: for benches that
    /// judge the ground region alone.
    Surface,
}

impl DebugView {
    /// Every view, in shader-number order.
    pub const ALL: [DebugView; 7] = [
        DebugView::Lit,
        DebugView::ShadowTerm,
        DebugView::LuminanceTerm,
        DebugView::Visibility,
        DebugView::Cascades,
        DebugView::Distance,
        DebugView::Surface,
    ];
    /// The WGSL constants of [`DebugView::ALL`] (`frame.wgsl`).
    pub const WGSL_NAMES: [&'static str; 7] = [
        "VIEW_LIT",
        "VIEW_SHADOW_TERM",
        "VIEW_LUMINANCE_TERM",
        "VIEW_VISIBILITY",
        "VIEW_CASCADES",
        "VIEW_DISTANCE",
        "VIEW_SURFACE",
    ];
}

impl FrameSettings {
    /// Unit vector toward a sun at `azimuth_deg` (clockwise from north, −Z) and
    /// `elevation_deg` above the horizon.
    pub fn sun_direction(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        Vec3::new(az.sin() * el.cos(), el.sin(), -az.cos() * el.cos()).normalize_or(Vec3::Y)
    }

    /// Daylight defaults for a camera and sun.
    pub fn daylight(camera: Camera, to_sun: Vec3) -> Self {
        Self {
            camera,
            to_sun: to_sun.normalize_or(Vec3::Y),
            sun_color: Vec3::new(1.0, 0.93, 0.82),
            ambient: Vec3::new(0.28, 0.32, 0.38),
            sky_zenith: Vec3::new(0.13, 0.30, 0.62),
            sky_horizon: Vec3::new(0.62, 0.72, 0.82),
            // Haze of a walkable scene (600 m view); thinner where the view reaches farther.
            fog_density: 0.0015 * (600.0 / camera.far).min(1.0),
            atmosphere: None,
            effects: Effects::ALL,
            falloff_override: None,
            shift: 1.0,
            shadow_reach: 150.0,
            pcf_radius: 1,
            view: DebugView::Lit,
            sky_scale: 0.65,
            exposure: None,
            wind: sylva_population::Wind::CALM,
            time: 0.0,
        }
    }
}

/// What one frame drew.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Plant instances in the lighting pass.
    pub instances: u64,
    /// Plant instances in the shadow pass (polygons, mixed, lines and points).
    pub shadow_instances: u64,
    /// Triangles in the lighting pass (terrain included).
    pub triangles: u64,
    /// Triangles in the shadow pass.
    pub shadow_triangles: u64,
    /// Draw calls, all passes.
    pub draw_calls: u32,
    /// Points drawn in the lighting pass (prefix lengths summed).
    pub points: u64,
    /// Lines drawn in the lighting pass.
    pub lines: u64,
    /// Points drawn in the shadow pass.
    pub shadow_points: u64,
    /// Lines drawn in the shadow pass.
    pub shadow_lines: u64,
    /// Whether the shadow map was drawn this frame (a cached map is reused otherwise).
    pub shadow_drawn: bool,
    /// Shadow cascades drawn (the others reused their cached maps).
    pub cascades_drawn: u32,
    /// Which cascades were drawn: bit k for cascade k (nearest is bit 0).
    pub cascade_mask: u32,
    /// Terrain tiles drawn (a DEM's ground; 0 for a single mesh).
    pub terrain_tiles: u32,
    /// Terrain tile meshes built and uploaded this frame (slot misses).
    pub terrain_tiles_built: u32,
    /// Ground vegetation: candidate blades evaluated (drawn counts come from
    /// `Renderer::ground_blades`, after the frame).
    pub ground_candidates: u64,
}

/// CPU time of the renderer's stages in the last frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RenderTimings {
    /// Building and writing instance and uniform data.
    pub upload_ms: f64,
    /// Recording the passes.
    pub encode_ms: f64,
    /// Submitting to the queue.
    pub submit_ms: f64,
}

/// GPU time of the passes of the last frame, from timestamp queries.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PassTimes {
    /// Shadow pass (zero when it did not run).
    pub shadow_ms: f64,
    /// Lighting pass (sky, terrain, polygons, lines, points).
    pub lighting_ms: f64,
    /// Ground vegetation's drawing pass, its coverage resolve included (zero without one).
    pub ground_ms: f64,
    /// Ground vegetation's choosing compute pass, which runs just before it (zero without one).
    pub ground_select_ms: f64,
}
