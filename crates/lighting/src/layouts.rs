//! Bind-group layouts shared by the passes, and the frame uniform's bind groups.
//!
//! Group 0 is the frame: `basic` (the frame's data alone, for passes that write the shadow
//! map) or `scene` (frame data, shadow map, comparison sampler, cover tint, the atmosphere's
//! sky view and aerial volume). The frame's data is bound as a read-only storage buffer, not
//! a uniform buffer: see [`frame_entry`]. Group 1 is what is drawn: a
//! `material` (uniform, base texture, sampler) or a level-of-detail `set` (uniform, points,
//! lines).

use crate::gpu_types::{FrameUniform, MaterialUniform};

/// The shared layouts.
pub(crate) struct BindLayouts {
    pub(crate) frame_basic: wgpu::BindGroupLayout,
    pub(crate) frame_scene: wgpu::BindGroupLayout,
    pub(crate) material: wgpu::BindGroupLayout,
    pub(crate) lod_set: wgpu::BindGroupLayout,
}

fn uniform_entry(binding: u32, size: usize) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: wgpu::BufferSize::new(size as u64),
        },
        count: None,
    }
}

/// The frame's data (`Frame` in `frame.wgsl`) as a read-only storage buffer. Lavapipe
/// (Mesa 22.3, the software adapter every test runs on) specialises a shader for the values
/// of the uniform-buffer words that alone decide one of its branches, compiles it anew for
/// each new set of values and keeps every such shader: the frame's view-projection changes
/// each frame (the camera turns, TAA jitters it), and a walk compiled about 15 vertex shaders
/// a frame and kept ~10 MB more a frame (a 10 M streamed forest's walk reached 17 GB).
/// Storage buffers are not specialised. A test (`tests/fly/fly.rs`) holds a walk's memory.
pub(crate) fn frame_entry(binding: u32, size: usize) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: wgpu::BufferSize::new(size as u64),
        },
        count: None,
    }
}

/// A buffer of the frame's data for [`frame_entry`] bindings (and the ground's selection,
/// which reads it as a uniform).
pub(crate) fn frame_buffer(device: &wgpu::Device, label: &str) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: std::mem::size_of::<FrameUniform>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn storage_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn fragment_entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry { binding, visibility: wgpu::ShaderStages::FRAGMENT, ty, count: None }
}

fn vertex_fragment_entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
        ty,
        count: None,
    }
}

fn texture_2d(sample_type: wgpu::TextureSampleType) -> wgpu::BindingType {
    wgpu::BindingType::Texture { sample_type, view_dimension: wgpu::TextureViewDimension::D2, multisampled: false }
}

/// A filterable float table of the atmosphere.
pub(crate) fn table_texture(view_dimension: wgpu::TextureViewDimension) -> wgpu::BindingType {
    wgpu::BindingType::Texture {
        sample_type: wgpu::TextureSampleType::Float { filterable: true },
        view_dimension,
        multisampled: false,
    }
}

/// The cascades' shadow maps: a depth texture of one layer a cascade.
pub(crate) fn shadow_array() -> wgpu::BindingType {
    wgpu::BindingType::Texture {
        sample_type: wgpu::TextureSampleType::Depth,
        view_dimension: wgpu::TextureViewDimension::D2Array,
        multisampled: false,
    }
}

impl BindLayouts {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let layout = |label: &str, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries })
        };
        let frame = frame_entry(0, std::mem::size_of::<FrameUniform>());
        let material = uniform_entry(0, std::mem::size_of::<MaterialUniform>());
        Self {
            frame_basic: layout("frame (basic)", &[frame]),
            frame_scene: layout(
                "frame (scene)",
                &[
                    frame,
                    // Also in the vertex stage: LOD points shaded once per point tap the map there.
                    vertex_fragment_entry(1, shadow_array()),
                    vertex_fragment_entry(2, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison)),
                    fragment_entry(3, texture_2d(wgpu::TextureSampleType::Float { filterable: true })),
                    fragment_entry(4, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering)),
                    // The atmosphere's sky view, aerial volume and their sampler (aerial.wgsl).
                    vertex_fragment_entry(12, table_texture(wgpu::TextureViewDimension::D2Array)),
                    vertex_fragment_entry(13, table_texture(wgpu::TextureViewDimension::D3)),
                    vertex_fragment_entry(14, table_texture(wgpu::TextureViewDimension::D3)),
                    vertex_fragment_entry(15, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering)),
                ],
            ),
            material: layout(
                "material",
                &[
                    material,
                    fragment_entry(1, texture_2d(wgpu::TextureSampleType::Float { filterable: true })),
                    fragment_entry(2, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering)),
                ],
            ),
            lod_set: layout("lod set", &[material, storage_entry(1), storage_entry(2)]),
        }
    }

    /// A pipeline layout of the frame group (basic or scene) and, optionally, one more group.
    pub(crate) fn pipeline(
        &self,
        device: &wgpu::Device,
        label: &str,
        scene: bool,
        group1: Option<&wgpu::BindGroupLayout>,
    ) -> wgpu::PipelineLayout {
        let frame = if scene { &self.frame_scene } else { &self.frame_basic };
        let groups: Vec<Option<&wgpu::BindGroupLayout>> =
            [Some(frame), group1].into_iter().flatten().map(Some).collect();
        device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &groups,
            immediate_size: 0,
        })
    }
}

/// The frame uniform buffer, its scene bind group and the cascades' basic ones.
pub(crate) struct FrameBindings {
    pub(crate) buffer: wgpu::Buffer,
    pub(crate) scene: wgpu::BindGroup,
    /// Per cascade, the frame uniform its shadow pass draws with (`light_view_proj` that
    /// cascade's) and its bind group.
    pub(crate) cascades: Vec<(wgpu::Buffer, wgpu::BindGroup)>,
}

impl FrameBindings {
    /// Binds the uniform and the shadow map it is looked up in.
    /// The frame uniform and its bind groups; `cover_tint` is the terrain's cover tint map
    /// (see `FrameUniform::cover_map`).
    pub(crate) fn new(
        device: &wgpu::Device,
        layouts: &BindLayouts,
        shadow_view: &wgpu::TextureView,
        cover_tint: &wgpu::TextureView,
        atmosphere: &crate::atmosphere::gpu::AtmosphereTables,
        cascades: usize,
    ) -> Self {
        let (tables, table_sampler) = atmosphere.views();
        let basic_group = |buffer: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("frame (basic)"),
                layout: &layouts.frame_basic,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
            })
        };
        let buffer = frame_buffer(device, "frame uniform");
        let compare = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow compare"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let tint_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("cover tint"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let scene = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame (scene)"),
            layout: &layouts.frame_scene,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(shadow_view) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&compare) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(cover_tint) },
                wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::Sampler(&tint_sampler) },
                wgpu::BindGroupEntry { binding: 12, resource: wgpu::BindingResource::TextureView(&tables.sky_view) },
                wgpu::BindGroupEntry { binding: 13, resource: wgpu::BindingResource::TextureView(&tables.aerial[0]) },
                wgpu::BindGroupEntry { binding: 14, resource: wgpu::BindingResource::TextureView(&tables.aerial[1]) },
                wgpu::BindGroupEntry { binding: 15, resource: wgpu::BindingResource::Sampler(table_sampler) },
            ],
        });
        let cascades = (0..cascades)
            .map(|_| {
                let b = frame_buffer(device, "cascade frame uniform");
                let g = basic_group(&b);
                (b, g)
            })
            .collect();
        Self { buffer, scene, cascades }
    }

    /// Writes the uniform cascade `k`'s shadow pass draws with.
    pub(crate) fn write_cascade(&self, queue: &wgpu::Queue, k: usize, uniform: &FrameUniform) {
        queue.write_buffer(&self.cascades[k].0, 0, bytemuck::bytes_of(uniform));
    }

    /// Writes this frame's uniform.
    pub(crate) fn write(&self, queue: &wgpu::Queue, uniform: &FrameUniform) {
        queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(uniform));
    }
}
