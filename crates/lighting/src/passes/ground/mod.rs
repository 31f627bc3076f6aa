//! Ground vegetation: a compute pass makes the frame's candidate blades from the tile records
//! of `FrameDraws::ground` and appends those in view to a polygon and a line list (their
//! counts are the instance counts of two indirect draws); then a render pass over the lit
//! frame draws the strips and the lines, depth-tested against the plants and the terrain.

mod readback;
mod records;

use sylva_population::Camera;
use sylva_population::ground::{CoverParams, GroundDraws, TILE_SIZE};

use records::{Grown, entry, gpu_covers, gpu_tile, storage, uniform};

use super::{depth_state, multisample};
use crate::gpu_types::{GpuBlade, GpuDrawArgs, GpuGroundTile, GpuLineBlade, GroundUniform};
use crate::layouts::{BindLayouts, FrameBindings};
use crate::settings::FrameStats;
use crate::shaders;
use crate::targets::{FrameTargets, LitTarget};

/// Candidates per workgroup of the choosing pass (`@workgroup_size` of `cs_select`).
const GROUP: u32 = 64;
/// Workgroups per row of the dispatch (`GROUP_ROW` in `grass_select.wgsl`).
const GROUP_ROW: u32 = 32_768;
/// Vertices of a near blade's strip (`2·(SEGMENTS + 1)` in `grass.wgsl`).
const STRIP_VERTICES: u32 = 10;

/// The ground vegetation's passes and buffers.
pub(crate) struct GroundPass {
    select: wgpu::ComputePipeline,
    finish: wgpu::ComputePipeline,
    select_layout: wgpu::BindGroupLayout,
    draw_layout: wgpu::BindGroupLayout,
    /// Strips and lines drawn opaque, depth written: (strips, lines).
    opaque: (wgpu::RenderPipeline, wgpu::RenderPipeline),
    /// Strips and lines blended by their coverage, depth tested only.
    blended: (wgpu::RenderPipeline, wgpu::RenderPipeline),
    /// Whether this frame's blades carry their coverage.
    coverage: bool,
    uniform: wgpu::Buffer,
    covers: wgpu::Buffer,
    tiles: Grown,
    chunks: Grown,
    polygon_list: Grown,
    line_list: Grown,
    args: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// Bind groups of this frame: choosing, drawing.
    groups: Option<(wgpu::BindGroup, wgpu::BindGroup)>,
    /// The frame uniform, the shadow map and its sampler, for lighting the lines.
    light: (wgpu::Buffer, wgpu::TextureView, wgpu::Sampler),
    /// The atmosphere's aerial volume (in-scattering, transmittance) and its sampler, for the
    /// lines lit in the compute pass.
    aerial: (wgpu::TextureView, wgpu::TextureView, wgpu::Sampler),
    /// Workgroups this frame (0: nothing to draw).
    dispatch: u32,
    /// Most bytes a list may hold on this device (its largest storage binding).
    limit: u64,
    /// This frame's most polygons and lines (the lists' room it asked for).
    bounds: (u64, u64),
}

impl GroundPass {
    /// The passes for a frame target of `target` format and `samples`; the lines are lit with
    /// the frame's uniform buffer and shadow map.
    pub(crate) fn new(
        device: &wgpu::Device,
        layouts: &BindLayouts,
        lit: LitTarget,
        (frame, shadow_map): (&FrameBindings, &wgpu::TextureView),
        atmosphere: &crate::atmosphere::gpu::AtmosphereTables,
        covers: &[CoverParams],
    ) -> Self {
        let (tables, table_sampler) = atmosphere.views();
        use wgpu::BufferUsages as U;
        use wgpu::ShaderStages as S;
        let select_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("grass select"),
            entries: &[
                uniform(0, size_of::<GroundUniform>(), S::COMPUTE),
                storage(1, true, S::COMPUTE),
                storage(2, true, S::COMPUTE),
                storage(3, true, S::COMPUTE),
                storage(4, false, S::COMPUTE),
                storage(5, false, S::COMPUTE),
                storage(6, false, S::COMPUTE),
                uniform(7, size_of::<crate::gpu_types::FrameUniform>(), S::COMPUTE),
                wgpu::BindGroupLayoutEntry {
                    binding: 8,
                    visibility: S::COMPUTE,
                    ty: crate::layouts::shadow_array(),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 9,
                    visibility: S::COMPUTE,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 13,
                    visibility: S::COMPUTE,
                    ty: crate::layouts::table_texture(wgpu::TextureViewDimension::D3),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 14,
                    visibility: S::COMPUTE,
                    ty: crate::layouts::table_texture(wgpu::TextureViewDimension::D3),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 15,
                    visibility: S::COMPUTE,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("grass draw"),
            entries: &[
                storage(0, true, S::VERTEX),
                storage(1, true, S::VERTEX),
                storage(2, true, S::VERTEX),
                uniform(3, size_of::<GroundUniform>(), S::VERTEX_FRAGMENT),
            ],
        });
        let module = shaders::GRASS_SELECT.module(device);
        let compute_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("grass select"),
            bind_group_layouts: &[Some(&select_layout)],
            immediate_size: 0,
        });
        let compute = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&compute_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let draw_module = shaders::GRASS.module(device);
        let layout = layouts.pipeline(device, "grass", true, Some(&draw_layout));
        let (target, samples) = (lit.format, lit.samples);
        let opaque_targets = lit.targets(target.into());
        let blend = wgpu::BlendState {
            color: wgpu::BlendState::ALPHA_BLENDING.color,
            alpha: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::Zero,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
        };
        let blended_targets = lit.targets(wgpu::ColorTargetState {
            format: target,
            blend: Some(blend),
            write_mask: wgpu::ColorWrites::ALL,
        });
        let pipeline = |entry: &str, topology: wgpu::PrimitiveTopology, blended: bool| {
            let targets: &[Option<wgpu::ColorTargetState>] = if blended { &blended_targets } else { &opaque_targets };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(entry),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &draw_module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState { topology, cull_mode: None, ..Default::default() },
                depth_stencil: Some(depth_state(!blended, wgpu::CompareFunction::Less, Default::default())),
                multisample: multisample(samples, false),
                fragment: Some(wgpu::FragmentState {
                    module: &draw_module,
                    entry_point: Some("fs_grass"),
                    compilation_options: Default::default(),
                    targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let table = gpu_covers(covers);
        let covers = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("covers"),
                contents: bytemuck::cast_slice(&table),
                usage: U::STORAGE,
            },
        );
        let limit = device.limits().max_storage_buffer_binding_size;
        let blade = size_of::<GpuBlade>() as u64;
        Self {
            select: compute("cs_select"),
            finish: compute("cs_finish"),
            select_layout,
            draw_layout,
            opaque: (
                pipeline("vs_blade", wgpu::PrimitiveTopology::TriangleStrip, false),
                pipeline("vs_line", wgpu::PrimitiveTopology::LineList, false),
            ),
            blended: (
                pipeline("vs_blade", wgpu::PrimitiveTopology::TriangleStrip, true),
                pipeline("vs_line", wgpu::PrimitiveTopology::LineList, true),
            ),
            coverage: true,
            uniform: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ground frame"),
                size: size_of::<GroundUniform>() as u64,
                usage: U::UNIFORM | U::COPY_DST,
                mapped_at_creation: false,
            }),
            covers,
            tiles: Grown::new(device, "ground tiles", size_of::<GpuGroundTile>() as u64, 256, U::STORAGE | U::COPY_DST),
            chunks: Grown::new(device, "ground chunks", 8, 4096, U::STORAGE | U::COPY_DST),
            polygon_list: Grown::new(device, "blade polygons", blade, 1 << 16, U::STORAGE | U::COPY_SRC),
            line_list: Grown::new(
                device,
                "blade lines",
                size_of::<GpuLineBlade>() as u64,
                1 << 18,
                U::STORAGE | U::COPY_SRC,
            ),
            args: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("grass draws"),
                size: 2 * size_of::<GpuDrawArgs>() as u64,
                usage: U::STORAGE | U::INDIRECT | U::COPY_DST | U::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("grass counts"),
                size: 2 * size_of::<GpuDrawArgs>() as u64,
                usage: U::MAP_READ | U::COPY_DST,
                mapped_at_creation: false,
            }),
            groups: None,
            aerial: (tables.aerial[0].clone(), tables.aerial[1].clone(), table_sampler.clone()),
            light: (
                frame.buffer.clone(),
                shadow_map.clone(),
                device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("grass shadow compare"),
                    mag_filter: wgpu::FilterMode::Linear,
                    min_filter: wgpu::FilterMode::Linear,
                    compare: Some(wgpu::CompareFunction::LessEqual),
                    ..Default::default()
                }),
            ),
            dispatch: 0,
            limit,
            bounds: (0, 0),
        }
    }

    /// Writes this frame's tiles, chunks, constants and zeroed draw counts.
    pub(crate) fn prepare(&mut self, gpu: (&wgpu::Device, &wgpu::Queue), draws: &GroundDraws, camera: &Camera) {
        let (device, queue) = gpu;
        let eye = camera.eye;
        let tiles: Vec<GpuGroundTile> = draws.tiles.iter().map(|t| gpu_tile(&t.tile, t.evaluate, eye)).collect();
        self.coverage = draws.frame.coverage;
        // Blended blades are appended (and drawn) about in the order of their tiles' chunks:
        // far to near, so that blending over the frame composites them back to front.
        // Opaque ones near to far, so that depth tests reject what is hidden.
        let mut order: Vec<usize> = (0..draws.tiles.len()).collect();
        let distance = |i: usize| {
            let o = draws.tiles[i].tile.origin;
            let c = glam::Vec2::new(o.x + 0.5 * TILE_SIZE - eye.x, o.y + 0.5 * TILE_SIZE - eye.z);
            c.length_squared()
        };
        order.sort_by(|&a, &b| distance(a).total_cmp(&distance(b)));
        if self.coverage {
            order.reverse();
        }
        let mut chunks: Vec<[u32; 2]> = Vec::new();
        for i in order {
            let t = &draws.tiles[i];
            chunks.extend((0..t.evaluate.div_ceil(GROUP)).map(|c| [i as u32, c * GROUP]));
        }
        self.dispatch = chunks.len() as u32;
        if chunks.is_empty() {
            return;
        }
        let (polygons, lines) = draws.bounds();
        self.bounds = (polygons, lines);
        let mut grown = self.tiles.reserve(device, tiles.len() as u64, u64::MAX);
        grown |= self.chunks.reserve(device, chunks.len() as u64, u64::MAX);
        grown |= self.polygon_list.reserve(device, polygons, self.limit / self.polygon_list.stride);
        grown |= self.line_list.reserve(device, lines, self.limit / self.line_list.stride);
        if grown || self.groups.is_none() {
            self.groups = Some(self.bind_groups(device));
        }
        queue.write_buffer(&self.tiles.buffer, 0, bytemuck::cast_slice(&tiles));
        queue.write_buffer(&self.chunks.buffer, 0, bytemuck::cast_slice(&chunks));
        let planes =
            sylva_population::Frustum::from_view_projection(camera.projection() * camera.view_rotation()).planes;
        let f = draws.frame;
        let u = GroundUniform {
            planes: planes.map(|p| p.to_array()),
            polygon_distance: f.polygon_distance,
            line_distance: f.line_distance,
            pixel_angle: f.pixel_angle,
            line_px: f.line_px,
            thin: f.thin,
            candidates: f.candidates,
            groups: self.dispatch,
            polygon_capacity: self.polygon_list.capacity as u32,
            line_capacity: self.line_list.capacity as u32,
            coverage: f.coverage as u32,
            _pad1: 0,
            _pad2: 0,
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        let args = [
            GpuDrawArgs { vertex_count: STRIP_VERTICES, instance_count: 0, first_vertex: 0, first_instance: 0 },
            GpuDrawArgs { vertex_count: 0, instance_count: 0, first_vertex: 0, first_instance: 0 },
        ];
        queue.write_buffer(&self.args, 0, bytemuck::cast_slice(&args));
    }

    fn bind_groups(&self, device: &wgpu::Device) -> (wgpu::BindGroup, wgpu::BindGroup) {
        let select = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("grass select"),
            layout: &self.select_layout,
            entries: &[
                entry(0, &self.uniform),
                entry(1, &self.tiles.buffer),
                entry(2, &self.covers),
                entry(3, &self.chunks.buffer),
                entry(4, &self.polygon_list.buffer),
                entry(5, &self.line_list.buffer),
                entry(6, &self.args),
                entry(7, &self.light.0),
                wgpu::BindGroupEntry { binding: 8, resource: wgpu::BindingResource::TextureView(&self.light.1) },
                wgpu::BindGroupEntry { binding: 9, resource: wgpu::BindingResource::Sampler(&self.light.2) },
                wgpu::BindGroupEntry { binding: 13, resource: wgpu::BindingResource::TextureView(&self.aerial.0) },
                wgpu::BindGroupEntry { binding: 14, resource: wgpu::BindingResource::TextureView(&self.aerial.1) },
                wgpu::BindGroupEntry { binding: 15, resource: wgpu::BindingResource::Sampler(&self.aerial.2) },
            ],
        });
        let draw = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("grass draw"),
            layout: &self.draw_layout,
            entries: &[
                entry(0, &self.covers),
                entry(1, &self.polygon_list.buffer),
                entry(2, &self.line_list.buffer),
                entry(3, &self.uniform),
            ],
        });
        (select, draw)
    }

    /// Whether this frame draws any blade.
    pub(crate) fn active(&self) -> bool {
        self.dispatch > 0
    }

    /// Records the choosing pass and the drawing pass (over the lit frame), then copies the
    /// draw counts for [`GroundPass::read_counts`].
    pub(crate) fn record(
        &self,
        enc: &mut wgpu::CommandEncoder,
        targets: &FrameTargets,
        frame: &FrameBindings,
        (select_timestamps, timestamps): (
            Option<wgpu::ComputePassTimestampWrites>,
            Option<wgpu::RenderPassTimestampWrites>,
        ),
        stats: &mut FrameStats,
    ) {
        let Some((select, draw)) = &self.groups else { return };
        if self.dispatch == 0 {
            return;
        }
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("grass select"),
                timestamp_writes: select_timestamps,
            });
            pass.set_pipeline(&self.select);
            pass.set_bind_group(0, select, &[]);
            pass.dispatch_workgroups(self.dispatch.min(GROUP_ROW), self.dispatch.div_ceil(GROUP_ROW), 1);
            pass.set_pipeline(&self.finish);
            pass.dispatch_workgroups(1, 1, 1);
        }
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("ground"),
            color_attachments: &targets.pass_attachments(false),
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: targets.pass_depth_view(),
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &frame.scene, &[]);
        pass.set_bind_group(1, draw, &[]);
        let line_args = size_of::<GpuDrawArgs>() as u64;
        if self.coverage {
            // Far to near: the lines, then the strips in front of them.
            pass.set_pipeline(&self.blended.1);
            pass.draw_indirect(&self.args, line_args);
            pass.set_pipeline(&self.blended.0);
            pass.draw_indirect(&self.args, 0);
        } else {
            pass.set_pipeline(&self.opaque.0);
            pass.draw_indirect(&self.args, 0);
            pass.set_pipeline(&self.opaque.1);
            pass.draw_indirect(&self.args, line_args);
        }
        drop(pass);
        enc.copy_buffer_to_buffer(&self.args, 0, &self.readback, 0, 2 * size_of::<GpuDrawArgs>() as u64);
        stats.draw_calls += 2;
    }
}
