//! The sky: the atmosphere's sky view or a gradient from horizon to zenith, with the sun's
//! disc, one full-screen
//! triangle drawn first in the lighting pass (no depth test or write).

use super::depth_state;
use crate::layouts::{BindLayouts, FrameBindings};
use crate::settings::FrameStats;
use crate::shaders;
use crate::targets::LitTarget;

/// The sky pipeline.
pub(crate) struct SkyPass {
    pipeline: wgpu::RenderPipeline,
}

impl SkyPass {
    pub(crate) fn new(device: &wgpu::Device, layouts: &BindLayouts, lit: LitTarget) -> Self {
        let targets = lit.targets(lit.format.into());
        let module = shaders::SKY.module(device);
        let layout = layouts.pipeline(device, "sky", true, None);
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("sky"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_fullscreen"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: Some(depth_state(false, wgpu::CompareFunction::Always, Default::default())),
            multisample: super::multisample(lit.samples, false),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_sky"),
                compilation_options: Default::default(),
                targets: &targets,
            }),
            multiview_mask: None,
            cache: None,
        });
        Self { pipeline }
    }

    /// Draws the sky into a render pass (sets frame group 0 to the scene bindings, which
    /// hold the atmosphere's sky view).
    pub(crate) fn record(&self, pass: &mut wgpu::RenderPass, frame: &FrameBindings, stats: &mut FrameStats) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &frame.scene, &[]);
        pass.draw(0..3, 0..1);
        stats.draw_calls += 1;
    }
}
