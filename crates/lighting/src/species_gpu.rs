//! GPU-resident species: one vertex/index buffer pair, material uniform and texture per
//! part, uploaded once.

use image::RgbaImage;
use sylva_plants::anchors::vertex_offsets;
use sylva_plants::{Optics, PartKind};
use wgpu::util::DeviceExt;

use crate::error::LightingError;
use crate::gpu_types::{FALLOFF_FITTED, GpuVertex, MaterialUniform};
use crate::layouts::BindLayouts;
use crate::model::Falloff;
use crate::settings::{FrameSettings, SpeciesAsset};
use crate::textures;

/// Falloff kind and fitted parameters for the shaders: an override wins, then a stored fit,
/// then the species' own falloff.
fn falloff_of(o: &Optics, over: Option<Falloff>) -> (u32, [f32; 3]) {
    match (over, o.fit) {
        (Some(f), _) => (f.index(), [1.0, 1.0, 0.0]),
        (None, Some(f)) => (FALLOFF_FITTED, [f.gamma, f.scale, f.offset]),
        (None, None) => (o.falloff.index(), [1.0, 1.0, 0.0]),
    }
}

impl MaterialUniform {
    /// A plant part's material.
    pub(crate) fn plant(o: &Optics, alpha_cutoff: f32, two_sided: bool) -> Self {
        let (falloff, fit) = falloff_of(o, None);
        Self {
            alpha_cutoff,
            two_sided: two_sided as u32,
            luminance_on: 1,
            falloff,
            shift: 1.0,
            specular: o.specular,
            shininess: o.shininess,
            transmission: o.transmission,
            fit,
            cover_tint: 0.0,
            knee: 0.0,
            organ: two_sided as u32,
            repeat: 0,
            stem: 0.0,
        }
    }

    /// The ground: one-sided, no crown, a little specular.
    pub(crate) fn ground() -> Self {
        Self {
            alpha_cutoff: 0.0,
            two_sided: 0,
            luminance_on: 0,
            falloff: 0,
            shift: 1.0,
            specular: 0.04,
            shininess: 8.0,
            transmission: 0.0,
            fit: [1.0, 1.0, 0.0],
            cover_tint: 1.0,
            knee: 0.0,
            organ: 0,
            repeat: 1,
            // The ground does not sway (wind.wgsl's `polygon_wind`).
            stem: -1.0,
        }
    }

    /// A level-of-detail set: organ points are two-sided and translucent; stems and lines
    /// are not. `None`: a far cell's merged points (no single crown, so no luminance term).
    pub(crate) fn lod_set(o: Option<&Optics>, organ: bool) -> Self {
        let optics = o.copied().unwrap_or_default();
        Self {
            luminance_on: o.is_some() as u32,
            transmission: if organ { optics.transmission } else { 0.0 },
            // Merged points of many plants do not sway (points.wgsl's `lod_wind`).
            stem: if o.is_some() { 0.0 } else { -1.0 },
            ..Self::plant(&optics, 0.0, organ)
        }
    }

    /// This material under a frame's settings (falloff override, interval shift).
    pub(crate) fn for_frame(&self, optics: Option<&Optics>, settings: &FrameSettings) -> Self {
        let mut u = Self { shift: settings.shift, ..*self };
        if let Some(o) = optics {
            (u.falloff, u.fit) = falloff_of(o, settings.falloff_override);
        }
        u
    }
}

/// One drawable part: mesh, material and texture.
pub(crate) struct Part {
    pub(crate) vertex: wgpu::Buffer,
    pub(crate) index: wgpu::Buffer,
    pub(crate) index_count: u32,
    pub(crate) material: wgpu::BindGroup,
    material_buf: wgpu::Buffer,
    uniform: MaterialUniform,
    pub(crate) two_sided: bool,
    pub(crate) masked: bool,
    /// A leaf or petal (light passes it), not a stem.
    pub(crate) organ: bool,
    /// Base vertex of each copy of the index list drawn (one, at 0, but for terrain tiles).
    pub(crate) bases: Vec<i32>,
}

/// A mesh's arrays, borrowed (`offsets`: each vertex's from its anchor; empty for none).
pub(crate) struct MeshData<'a> {
    pub(crate) positions: &'a [[f32; 3]],
    pub(crate) normals: &'a [[f32; 3]],
    pub(crate) uvs: &'a [[f32; 2]],
    pub(crate) offsets: &'a [[f32; 3]],
    /// Each vertex's organ code (`sylva_plants::phenology::organ_code`); empty: stems.
    pub(crate) codes: &'a [u8],
    pub(crate) indices: &'a [u32],
}

impl Part {
    pub(crate) fn new(
        gpu: (&wgpu::Device, &wgpu::Queue),
        layouts: &BindLayouts,
        mesh: MeshData,
        (texture, sampler): (&RgbaImage, &wgpu::Sampler),
        uniform: MaterialUniform,
        masked: bool,
        label: &str,
    ) -> Self {
        let (device, queue) = gpu;
        let verts: Vec<GpuVertex> = (0..mesh.positions.len())
            .map(|i| {
                let offset = mesh.offsets.get(i).copied().unwrap_or([0.0; 3]);
                let code = mesh.codes.get(i).copied().unwrap_or(0);
                GpuVertex::new(mesh.positions[i], mesh.normals[i], mesh.uvs[i], offset, code)
            })
            .collect();
        let buffer = |contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
        };
        let vertex = buffer(bytemuck::cast_slice(&verts), wgpu::BufferUsages::VERTEX);
        let index = buffer(bytemuck::cast_slice(mesh.indices), wgpu::BufferUsages::INDEX);
        let material_buf =
            buffer(bytemuck::bytes_of(&uniform), wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST);
        let tex = textures::upload(device, queue, texture, masked.then_some(uniform.alpha_cutoff), label);
        let view = tex.create_view(&Default::default());
        let material = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &layouts.material,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: material_buf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&view) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(sampler) },
            ],
        });
        Self {
            vertex,
            index,
            index_count: mesh.indices.len() as u32,
            material,
            material_buf,
            uniform,
            two_sided: uniform.two_sided != 0,
            masked,
            organ: uniform.organ != 0,
            bases: vec![0],
        }
    }

    /// Rewrites the material uniform when the frame's settings change it.
    pub(crate) fn update(&mut self, queue: &wgpu::Queue, optics: Option<&Optics>, settings: &FrameSettings) {
        let u = self.uniform.for_frame(optics, settings);
        if u != self.uniform {
            self.uniform = u;
            queue.write_buffer(&self.material_buf, 0, bytemuck::bytes_of(&u));
        }
    }

    /// Triangles of the part (all its copies).
    pub(crate) fn triangles(&self) -> u64 {
        self.index_count as u64 / 3 * self.bases.len() as u64
    }
}

/// The samplers of plant textures (clamped) and the ground (repeated).
pub(crate) struct Samplers {
    organ: wgpu::Sampler,
    pub(crate) repeat: wgpu::Sampler,
}

/// Anisotropy of the terrain's repeating texture where the adapter filters anisotropically
/// (hardware adapters; see `Renderer::new`):
/// toward the horizon a pixel's footprint on the ground is long and thin, and isotropic
/// filtering takes the mip of its long side, smearing the ground.
pub(crate) const TERRAIN_ANISOTROPY: u16 = 16;

impl Samplers {
    /// The samplers; `anisotropic`: whether the adapter filters anisotropically.
    pub(crate) fn new(device: &wgpu::Device, anisotropic: bool) -> Self {
        let linear = wgpu::SamplerDescriptor {
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        };
        Self {
            organ: device.create_sampler(&wgpu::SamplerDescriptor { label: Some("organ"), ..linear.clone() }),
            repeat: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("repeat"),
                address_mode_u: wgpu::AddressMode::Repeat,
                address_mode_v: wgpu::AddressMode::Repeat,
                anisotropy_clamp: if anisotropic { TERRAIN_ANISOTROPY } else { 1 },
                ..linear
            }),
        }
    }
}

/// What the shaders need of a model besides its mesh: the crown base (shaping's knee) and
/// the stem's diameter at the base (the wind's stiffness), in model units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ModelConsts {
    pub(crate) knee: f32,
    pub(crate) stem: f32,
}

impl ModelConsts {
    pub(crate) fn of(model: &sylva_plants::PlantModel) -> Self {
        ModelConsts {
            knee: sylva_plants::anchors::crown_base(model),
            stem: sylva_plants::anchors::base_stem_diameter(model),
        }
    }
}

/// What bounds how fast the wind moves a model's crown (model units): its base stem
/// diameter and how far out its branches reach.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct SwayForm {
    pub(crate) stem: f32,
    pub(crate) reach: f32,
}

/// A species on the GPU: its parts, optics and triangle count, and what bounds its model's
/// sway.
pub(crate) struct SpeciesGpu {
    pub(crate) parts: Vec<Part>,
    pub(crate) optics: Optics,
    pub(crate) triangles: u64,
    pub(crate) sway: SwayForm,
}

impl SpeciesGpu {
    /// Uploads every non-empty primitive of a species as a part.
    pub(crate) fn new(
        gpu: (&wgpu::Device, &wgpu::Queue),
        layouts: &BindLayouts,
        samplers: &Samplers,
        asset: &SpeciesAsset,
        index: usize,
    ) -> Result<Self, LightingError> {
        let (model, optics) = (asset.model, asset.optics);
        let mut parts = Vec::new();
        let ModelConsts { knee, stem } = ModelConsts::of(model);
        for (pi, p) in model.primitives.iter().enumerate().filter(|(_, p)| !p.indices.is_empty()) {
            let mat = model.materials.get(p.material).ok_or_else(|| {
                LightingError::Invalid(format!("{}: primitive {pi} uses missing material {}", model.name, p.material))
            })?;
            let o = Optics { transmission: mat.transmission.unwrap_or(optics.transmission), ..optics };
            let uniform = MaterialUniform {
                knee,
                stem,
                organ: (p.kind() != PartKind::Stem) as u32,
                repeat: mat.repeat as u32,
                ..MaterialUniform::plant(&o, mat.alpha_cutoff.unwrap_or(0.0), mat.double_sided)
            };
            let offsets = vertex_offsets(p);
            let codes = sylva_plants::phenology::vertex_codes(p);
            let mesh = MeshData {
                positions: &p.positions,
                normals: &p.normals,
                uvs: &p.uvs,
                offsets: &offsets,
                codes: &codes,
                indices: &p.indices,
            };
            let label = format!("species {index} part {pi}");
            let texture = (&*mat.base_color, if mat.repeat { &samplers.repeat } else { &samplers.organ });
            parts.push(Part::new(gpu, layouts, mesh, texture, uniform, mat.alpha_cutoff.is_some(), &label));
        }
        let triangles = parts.iter().map(Part::triangles).sum();
        let sway = SwayForm { stem, reach: sylva_plants::anchors::horizontal_reach(model) };
        Ok(Self { parts, optics, triangles, sway })
    }

    /// Applies a frame's falloff override and shift to every part.
    pub(crate) fn update(&mut self, queue: &wgpu::Queue, settings: &FrameSettings) {
        for part in &mut self.parts {
            part.update(queue, Some(&self.optics), settings);
        }
    }

    /// The stem parts (one-sided), which mixed plants draw as polygons.
    pub(crate) fn stems(&self) -> impl Iterator<Item = &Part> {
        self.parts.iter().filter(|p| !p.two_sided)
    }
}
