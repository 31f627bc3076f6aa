//! The HDR stage: the lit frame goes to an Rgba16Float target; a compute pass measures its
//! log-average luminance and sets the exposure (smoothed over frames, or fixed), and a
//! full-screen pass tone-maps it (ACES fit) into the 8-bit sRGB frame.

use crate::LightingError;
use crate::gpu::Gpu;
use crate::shaders;

/// Format of the HDR target.
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// Middle grey the automatic exposure maps the log-average luminance to.
pub const EXPOSURE_KEY: f32 = 0.11;

pub(crate) struct HdrStage {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    exposure: wgpu::Buffer,
    cs: wgpu::ComputePipeline,
    tm: wgpu::RenderPipeline,
    cs_bind: wgpu::BindGroup,
    tm_bind: wgpu::BindGroup,
}

fn texture(device: &wgpu::Device, w: u32, h: u32) -> (wgpu::Texture, wgpu::TextureView) {
    let t = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("hdr frame"),
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: HDR_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let v = t.create_view(&Default::default());
    (t, v)
}

impl HdrStage {
    pub(crate) fn new(device: &wgpu::Device, w: u32, h: u32, output: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("tonemap.wgsl"),
            source: wgpu::ShaderSource::Wgsl(shaders::TONEMAP.into()),
        });
        let cs = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("exposure"),
            layout: None,
            module: &module,
            entry_point: Some("cs_exposure"),
            compilation_options: Default::default(),
            cache: None,
        });
        let tm = crate::pipelines::fullscreen_pipeline(
            device,
            "tonemap",
            None,
            &module,
            ("vs_tonemap", "fs_tonemap"),
            output,
        );
        let exposure = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("exposure"),
                contents: bytemuck::cast_slice(&[1.0f32, 0.0, EXPOSURE_KEY, 0.0]),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
            },
        );
        let (texture, view) = texture(device, w, h);
        let (cs_bind, tm_bind) = Self::binds(device, &cs, &tm, &view, &exposure);
        Self { texture, view, exposure, cs, tm, cs_bind, tm_bind }
    }

    fn binds(
        device: &wgpu::Device,
        cs: &wgpu::ComputePipeline,
        tm: &wgpu::RenderPipeline,
        view: &wgpu::TextureView,
        exposure: &wgpu::Buffer,
    ) -> (wgpu::BindGroup, wgpu::BindGroup) {
        let entries = [
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(view) },
            wgpu::BindGroupEntry { binding: 1, resource: exposure.as_entire_binding() },
        ];
        let a = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("exposure"),
            layout: &cs.get_bind_group_layout(0),
            entries: &entries,
        });
        let b = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap"),
            layout: &tm.get_bind_group_layout(0),
            entries: &entries,
        });
        (a, b)
    }

    pub(crate) fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    pub(crate) fn resize(&mut self, device: &wgpu::Device, w: u32, h: u32) {
        let (t, v) = texture(device, w, h);
        (self.cs_bind, self.tm_bind) = Self::binds(device, &self.cs, &self.tm, &v, &self.exposure);
        (self.texture, self.view) = (t, v);
    }

    /// Records exposure and tone mapping into `output`. `fixed` > 0 sets the exposure.
    pub(crate) fn encode(
        &self,
        queue: &wgpu::Queue,
        enc: &mut wgpu::CommandEncoder,
        output: &wgpu::TextureView,
        fixed: Option<f32>,
    ) {
        let f = fixed.filter(|e| e.is_finite() && *e > 0.0).unwrap_or(0.0);
        queue.write_buffer(&self.exposure, 8, bytemuck::cast_slice(&[EXPOSURE_KEY, f]));
        {
            let mut pass = enc
                .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("exposure"), timestamp_writes: None });
            pass.set_pipeline(&self.cs);
            pass.set_bind_group(0, &self.cs_bind, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("tonemap"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: output,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.tm);
        pass.set_bind_group(0, &self.tm_bind, &[]);
        pass.draw(0..3, 0..1);
    }

    /// The HDR frame as linear RGBA f32 (waits for the GPU).
    pub(crate) fn read(&self, gpu: &Gpu) -> Result<Vec<f32>, LightingError> {
        let (w, h) = (self.texture.width(), self.texture.height());
        let row = (w * 8).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("hdr readback"),
            size: row as u64 * h as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            self.texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(h) },
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        gpu.queue.submit([enc.finish()]);
        let bytes = gpu.map_read(&buffer)?;
        let mut out = Vec::with_capacity((w * h * 4) as usize);
        for r in bytes.chunks_exact(row as usize) {
            for c in r[..(w * 8) as usize].chunks_exact(2) {
                out.push(half::f16::from_le_bytes([c[0], c[1]]).to_f32());
            }
        }
        Ok(out)
    }

    /// The current exposure (waits for the GPU).
    pub(crate) fn exposure(&self, gpu: &Gpu) -> Result<f32, LightingError> {
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("exposure readback"),
            size: 16,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(&self.exposure, 0, &buffer, 0, 16);
        gpu.queue.submit([enc.finish()]);
        let b = gpu.map_read(&buffer)?;
        Ok(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
}
