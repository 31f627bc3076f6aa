//! The passes of a frame, one module each. A pass owns its pipelines, bind groups and
//! buffers. Passes with a render pass of their own ([`shadow`], [`lighting`], [`tonemap`],
//! [`blit`]) record into the command encoder; the sky and the level-of-detail points draw
//! inside the lighting (and shadow) render pass and record into it.

pub(crate) mod blit;
pub(crate) mod ground;
pub(crate) mod lighting;
pub(crate) mod points;
pub(crate) mod prepass;
pub(crate) mod shadow;
pub(crate) mod sky;
pub(crate) mod taa;
pub(crate) mod tonemap;

use crate::gpu_types::{GpuInstance, GpuVertex};
use crate::instances::{InstanceChunks, Run};
use crate::settings::FrameStats;
use crate::species_gpu::Part;
use crate::targets::DEPTH_FORMAT;

/// Vertex buffers of polygon pipelines: mesh vertices, then instances.
pub(crate) fn polygon_buffers() -> [Option<wgpu::VertexBufferLayout<'static>>; 2] {
    [Some(GpuVertex::layout(wgpu::VertexStepMode::Vertex)), Some(GpuInstance::layout(wgpu::VertexStepMode::Instance))]
}

/// What sets the polygon pipelines (lighting, depth pre-pass, shadow) apart.
pub(crate) struct PolygonPipeline<'a> {
    pub(crate) label: &'a str,
    pub(crate) layout: &'a wgpu::PipelineLayout,
    pub(crate) module: &'a wgpu::ShaderModule,
    pub(crate) vertex: &'a str,
    pub(crate) cull: Option<wgpu::Face>,
    pub(crate) depth: wgpu::DepthStencilState,
    /// Fragment entry point and colour targets (`None`: depth only).
    pub(crate) fragment: Option<(&'a str, &'a [Option<wgpu::ColorTargetState>])>,
    /// Samples per pixel, and alpha-to-coverage.
    pub(crate) multisample: wgpu::MultisampleState,
}

/// Multisampling with `samples` per pixel (1: none), alpha-to-coverage where asked.
pub(crate) fn multisample(samples: u32, alpha_to_coverage: bool) -> wgpu::MultisampleState {
    wgpu::MultisampleState { count: samples, mask: !0, alpha_to_coverage_enabled: alpha_to_coverage && samples > 1 }
}

/// A pipeline over meshes with instances (counter-clockwise front faces).
pub(crate) fn polygon_pipeline(device: &wgpu::Device, p: PolygonPipeline) -> wgpu::RenderPipeline {
    let buffers = polygon_buffers();
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(p.label),
        layout: Some(p.layout),
        vertex: wgpu::VertexState {
            module: p.module,
            entry_point: Some(p.vertex),
            compilation_options: Default::default(),
            buffers: &buffers,
        },
        primitive: wgpu::PrimitiveState { cull_mode: p.cull, front_face: wgpu::FrontFace::Ccw, ..Default::default() },
        depth_stencil: Some(p.depth),
        multisample: p.multisample,
        fragment: p.fragment.map(|(entry, targets)| wgpu::FragmentState {
            module: p.module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Begins a render pass that clears `depth` and writes depth only.
pub(crate) fn begin_depth_pass<'a>(
    enc: &'a mut wgpu::CommandEncoder,
    label: &str,
    depth: &wgpu::TextureView,
    timestamps: Option<wgpu::RenderPassTimestampWrites>,
) -> wgpu::RenderPass<'a> {
    enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
            stencil_ops: None,
        }),
        timestamp_writes: timestamps,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Depth state of the frame's depth format.
pub(crate) fn depth_state(
    write: bool,
    compare: wgpu::CompareFunction,
    bias: wgpu::DepthBiasState,
) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias,
    }
}

/// Slope-scaled bias of every pass that writes the shadow map (the normal offset is applied
/// at lookup).
pub(crate) const SHADOW_BIAS: wgpu::DepthBiasState = wgpu::DepthBiasState { constant: 1, slope_scale: 1.5, clamp: 0.0 };

/// Draws a run of instances of one part (split across instance buffers where needed).
pub(crate) fn draw_part(
    pass: &mut wgpu::RenderPass,
    pipeline: &wgpu::RenderPipeline,
    part: &Part,
    instances: &InstanceChunks<GpuInstance>,
    run: Run,
    stats: &mut FrameStats,
) {
    draw_part_at(pass, pipeline, (part, &part.bases), instances, run, stats);
}

/// [`draw_part`] of the copies of `part` at `bases` (a subset of its own).
pub(crate) fn draw_part_at(
    pass: &mut wgpu::RenderPass,
    pipeline: &wgpu::RenderPipeline,
    (part, bases): (&Part, &[i32]),
    instances: &InstanceChunks<GpuInstance>,
    run: Run,
    stats: &mut FrameStats,
) {
    if bases.is_empty() {
        return;
    }
    pass.set_pipeline(pipeline);
    pass.set_bind_group(1, &part.material, &[]);
    pass.set_vertex_buffer(0, part.vertex.slice(..));
    pass.set_index_buffer(part.index.slice(..), wgpu::IndexFormat::Uint32);
    for (slice, n) in instances.pieces(run.first, run.count) {
        pass.set_vertex_buffer(1, slice);
        for &base in bases {
            pass.draw_indexed(0..part.index_count, base, 0..n);
            stats.draw_calls += 1;
        }
    }
}

/// What the polygon passes draw: the terrain and the species, with this frame's instances.
pub(crate) struct Geometry<'a> {
    pub(crate) terrain: &'a Part,
    pub(crate) species: &'a [crate::species_gpu::SpeciesGpu],
    pub(crate) instances: &'a InstanceChunks<GpuInstance>,
    pub(crate) runs: &'a [crate::instances::SpeciesRuns],
}

impl<'a> Geometry<'a> {
    /// Every polygon draw of the view, in the lighting pass's order: the terrain, the
    /// full-polygon plants' parts, then mixed plants' stems.
    pub(crate) fn view_draws(&self) -> impl Iterator<Item = (&'a Part, Run)> + '_ {
        let terrain = std::iter::once((self.terrain, crate::instances::TERRAIN));
        let full = self
            .species
            .iter()
            .zip(self.runs)
            .filter(|(_, r)| r.visible.count > 0)
            .flat_map(|(sp, r)| sp.parts.iter().map(move |p| (p, r.visible)));
        let mixed = self
            .species
            .iter()
            .zip(self.runs)
            .filter(|(_, r)| r.mixed.count > 0)
            .flat_map(|(sp, r)| sp.stems().map(move |p| (p, r.mixed)));
        terrain.chain(full).chain(mixed)
    }
}
