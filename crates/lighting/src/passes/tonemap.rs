//! Exposure and tone mapping of the HDR path: a compute pass measures the frame's
//! log-average luminance and sets the exposure (smoothed over frames, or fixed), then a
//! full-screen pass maps the HDR target through the ACES fit into the 8-bit sRGB frame.

use super::blit::{begin_fullscreen, fullscreen_pipeline};
use crate::error::LightingError;
use crate::gpu::Gpu;
use crate::shaders;
use crate::targets::FrameTargets;

/// Middle grey the automatic exposure maps the log-average luminance to.
pub const EXPOSURE_KEY: f32 = 0.11;

/// The exposure state and the two pipelines.
pub(crate) struct ToneMapPass {
    exposure: wgpu::Buffer,
    measure: wgpu::ComputePipeline,
    map: wgpu::RenderPipeline,
    measure_bind: wgpu::BindGroup,
    map_bind: wgpu::BindGroup,
}

impl ToneMapPass {
    /// Pipelines writing `output`; bound to the targets' HDR texture.
    pub(crate) fn new(device: &wgpu::Device, targets: &FrameTargets, output: wgpu::TextureFormat) -> Self {
        let module = shaders::TONEMAP.module(device);
        let measure = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("exposure"),
            layout: None,
            module: &module,
            entry_point: Some("cs_exposure"),
            compilation_options: Default::default(),
            cache: None,
        });
        let map = fullscreen_pipeline(device, "tonemap", None, &module, "fs_tonemap", output);
        let exposure = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("exposure"),
                contents: bytemuck::cast_slice(&[1.0f32, 0.0, EXPOSURE_KEY, 0.0]),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
            },
        );
        let (measure_bind, map_bind) = Self::binds(device, &measure, &map, targets, &exposure);
        Self { exposure, measure, map, measure_bind, map_bind }
    }

    fn binds(
        device: &wgpu::Device,
        measure: &wgpu::ComputePipeline,
        map: &wgpu::RenderPipeline,
        targets: &FrameTargets,
        exposure: &wgpu::Buffer,
    ) -> (wgpu::BindGroup, wgpu::BindGroup) {
        let entries = [
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(targets.lit_view()) },
            wgpu::BindGroupEntry { binding: 1, resource: exposure.as_entire_binding() },
        ];
        let bind = |label: &str, layout: wgpu::BindGroupLayout| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &layout,
                entries: &entries,
            })
        };
        (bind("exposure", measure.get_bind_group_layout(0)), bind("tonemap", map.get_bind_group_layout(0)))
    }

    /// Rebinds to the targets after a resize.
    pub(crate) fn resize(&mut self, device: &wgpu::Device, targets: &FrameTargets) {
        (self.measure_bind, self.map_bind) = Self::binds(device, &self.measure, &self.map, targets, &self.exposure);
    }

    /// Records exposure and tone mapping into `output`; a finite `fixed` > 0 sets the exposure.
    pub(crate) fn record(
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
            pass.set_pipeline(&self.measure);
            pass.set_bind_group(0, &self.measure_bind, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        let mut pass = begin_fullscreen(enc, "tonemap", output);
        pass.set_pipeline(&self.map);
        pass.set_bind_group(0, &self.map_bind, &[]);
        pass.draw(0..3, 0..1);
    }

    /// The current exposure (waits for the GPU).
    pub(crate) fn exposure(&self, gpu: &Gpu) -> Result<f32, LightingError> {
        let b = gpu.read_buffer(&self.exposure, 16)?;
        Ok(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
}
