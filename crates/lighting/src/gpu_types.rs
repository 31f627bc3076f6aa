//! Every struct the shaders read, declared once. [`gpu_struct!`] emits the `#[repr(C)]` Pod
//! struct together with the list of its fields (name, offset, size); [`vertex_struct!`] also
//! emits the vertex attributes, one consecutive shader location per field, with offsets and
//! stride taken from the struct itself. A test reflects the WGSL twins with naga and compares
//! size and every field, so a field added on one side only fails CI instead of shifting data.

use bytemuck::{Pod, Zeroable};

/// Falloff kind of the fitted family `clamp(a·x^γ + b)` (`FALLOFF_FITTED` in WGSL; the
/// others are `Falloff`'s discriminants).
pub(crate) const FALLOFF_FITTED: u32 = 3;

/// One field of a struct shared with WGSL.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GpuField {
    /// Field name (the WGSL member has the same name).
    pub name: &'static str,
    /// Byte offset in the struct.
    pub offset: usize,
    /// Byte size.
    pub size: usize,
}

/// A struct with a WGSL twin of the same layout.
pub trait GpuLayout: Pod {
    /// Name of the WGSL struct.
    const WGSL_NAME: &'static str;
    /// Fields in declaration order.
    fn fields() -> Vec<GpuField>;
}

/// The vertex format of a field type.
pub trait VertexFormatOf {
    /// The format.
    const FORMAT: wgpu::VertexFormat;
}

macro_rules! vertex_format_of {
    ($($t:ty => $f:ident),* $(,)?) => {
        $(impl VertexFormatOf for $t { const FORMAT: wgpu::VertexFormat = wgpu::VertexFormat::$f; })*
    };
}
vertex_format_of!(
    f32 => Float32, [f32; 2] => Float32x2, [f32; 3] => Float32x3, [f32; 4] => Float32x4,
    u32 => Uint32, [u32; 2] => Uint32x2, [u32; 4] => Uint32x4,
);

/// Declares a struct shared with WGSL: `gpu_struct! { struct Name as "WgslName" { fields } }`.
macro_rules! gpu_struct {
    ($(#[$m:meta])* $vis:vis struct $name:ident as $wgsl:literal {
        $($(#[$fm:meta])* $fvis:vis $field:ident : $ty:ty),* $(,)?
    }) => {
        $(#[$m])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
        $vis struct $name { $($(#[$fm])* $fvis $field: $ty),* }

        impl GpuLayout for $name {
            const WGSL_NAME: &'static str = $wgsl;
            fn fields() -> Vec<GpuField> {
                vec![$(GpuField {
                    name: stringify!($field),
                    offset: std::mem::offset_of!($name, $field),
                    size: std::mem::size_of::<$ty>(),
                }),*]
            }
        }
    };
}

/// Declares a vertex-input struct: [`gpu_struct!`] plus `ATTRIBUTES`, one shader location
/// per field counting up from `at`.
macro_rules! vertex_struct {
    ($(#[$m:meta])* $vis:vis struct $name:ident as $wgsl:literal at $loc:literal {
        $($(#[$fm:meta])* $fvis:vis $field:ident : $ty:ty),* $(,)?
    }) => {
        gpu_struct! { $(#[$m])* $vis struct $name as $wgsl { $($(#[$fm])* $fvis $field: $ty),* } }

        impl $name {
            /// Vertex attributes, one location per field.
            pub const ATTRIBUTES: &'static [wgpu::VertexAttribute] = &{
                let mut location = $loc;
                #[allow(unused_assignments)]
                [$({
                    let a = wgpu::VertexAttribute {
                        format: <$ty as VertexFormatOf>::FORMAT,
                        offset: std::mem::offset_of!($name, $field) as u64,
                        shader_location: location,
                    };
                    location += 1;
                    a
                }),*]
            };
            /// Bytes per element.
            pub const STRIDE: u64 = std::mem::size_of::<$name>() as u64;

            /// The buffer layout with this struct's attributes.
            pub fn layout(step_mode: wgpu::VertexStepMode) -> wgpu::VertexBufferLayout<'static> {
                wgpu::VertexBufferLayout { array_stride: Self::STRIDE, step_mode, attributes: Self::ATTRIBUTES }
            }
        }
    };
}

gpu_struct! {
    /// Per-frame data of every pass (`frame.wgsl`'s `Frame`). Positions are camera-relative.
    pub struct FrameUniform as "Frame" {
        /// Camera-relative world position → the camera's clip space.
        pub view_proj: [[f32; 4]; 4],
        /// Camera-relative world position → clip space of the shadow map a shadow pass draws
        /// (that pass's cascade).
        pub light_view_proj: [[f32; 4]; 4],
        /// Inverse of `view_proj` (the sky's view rays).
        pub inv_view_proj: [[f32; 4]; 4],
        /// Camera-relative world position → each cascade's shadow clip space.
        pub cascades: [[[f32; 4]; 4]; 4],
        /// Each cascade's far bound (view depth, metres).
        pub cascade_far: [f32; 4],
        /// Each cascade's normal offset of shadow lookups (metres: its texel × a constant).
        pub cascade_offset: [f32; 4],
        /// Share of its layer's width each cascade's map fills (from the layer's first texel:
        /// 1, or less for a map fitted tight around its slice).
        pub cascade_extent: [f32; 4],
        /// Share of its layer's height each cascade's map fills.
        pub cascade_extent_y: [f32; 4],
        /// Unit vector toward the sun.
        pub to_sun: [f32; 3],
        /// Share of a cascade's far bound over which the next is blended in.
        pub cascade_overlap: f32,
        /// Sun colour (linear, scaled for the HDR path).
        pub sun_color: [f32; 3],
        /// One shadow-map texel in uv units.
        pub shadow_texel: f32,
        /// Constant ambient light.
        pub ambient: [f32; 3],
        /// Aerial-perspective density (1/m).
        pub fog_density: f32,
        /// Sky colour overhead.
        pub sky_zenith: [f32; 3],
        /// Scale of the SH ambient (irradiance / π).
        pub sh_scale: f32,
        /// Sky colour at the horizon (also the fog colour).
        pub sky_horizon: [f32; 3],
        /// Bit mask of the effects (`EFFECT_*`, bit i for `Effects::NAMES[i]`).
        pub effects: u32,
        /// PCF kernel radius in texels.
        pub pcf_radius: u32,
        /// What the lighting pass shows (`VIEW_*`, see `DebugView`).
        pub view: u32,
        /// Cascades in use (1 to 4).
        pub cascade_count: u32,
        /// Padding.
        pub _pad0: u32,
        /// Camera right (unit).
        pub cam_right: [f32; 3],
        /// Angle of one pixel (radians), for quads of at least a pixel.
        pub pixel_angle: f32,
        /// Camera up (unit).
        pub cam_up: [f32; 3],
        /// Mip bias of material textures (negative with TAA).
        pub mip_bias: f32,
        /// Camera forward (unit): view depth is a position's projection on it.
        pub cam_forward: [f32; 3],
        /// Padding.
        pub _pad1: f32,
        /// The sun's right, for quads in the shadow pass.
        pub light_right: [f32; 3],
        /// Padding.
        pub _pad2: f32,
        /// The sun's up.
        pub light_up: [f32; 3],
        /// Padding.
        pub _pad3: f32,
        /// Sky radiance as order-2 SH (xyz of each; w unused).
        pub sh: [[f32; 4]; 9],
        /// Camera-relative (x, z) → the cover tint map's uv: scale (xy) and offset (zw).
        pub cover_map: [f32; 4],
        /// Where the terrain shows the sward's mean: blades are drawn over it as far as x
        /// metres, fewer to none at y; z 1 where blades are drawn at all, else 0.
        pub sward_band: [f32; 4],
        /// Per cover type, its three rows of `SwardCover` (see [`sward_rows`]).
        pub sward: [[f32; 4]; 48],
        /// The physical atmosphere: the sky's gain (0: the analytic sky and the fixed fog),
        /// the tables' camera altitude (km), the aerial volume's reach (m), Mie's g.
        pub atmosphere: [f32; 4],
        /// The season's factor on the ground cover's colours (xyz, linear; w unused).
        pub ground_season: [f32; 4],
        /// The wind: unit (x, z) it blows toward, mean speed (m/s), gustiness (see
        /// [`crate::wind::WindState::rows`]).
        pub wind: [f32; 4],
        /// The wind's clock: time (s), the eye's world x and z (the gusts are fixed to the
        /// ground, not to the camera), the time of the frame TAA's history holds (the
        /// wind's motion is taken from it; the frame's own time: none).
        pub wind_clock: [f32; 4],
    }
}

/// How far a cover follows the season's colours (0..1): tall grass and herbs wholly; a mown
/// lawn (blades under 10 cm) keeps much of its green (0.3).
pub fn cover_season_weight(c: &sylva_population::ground::CoverParams) -> f32 {
    ((c.height.1 - 0.08) / 0.2).clamp(0.3, 1.0)
}

/// A cover's rows of the sward table (`SwardCover` in `sward.wgsl`): linear base colour and
/// side-on optical depth, linear tip colour and optical depth from above, leaf area index
/// and mean bend.
pub fn sward_rows(c: &sylva_population::ground::CoverParams) -> [[f32; 4]; 3] {
    let o = crate::sward::sward_optics(c);
    let [b0, b1, b2] = c.base_color;
    let [t0, t1, t2] = c.tip_color;
    [[b0, b1, b2, o.side], [t0, t1, t2, o.top], [c.leaf_area_index(), c.bend, 0.0, 0.0]]
}

gpu_struct! {
    /// Per-material data (`frame.wgsl`'s `Material`).
    pub struct MaterialUniform as "Material" {
        /// Alpha below which fragments are discarded (0: opaque).
        pub alpha_cutoff: f32,
        /// 1 for two-sided parts (leaves, petals).
        pub two_sided: u32,
        /// 1 where the luminance term applies (plants, not the ground).
        pub luminance_on: u32,
        /// Falloff kind (`FALLOFF_*`).
        pub falloff: u32,
        /// Interval shift of the diffuse term.
        pub shift: f32,
        /// Specular strength.
        pub specular: f32,
        /// Phong exponent.
        pub shininess: f32,
        /// Translucency weight.
        pub transmission: f32,
        /// Fitted falloff (gamma, scale, offset) for `FALLOFF_FITTED`.
        pub fit: [f32; 3],
        /// 1 for the terrain: its colour takes the cover tint map's where a cover grows.
        pub cover_tint: f32,
        /// The species' crown base in model space (where shaping's bole meets its crown).
        pub knee: f32,
        /// 1 for leaves and petals (shaped by the crown's volume scale), 0 for stems.
        pub organ: u32,
        /// 1 where the texture repeats (its sampler wraps): the shadow pass's alpha test
        /// reads texels itself and wraps its UVs the same way; 0: clamped.
        pub repeat: u32,
        /// The species' stem diameter at its base in model units (0: no woody stem), which
        /// the wind's bend is stiffened by.
        pub stem: f32,
    }
}

gpu_struct! {
    /// A point of a level-of-detail set as the shaders read it (`points.wgsl`'s `LodPoint`).
    pub struct GpuPoint as "LodPoint" {
        /// Position (model space, or relative to the cell origin for cells).
        pub position: [f32; 3],
        /// Quad side in metres when the whole set is drawn.
        pub size: f32,
        /// Unit normal.
        pub normal: [f32; 3],
        /// sRGB colour, RGBA8 packed little-endian; alpha 255 − the organ code of the leaf or
        /// petal the point lies on (255: a stem's or an evergreen's, always drawn).
        pub color: u32,
    }
}

gpu_struct! {
    /// A line of a level-of-detail set (`points.wgsl`'s `LodLine`).
    pub struct GpuLine as "LodLine" {
        /// One end (model space).
        pub a: [f32; 3],
        /// Width in metres.
        pub width: f32,
        /// The other end.
        pub b: [f32; 3],
        /// sRGB colour, RGBA8 packed little-endian.
        pub color: u32,
    }
}

vertex_struct! {
    /// A mesh vertex (`frame.wgsl`'s `Vertex`, locations 0–3).
    pub struct GpuVertex as "Vertex" at 0 {
        /// Model-space position.
        pub position: [f32; 3],
        /// Model-space normal.
        pub normal: [f32; 3],
        /// Texture coordinates.
        pub uv: [f32; 2],
        /// Offset from the vertex's anchor (model space), three half floats and the organ
        /// code of the leaf or petal it belongs to as a half float
        /// ([`sylva_plants::phenology::organ_code`]; 0 on stems; `unpack2x16float` in WGSL):
        /// shaping scales the offset by the part's own factor, the season keeps the organ or not.
        pub offset: [u32; 2],
    }
}

vertex_struct! {
    /// A polygon instance (`frame.wgsl`'s `Instance`, locations 4–9): model matrix columns
    /// with a camera-relative translation (their fourth components hold the shape's
    /// factors: bole, crown height, crown width, stem), the world bounding sphere and the
    /// plant's foliage.
    pub struct GpuInstance as "Instance" at 4 {
        /// Model matrix column 0.
        pub m0: [f32; 4],
        /// Column 1.
        pub m1: [f32; 4],
        /// Column 2.
        pub m2: [f32; 4],
        /// Column 3 (camera-relative translation).
        pub m3: [f32; 4],
        /// Camera-relative sphere centre (xyz) and diameter (w), for the luminance term.
        pub sphere: [f32; 4],
        /// The leaves' colour factor (xyz, linear) and the share of leaves kept (w).
        pub foliage: [f32; 4],
    }
}

vertex_struct! {
    /// A level-of-detail instance (`points.wgsl`'s `LodInstance`, locations 3–12).
    pub struct GpuLodInstance as "LodInstance" at 3 {
        /// Model matrix column 0.
        pub m0: [f32; 4],
        /// Column 1.
        pub m1: [f32; 4],
        /// Column 2.
        pub m2: [f32; 4],
        /// Column 3 (camera-relative translation).
        pub m3: [f32; 4],
        /// Camera-relative sphere centre (xyz) and diameter (w).
        pub sphere: [f32; 4],
        /// Points or lines drawn: a prefix of the randomly ordered set.
        pub prefix: u32,
        /// 1 for two-sided organ points (aligned toward the viewer).
        pub two_sided: u32,
        /// Point size factor √(total / drawn).
        pub point_scale: f32,
        /// First point of the set read: 0, or a chunk's run in the set's chunked copy.
        pub first: u32,
        /// The leaves' colour factor (xyz, linear) and the share of leaves kept (w).
        pub foliage: [f32; 4],
    }
}

/// A plant's foliage as the instances carry it: colour factor, then share.
pub fn foliage_of(f: &sylva_population::Foliage) -> [f32; 4] {
    [f.tint[0], f.tint[1], f.tint[2], f.share]
}

/// Packs an sRGB colour as RGBA8, little-endian, opaque.
pub(crate) fn pack_rgb(c: [u8; 3]) -> u32 {
    u32::from_le_bytes([c[0], c[1], c[2], 255])
}

impl GpuPoint {
    /// The GPU point of a sample, with the quad size its share of the set stands for.
    pub fn from_sample(p: &sylva_plants::lod_sets::LodPoint, size: f32) -> Self {
        let [r, g, b] = p.color;
        Self { position: p.position, size, normal: p.normal, color: u32::from_le_bytes([r, g, b, 255 - p.code]) }
    }

    /// The point drawn whatever the season (an evergreen's leaves in a far cell).
    pub fn always_drawn(mut self) -> Self {
        self.color |= 0xff << 24;
        self
    }
}

impl GpuInstance {
    /// An instance from a model matrix and a sphere (camera-relative centre, diameter),
    /// unshaped.
    pub fn new(model: glam::Mat4, sphere: [f32; 4]) -> Self {
        let [m0, m1, m2, m3] = model.to_cols_array_2d();
        Self { m0: with_w(m0, 1.0), m1: with_w(m1, 1.0), m2: with_w(m2, 1.0), m3, sphere, foliage: [1.0; 4] }
    }

    /// An instance from [`sylva_population::Transform::gpu_columns`] and a sphere.
    pub fn shaped(columns: [[f32; 4]; 4], sphere: [f32; 4]) -> Self {
        let [m0, m1, m2, m3] = columns;
        Self { m0, m1, m2, m3, sphere, foliage: [1.0; 4] }
    }
}

fn with_w(mut c: [f32; 4], w: f32) -> [f32; 4] {
    c[3] = w;
    c
}

impl GpuVertex {
    /// A vertex with its offset from its anchor (packed as half floats).
    pub fn new(position: [f32; 3], normal: [f32; 3], uv: [f32; 2], offset: [f32; 3], code: u8) -> Self {
        let h = |v: f32| half::f16::from_f32(v).to_bits() as u32;
        let packed = [h(offset[0]) | (h(offset[1]) << 16), h(offset[2]) | (h(f32::from(code)) << 16)];
        Self { position, normal, uv, offset: packed }
    }
}

mod ground;
pub use ground::{GpuBlade, GpuCover, GpuDrawArgs, GpuGroundTile, GpuLineBlade, GroundUniform};

#[cfg(test)]
mod tests;

gpu_struct! {
    /// One sun position's pass over the ground cells (`sun_map.wgsl`'s `SunMapParams`).
    pub struct SunMapParams as "SunMapParams" {
        /// Camera-relative world position → the sun map's clip space.
        pub light_view_proj: [[f32; 4]; 4],
        /// Map width and height in texels.
        pub size: [u32; 2],
        /// Cells.
        pub count: u32,
        /// Hours this sun position stands for.
        pub hours: f32,
    }
}
