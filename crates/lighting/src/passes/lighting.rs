//! The lighting pass: sky, terrain and plants lit by the full model into the frame's colour
//! target (HDR or 8-bit), with the LOD points and lines drawn in the same render pass.

use super::points::PointsPass;
use super::sky::SkyPass;
use super::{Geometry, PolygonPipeline, depth_state, draw_part, polygon_pipeline};
use crate::instances::TERRAIN;
use crate::layouts::{BindLayouts, FrameBindings};
use crate::settings::FrameStats;
use crate::shaders;
use crate::targets::{FrameTargets, LitTarget};

/// The polygon pipelines of the lighting pass.
pub(crate) struct LightingPass {
    one_sided: wgpu::RenderPipeline,
    two_sided: wgpu::RenderPipeline,
    /// After a depth pre-pass: the depth buffer is loaded, not cleared.
    prepassed: bool,
}

impl LightingPass {
    /// Pipelines writing `target`; with `prepassed`, polygons are shaded where their depth
    /// equals the pre-pass's (no depth write, no discard).
    pub(crate) fn new(device: &wgpu::Device, layouts: &BindLayouts, lit: LitTarget, prepassed: bool) -> Self {
        let (target, samples) = (lit.format, lit.samples);
        let module = shaders::SCENE.module(device);
        let layout = layouts.pipeline(device, "scene", true, Some(&layouts.material));
        let targets = lit.targets(target.into());
        // Alpha-to-coverage writes the outline's alpha as coverage; the target keeps the
        // clear's opaque alpha.
        let a2c_targets =
            [Some(wgpu::ColorTargetState { format: target, blend: None, write_mask: wgpu::ColorWrites::COLOR })];
        let a2c = samples > 1 && !prepassed;
        let pipeline = |cull: Option<wgpu::Face>, label: &str| {
            let (depth, fragment) = if prepassed {
                (depth_state(false, wgpu::CompareFunction::Equal, Default::default()), "fs_main_prepassed")
            } else if a2c {
                (depth_state(true, wgpu::CompareFunction::Less, Default::default()), "fs_main_a2c")
            } else {
                (depth_state(true, wgpu::CompareFunction::Less, Default::default()), "fs_main")
            };
            let p = PolygonPipeline {
                label,
                layout: &layout,
                module: &module,
                vertex: "vs_main",
                cull,
                depth,
                fragment: Some((fragment, if a2c { &a2c_targets } else { &targets })),
                multisample: super::multisample(samples, a2c),
            };
            polygon_pipeline(device, p)
        };
        Self {
            one_sided: pipeline(Some(wgpu::Face::Back), "scene one-sided"),
            two_sided: pipeline(None, "scene two-sided"),
            prepassed,
        }
    }

    /// Records the pass: sky, terrain, full-polygon plants, mixed plants' stems, then the
    /// points and lines.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn record(
        &self,
        enc: &mut wgpu::CommandEncoder,
        targets: &FrameTargets,
        frame: &FrameBindings,
        sky: &SkyPass,
        geometry: &Geometry,
        points: &PointsPass,
        timestamps: Option<wgpu::RenderPassTimestampWrites>,
        stats: &mut FrameStats,
    ) {
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("lighting"),
            color_attachments: &targets.pass_attachments(true),
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: targets.pass_depth_view(),
                depth_ops: Some(wgpu::Operations {
                    load: if self.prepassed { wgpu::LoadOp::Load } else { wgpu::LoadOp::Clear(1.0) },
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        sky.record(&mut pass, frame, stats);
        pass.set_bind_group(0, &frame.scene, &[]);
        let g = geometry;
        draw_part(&mut pass, &self.one_sided, g.terrain, g.instances, TERRAIN, stats);
        stats.triangles += g.terrain.triangles();
        for (sp, runs) in g.species.iter().zip(g.runs) {
            let run = runs.visible;
            if run.count > 0 {
                for part in &sp.parts {
                    let pipe = if part.two_sided { &self.two_sided } else { &self.one_sided };
                    draw_part(&mut pass, pipe, part, g.instances, run, stats);
                }
                stats.instances += run.count;
                stats.triangles += sp.triangles * run.count;
            }
        }
        for (sp, runs) in g.species.iter().zip(g.runs) {
            let run = runs.mixed;
            if run.count > 0 {
                for part in sp.stems() {
                    draw_part(&mut pass, &self.one_sided, part, g.instances, run, stats);
                    stats.triangles += part.triangles() * run.count;
                }
            }
        }
        points.record_main(&mut pass, stats);
    }
}
