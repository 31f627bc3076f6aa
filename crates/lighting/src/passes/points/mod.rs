//! Points and lines of the level of detail, drawn as camera-facing quads in the lighting
//! pass and in the shadow pass as triangles (points) and quads (lines) facing the sun. Each draw selects a prefix of a randomly
//! ordered set per instance, so no primitive is uploaded per frame; only the instances are.

mod batch;
pub(crate) mod sets;

use glam::Vec3;
use sylva_plants::Optics;
use sylva_plants::lod_sets::LodSets;
use sylva_population::FrameDraws;

use self::batch::{BatchCounts, DrawSet, LodDraw, PixelPoints};
use self::sets::LodSetsGpu;
use super::{SHADOW_BIAS, depth_state};
use crate::gpu_types::{GpuLodInstance, GpuPoint};
use crate::instances::InstanceChunks;
use crate::layouts::BindLayouts;
use crate::settings::{FrameSettings, FrameStats};
use crate::shaders;
use crate::species_gpu::ModelConsts;
use crate::targets::LitTarget;

/// The point and line pipelines, sets and this frame's draws.
pub(crate) struct PointsPass {
    points_scene: wgpu::RenderPipeline,
    /// View points that take the least size, as one-pixel point primitives.
    points_pixels: Option<wgpu::RenderPipeline>,
    lines_scene: wgpu::RenderPipeline,
    points_shadow: wgpu::RenderPipeline,
    lines_shadow: wgpu::RenderPipeline,
    pub(crate) sets: LodSetsGpu,
    instances: InstanceChunks<GpuLodInstance>,
    frame: u64,
    main_draws: Vec<LodDraw>,
    /// Per cascade drawn this frame.
    shadow_draws: Vec<Vec<LodDraw>>,
    /// Indices of quads (4 vertices, 2 triangles each), for the longest prefix drawn so far.
    quads: wgpu::Buffer,
    quad_capacity: u32,
    /// Quads as 4 indexed vertices (`false`: 6 unindexed, each shared corner shaded twice).
    indexed: bool,
}

/// An index buffer of `n` quads: (4k, 4k+1, 4k+2), (4k, 4k+2, 4k+3).
fn quad_indices(device: &wgpu::Device, n: u32) -> wgpu::Buffer {
    let indices: Vec<u32> = (0..n.max(1)).flat_map(|k| [0, 1, 2, 0, 2, 3].map(|i| 4 * k + i)).collect();
    wgpu::util::DeviceExt::create_buffer_init(
        device,
        &wgpu::util::BufferInitDescriptor {
            label: Some("quad indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        },
    )
}

/// What this frame's point and line draws hold, per pass.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PointCounts {
    pub(crate) main: BatchCounts,
    pub(crate) shadow: BatchCounts,
}

impl PointsPass {
    pub(crate) fn new(
        device: &wgpu::Device,
        layouts: &BindLayouts,
        lit: LitTarget,
        sets: &[(Option<&LodSets>, Optics, ModelConsts)],
        (indexed, vertex_shaded, pixels): (bool, bool, bool),
    ) -> Self {
        let samples = lit.samples;
        let module = shaders::POINTS.module(device);
        #[allow(non_upper_case_globals)]
        const Triangles: wgpu::PrimitiveTopology = wgpu::PrimitiveTopology::TriangleList;
        let scene_layout = layouts.pipeline(device, "lod", true, Some(&layouts.lod_set));
        // The shadow pass cannot bind the map it writes: its entry points use only the uniform.
        let shadow_layout = layouts.pipeline(device, "lod shadow", false, Some(&layouts.lod_set));
        let buffers = [Some(GpuLodInstance::layout(wgpu::VertexStepMode::Instance))];
        let targets = lit.targets(lit.format.into());
        let constants = [
            ("QUAD_VERTICES", if indexed { 4.0 } else { 6.0 }),
            ("VERTEX_SHADED", if vertex_shaded { 1.0 } else { 0.0 }),
        ];
        let options = wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() };
        // Points are drawn as one triangle each (see `CORNERS3` in points.wgsl): in the view
        // about the disc the fragment stage keeps, so the pixels are the quad's; lines stay
        // quads. (The shadow entry point ignores VERTEX_SHADED.)
        let tri_constants = [("QUAD_VERTICES", 3.0), constants[1]];
        let tri_options = wgpu::PipelineCompilationOptions { constants: &tri_constants, ..Default::default() };
        let pipeline = |vs: &str, shadow: bool, topology: wgpu::PrimitiveTopology| {
            let options = if vs.starts_with("vs_points") { tri_options.clone() } else { options.clone() };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(vs),
                layout: Some(if shadow { &shadow_layout } else { &scene_layout }),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: options.clone(),
                    buffers: &buffers,
                },
                primitive: wgpu::PrimitiveState { topology, cull_mode: None, ..Default::default() },
                depth_stencil: Some(depth_state(
                    true,
                    wgpu::CompareFunction::Less,
                    if shadow { SHADOW_BIAS } else { Default::default() },
                )),
                // The shadow map has one sample; the frame `samples`.
                multisample: super::multisample(if shadow { 1 } else { samples }, false),
                fragment: (!shadow).then(|| wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_lod"),
                    compilation_options: options.clone(),
                    targets: &targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        Self {
            points_scene: pipeline("vs_points", false, Triangles),
            points_pixels: pixels.then(|| pipeline("vs_points_pixel", false, wgpu::PrimitiveTopology::PointList)),
            lines_scene: pipeline("vs_lines", false, Triangles),
            points_shadow: pipeline("vs_points_shadow", true, Triangles),
            lines_shadow: pipeline("vs_lines_shadow", true, Triangles),
            sets: LodSetsGpu::new(device, &layouts.lod_set, sets),
            instances: InstanceChunks::new(device, "lod instances"),
            frame: 0,
            main_draws: Vec::new(),
            shadow_draws: Vec::new(),
            quads: quad_indices(device, 1024),
            quad_capacity: 1024,
            indexed,
        }
    }

    /// Uploads a far cell's merged points (positions relative to `origin`).
    pub(crate) fn upload_cell(&mut self, device: &wgpu::Device, cell: u32, origin: Vec3, points: &[GpuPoint]) {
        self.sets.upload_cell(device, cell, origin, points, self.frame);
    }

    /// Sets the instances per buffer (tests of the split).
    pub(crate) fn set_instance_chunk(&mut self, n: u64) {
        self.instances.set_per_chunk(n);
    }

    /// Builds and uploads this frame's draws for the view (whose pixels span `pixel_angle`
    /// radians) and the shadow casters of each cascade drawn, and the sets' materials for
    /// its settings.
    pub(crate) fn prepare(
        &mut self,
        gpu: (&wgpu::Device, &wgpu::Queue),
        (settings, pixel_angle): (&FrameSettings, f32),
        visible: &FrameDraws,
        casters: &[&FrameDraws],
    ) -> PointCounts {
        let (device, queue) = gpu;
        let eye = settings.camera.eye;
        self.frame += 1;
        self.sets.update(queue, settings);
        let mut data = Vec::new();
        let mut main = Vec::new();
        let pixels = self.points_pixels.as_ref().map(|_| PixelPoints { pixel_angle });
        let mut shadow = Vec::with_capacity(casters.len());
        let mut counts = PointCounts {
            main: batch::collect(&mut self.sets, visible, (eye, pixels), Some(self.frame), &mut data, &mut main),
            ..Default::default()
        };
        for c in casters {
            let mut draws = Vec::new();
            let n = batch::collect(&mut self.sets, c, (eye, None), None, &mut data, &mut draws);
            (counts.shadow.points, counts.shadow.lines) =
                (counts.shadow.points + n.points, counts.shadow.lines + n.lines);
            shadow.push(draws);
        }
        self.instances.write(device, queue, &data);
        let longest = main.iter().chain(shadow.iter().flatten()).map(|d| d.max_prefix).max().unwrap_or(0);
        if longest > self.quad_capacity {
            self.quad_capacity = longest.next_power_of_two();
            self.quads = quad_indices(device, self.quad_capacity);
        }
        (self.main_draws, self.shadow_draws) = (main, shadow);
        counts
    }

    /// Records the lighting-pass draws (frame group 0 must hold the scene bindings).
    pub(crate) fn record_main(&self, pass: &mut wgpu::RenderPass, stats: &mut FrameStats) {
        self.record(pass, &self.main_draws, false, stats);
    }

    /// Records the draws of slot `slot`'s shadow pass (frame group 0 must hold the basic
    /// bindings of its cascade).
    pub(crate) fn record_shadow(&self, pass: &mut wgpu::RenderPass, slot: usize, stats: &mut FrameStats) {
        if let Some(d) = self.shadow_draws.get(slot) {
            self.record(pass, d, true, stats);
        }
    }

    fn record(&self, pass: &mut wgpu::RenderPass, draws: &[LodDraw], shadow: bool, stats: &mut FrameStats) {
        for d in draws {
            let set = match d.set {
                DrawSet::Species(si, kind) => self.sets.species.get(si).and_then(|s| s.get(kind)),
                DrawSet::Cell(c) => self.sets.cell(c),
            };
            let Some(set) = set else { continue };
            let pipeline = match (d.is_lines(), shadow) {
                (false, false) if d.pixels => match &self.points_pixels {
                    Some(p) => p,
                    None => continue,
                },
                (false, false) => &self.points_scene,
                (true, false) => &self.lines_scene,
                (false, true) => &self.points_shadow,
                (true, true) => &self.lines_shadow,
            };
            pass.set_pipeline(pipeline);
            pass.set_bind_group(1, &set.bind, &[]);
            if self.indexed {
                pass.set_index_buffer(self.quads.slice(..), wgpu::IndexFormat::Uint32);
            }
            // Points are single triangles, unindexed; lines quads.
            let tri = !d.is_lines();
            for (slice, n) in self.instances.pieces(d.first, d.count) {
                pass.set_vertex_buffer(0, slice);
                if d.pixels {
                    pass.draw(0..d.max_prefix, 0..n);
                } else if tri {
                    pass.draw(0..d.max_prefix * 3, 0..n);
                } else if self.indexed {
                    pass.draw_indexed(0..d.max_prefix * 6, 0, 0..n);
                } else {
                    pass.draw(0..d.max_prefix * 6, 0..n);
                }
                stats.draw_calls += 1;
            }
        }
    }
}
