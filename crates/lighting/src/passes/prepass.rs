//! The depth pre-pass: the view's polygons into the depth buffer only (alpha-masked parts
//! with their outline test), so that the lighting pass shades each pixel's nearest polygon
//! fragment once (depth Equal, no discard) instead of every overlapping leaf.

use super::{Geometry, PolygonPipeline, begin_depth_pass, depth_state, draw_part, polygon_pipeline};
use crate::layouts::{BindLayouts, FrameBindings};
use crate::settings::FrameStats;
use crate::shaders;
use crate::targets::FrameTargets;

/// Depth-only pipelines: one- and two-sided, opaque and masked.
pub(crate) struct PrepassPass {
    one_sided: [wgpu::RenderPipeline; 2],
    two_sided: [wgpu::RenderPipeline; 2],
}

impl PrepassPass {
    pub(crate) fn new(device: &wgpu::Device, layouts: &BindLayouts, samples: u32) -> Self {
        let module = shaders::SCENE.module(device);
        let layout = layouts.pipeline(device, "depth pre-pass", true, Some(&layouts.material));
        let pipeline = |cull: Option<wgpu::Face>, masked: bool| {
            let p = PolygonPipeline {
                label: "depth pre-pass",
                layout: &layout,
                module: &module,
                // The lighting pass's own vertex shader: the same depth, bit for bit (a vertex
                // stage of its own, even one computing the same position, left pixels of the
                // Equal test unshaded on lavapipe).
                vertex: "vs_main",
                cull,
                depth: depth_state(true, wgpu::CompareFunction::Less, Default::default()),
                fragment: masked.then_some(("fs_depth_masked", &[][..])),
                multisample: super::multisample(samples, false),
            };
            polygon_pipeline(device, p)
        };
        let back = Some(wgpu::Face::Back);
        Self {
            one_sided: [pipeline(back, false), pipeline(back, true)],
            two_sided: [pipeline(None, false), pipeline(None, true)],
        }
    }

    /// Clears the depth buffer and writes the view's polygons into it.
    pub(crate) fn record(
        &self,
        enc: &mut wgpu::CommandEncoder,
        targets: &FrameTargets,
        frame: &FrameBindings,
        geometry: &Geometry,
        stats: &mut FrameStats,
    ) {
        let mut pass = begin_depth_pass(enc, "depth pre-pass", targets.pass_depth_view(), None);
        pass.set_bind_group(0, &frame.scene, &[]);
        for (part, run) in geometry.view_draws() {
            let set = if part.two_sided { &self.two_sided } else { &self.one_sided };
            draw_part(&mut pass, &set[part.masked as usize], part, geometry.instances, run, stats);
        }
    }
}
