//! Pipelines, vertex layouts and render targets of the renderer.

use bytemuck::{Pod, Zeroable};

use crate::renderer::{COLOR_FORMAT, DEPTH_FORMAT};
use crate::shaders;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct GpuVertex {
    pub(crate) position: [f32; 3],
    pub(crate) normal: [f32; 3],
    pub(crate) uv: [f32; 2],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct GpuInstance {
    pub(crate) model: [[f32; 4]; 4],
    pub(crate) sphere: [f32; 4],
}

pub(crate) const INSTANCE_SIZE: u64 = std::mem::size_of::<GpuInstance>() as u64;

pub(crate) struct Pipelines {
    pub(crate) scene_one_sided: wgpu::RenderPipeline,
    pub(crate) scene_two_sided: wgpu::RenderPipeline,
    pub(crate) shadow_opaque: wgpu::RenderPipeline,
    pub(crate) shadow_masked: wgpu::RenderPipeline,
    pub(crate) sky: wgpu::RenderPipeline,
}

pub(crate) fn vertex_layouts() -> [wgpu::VertexBufferLayout<'static>; 2] {
    const V: [wgpu::VertexAttribute; 3] = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];
    const I: [wgpu::VertexAttribute; 5] =
        wgpu::vertex_attr_array![3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4];
    [
        wgpu::VertexBufferLayout { array_stride: 32, step_mode: wgpu::VertexStepMode::Vertex, attributes: &V },
        wgpu::VertexBufferLayout {
            array_stride: INSTANCE_SIZE,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &I,
        },
    ]
}

pub(crate) fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

pub(crate) fn create_instance_buffer(device: &wgpu::Device, capacity: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("instances"),
        size: capacity * INSTANCE_SIZE,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

pub(crate) fn create_targets(
    device: &wgpu::Device,
    width: u32,
    height: u32,
) -> (wgpu::Texture, wgpu::TextureView, wgpu::TextureView) {
    let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
    let color = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("colour"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: COLOR_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let depth = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("depth"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: DEPTH_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let cv = color.create_view(&Default::default());
    let dv = depth.create_view(&Default::default());
    (color, cv, dv)
}

pub(crate) fn create_pipelines(
    device: &wgpu::Device,
    frame_scene: &wgpu::BindGroupLayout,
    frame_basic: &wgpu::BindGroupLayout,
    material: &wgpu::BindGroupLayout,
    target: wgpu::TextureFormat,
) -> Pipelines {
    let scene_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("scene.wgsl"),
        source: wgpu::ShaderSource::Wgsl(shaders::SCENE.into()),
    });
    let shadow_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("shadow.wgsl"),
        source: wgpu::ShaderSource::Wgsl(shaders::SHADOW.into()),
    });
    let sky_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("sky.wgsl"),
        source: wgpu::ShaderSource::Wgsl(shaders::SKY.into()),
    });
    let scene_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("scene"),
        bind_group_layouts: &[Some(frame_scene), Some(material)],
        immediate_size: 0,
    });
    let shadow_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("shadow"),
        bind_group_layouts: &[Some(frame_basic), Some(material)],
        immediate_size: 0,
    });
    let sky_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("sky"),
        bind_group_layouts: &[Some(frame_basic)],
        immediate_size: 0,
    });
    let layouts = vertex_layouts();
    let layouts_opt: [Option<wgpu::VertexBufferLayout>; 2] = [Some(layouts[0].clone()), Some(layouts[1].clone())];
    let depth = |write: bool, compare: wgpu::CompareFunction, bias: wgpu::DepthBiasState| wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias,
    };
    let scene = |cull: Option<wgpu::Face>, label: &str| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(&scene_layout),
            vertex: wgpu::VertexState {
                module: &scene_module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &layouts_opt,
            },
            primitive: wgpu::PrimitiveState { cull_mode: cull, front_face: wgpu::FrontFace::Ccw, ..Default::default() },
            depth_stencil: Some(depth(true, wgpu::CompareFunction::Less, Default::default())),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &scene_module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(target.into())],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    // Slope-scaled bias in the depth pass; the normal offset is applied at lookup.
    let bias = wgpu::DepthBiasState { constant: 1, slope_scale: 1.5, clamp: 0.0 };
    let shadow = |masked: bool, label: &str| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(&shadow_layout),
            vertex: wgpu::VertexState {
                module: &shadow_module,
                entry_point: Some("vs_shadow"),
                compilation_options: Default::default(),
                buffers: &layouts_opt,
            },
            // Both faces cast: leaves are cards and stems may be seen from inside the map.
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: Some(depth(true, wgpu::CompareFunction::Less, bias)),
            multisample: Default::default(),
            fragment: masked.then(|| wgpu::FragmentState {
                module: &shadow_module,
                entry_point: Some("fs_shadow_masked"),
                compilation_options: Default::default(),
                targets: &[],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    let sky = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("sky"),
        layout: Some(&sky_layout),
        vertex: wgpu::VertexState {
            module: &sky_module,
            entry_point: Some("vs_sky"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: Some(depth(false, wgpu::CompareFunction::Always, Default::default())),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &sky_module,
            entry_point: Some("fs_sky"),
            compilation_options: Default::default(),
            targets: &[Some(target.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    Pipelines {
        scene_one_sided: scene(Some(wgpu::Face::Back), "scene one-sided"),
        scene_two_sided: scene(None, "scene two-sided"),
        shadow_opaque: shadow(false, "shadow opaque"),
        shadow_masked: shadow(true, "shadow masked"),
        sky,
    }
}

/// Instance data in one or more buffers: past the adapter's buffer size limit (or a chunk
/// size chosen for tests), runs are split across buffers and drawn piece by piece.
pub(crate) struct InstanceChunks {
    pub(crate) buffers: Vec<wgpu::Buffer>,
    /// Instances per buffer.
    pub(crate) per_chunk: u64,
}

impl InstanceChunks {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        // 1 M instances (80 MB) per buffer, or less where the adapter allows less.
        let per_chunk = (device.limits().max_buffer_size / INSTANCE_SIZE).clamp(1, 1 << 20);
        Self { buffers: Vec::new(), per_chunk }
    }

    /// Uploads the frame's instances, creating buffers as needed.
    pub(crate) fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[GpuInstance]) {
        for (k, chunk) in data.chunks(self.per_chunk as usize).enumerate() {
            if self.buffers.len() <= k {
                self.buffers.push(create_instance_buffer(device, self.per_chunk));
            }
            queue.write_buffer(&self.buffers[k], 0, bytemuck::cast_slice(chunk));
        }
    }

    /// Pieces (buffer, first, count) covering instances `first..first + count`.
    pub(crate) fn pieces(&self, mut first: u64, mut count: u64) -> Vec<(&wgpu::Buffer, u64, u64)> {
        let mut out = Vec::new();
        while count > 0 {
            let (k, off) = ((first / self.per_chunk) as usize, first % self.per_chunk);
            let n = count.min(self.per_chunk - off);
            if let Some(b) = self.buffers.get(k) {
                out.push((b, off, n));
            }
            first += n;
            count -= n;
        }
        out
    }
}

/// A pipeline that draws one full-screen triangle with no vertex buffers or depth (tone
/// mapping, copying a frame to a window).
pub fn fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: Option<&wgpu::PipelineLayout>,
    module: &wgpu::ShaderModule,
    entry_points: (&str, &str),
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout,
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(entry_points.0),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(entry_points.1),
            compilation_options: Default::default(),
            targets: &[Some(format.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}
