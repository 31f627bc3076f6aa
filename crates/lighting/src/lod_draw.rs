//! GPU side of the level of detail: each species' point and line sets live in storage
//! buffers once; a draw selects a prefix per instance, so no primitive is uploaded per frame.
//! Instances are bucketed by prefix length (one bucket per octave) so a draw's vertex count
//! fits all of its instances closely.

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use sylva_plants::lod_sets::{LodLine, LodPoint, LodSets};
use sylva_population::{FrameDraws, Instance, Representation};
use wgpu::util::DeviceExt;

/// A point as the shaders read it (32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Debug, PartialEq)]
pub struct GpuPoint {
    /// Position (model space, or relative to the cell origin for cells).
    pub position: [f32; 3],
    /// Quad side in metres when the whole set is drawn.
    pub size: f32,
    /// Unit normal.
    pub normal: [f32; 3],
    /// sRGB colour, RGBA8 packed little-endian.
    pub color: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuLine {
    a: [f32; 3],
    width: f32,
    b: [f32; 3],
    color: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuLodInstance {
    model: [[f32; 4]; 4],
    sphere: [f32; 4],
    counts: [u32; 4],
    scale: [f32; 4],
}

const LOD_INSTANCE_SIZE: u64 = std::mem::size_of::<GpuLodInstance>() as u64;

/// Packs an sRGB colour.
pub fn pack_rgb(c: [u8; 3]) -> u32 {
    u32::from_le_bytes([c[0], c[1], c[2], 255])
}

/// The GPU point of a sample, with the quad size its share of the set stands for.
pub fn gpu_point(p: &LodPoint, size: f32) -> GpuPoint {
    GpuPoint { position: p.position, size, normal: p.normal, color: pack_rgb(p.color) }
}

fn gpu_line(l: &LodLine) -> GpuLine {
    GpuLine { a: l.a, width: l.width, b: l.b, color: pack_rgb(l.color) }
}

struct SetGpu {
    bind: wgpu::BindGroup,
    len: u32,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
enum SetKind {
    Organ,
    Stem,
    Lines,
}

struct SpeciesSets {
    organ: Option<SetGpu>,
    stem: Option<SetGpu>,
    lines: Option<SetGpu>,
}

struct CellGpu {
    set: SetGpu,
    origin: Vec3,
    last_used: u64,
}

/// One draw: a run of instances of one set with one vertex count.
struct LodDraw {
    species: Option<usize>,
    cell: Option<u32>,
    kind: SetKind,
    first: u64,
    count: u32,
    max_prefix: u32,
}

/// Counts of what a frame drew from points and lines.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LodStats {
    /// Points drawn (prefix lengths summed).
    pub points: u64,
    /// Lines drawn.
    pub lines: u64,
    /// Draw calls.
    pub draw_calls: u32,
}

/// Most far cells kept on the GPU; the least recently drawn go first.
const MAX_CELLS: usize = 4096;

pub(crate) struct LodGpu {
    layout: wgpu::BindGroupLayout,
    points_scene: wgpu::RenderPipeline,
    lines_scene: wgpu::RenderPipeline,
    points_shadow: wgpu::RenderPipeline,
    lines_shadow: wgpu::RenderPipeline,
    species: Vec<SpeciesSets>,
    dummy: wgpu::Buffer,
    cell_material: wgpu::Buffer,
    cells: HashMap<u32, CellGpu>,
    frame: u64,
    instances: wgpu::Buffer,
    capacity: u64,
    main_draws: Vec<LodDraw>,
    shadow_draws: Vec<LodDraw>,
}

fn lod_layouts() -> wgpu::VertexBufferLayout<'static> {
    const A: [wgpu::VertexAttribute; 7] = wgpu::vertex_attr_array![
        3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4, 8 => Uint32x4, 9 => Float32x4
    ];
    wgpu::VertexBufferLayout {
        array_stride: LOD_INSTANCE_SIZE,
        step_mode: wgpu::VertexStepMode::Instance,
        attributes: &A,
    }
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

impl LodGpu {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        device: &wgpu::Device,
        frame_scene: &wgpu::BindGroupLayout,
        frame_basic: &wgpu::BindGroupLayout,
        depth_format: wgpu::TextureFormat,
        color_format: wgpu::TextureFormat,
        material_uniform: impl Fn(usize, bool) -> Vec<u8>,
        sets: &[Option<&LodSets>],
        uniform_entry: wgpu::BindGroupLayoutEntry,
    ) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lod set"),
            entries: &[uniform_entry, storage_entry(1), storage_entry(2)],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("points.wgsl"),
            source: wgpu::ShaderSource::Wgsl(crate::shaders::POINTS.into()),
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lod"),
            bind_group_layouts: &[Some(frame_scene), Some(&layout)],
            immediate_size: 0,
        });
        // The shadow pass cannot bind the map it writes: its entry points use only the uniform.
        let pl_shadow = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lod shadow"),
            bind_group_layouts: &[Some(frame_basic), Some(&layout)],
            immediate_size: 0,
        });
        let buffers = [Some(lod_layouts())];
        let targets = [Some(wgpu::ColorTargetState::from(color_format))];
        let make = |vs: &str, shadow: bool| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(vs),
                layout: Some(if shadow { &pl_shadow } else { &pl }),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &buffers,
                },
                primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: depth_format,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: if shadow {
                        wgpu::DepthBiasState { constant: 1, slope_scale: 1.5, clamp: 0.0 }
                    } else {
                        Default::default()
                    },
                }),
                multisample: Default::default(),
                fragment: (!shadow).then(|| wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_lod"),
                    compilation_options: Default::default(),
                    targets: &targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let dummy = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lod dummy"),
            size: 32,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let make_set = |bytes: &[u8], len: usize, is_lines: bool, material: &[u8], label: &str| -> Option<SetGpu> {
            if len == 0 {
                return None;
            }
            let data = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::STORAGE,
            });
            let mat = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: material,
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let (pts, lns) = if is_lines { (&dummy, &data) } else { (&data, &dummy) };
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: mat.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: pts.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: lns.as_entire_binding() },
                ],
            });
            Some(SetGpu { bind, len: len as u32 })
        };
        let mut species = Vec::new();
        for (i, s) in sets.iter().enumerate() {
            let Some(s) = s else {
                species.push(SpeciesSets { organ: None, stem: None, lines: None });
                continue;
            };
            let organ: Vec<GpuPoint> = s.organ_points.iter().map(|p| gpu_point(p, s.organ_point_size)).collect();
            let stem: Vec<GpuPoint> = s.stem_points.iter().map(|p| gpu_point(p, s.stem_point_size)).collect();
            let lines: Vec<GpuLine> = s.lines.iter().map(gpu_line).collect();
            species.push(SpeciesSets {
                organ: make_set(
                    bytemuck::cast_slice(&organ),
                    organ.len(),
                    false,
                    &material_uniform(i, true),
                    "organ points",
                ),
                stem: make_set(
                    bytemuck::cast_slice(&stem),
                    stem.len(),
                    false,
                    &material_uniform(i, false),
                    "stem points",
                ),
                lines: make_set(bytemuck::cast_slice(&lines), lines.len(), true, &material_uniform(i, false), "lines"),
            });
        }
        let cell_material = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("cell material"),
            contents: &material_uniform(usize::MAX, true),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let capacity = 1024;
        let instances = Self::instance_buffer(device, capacity);
        Self {
            points_scene: make("vs_points", false),
            lines_scene: make("vs_lines", false),
            points_shadow: make("vs_points_shadow", true),
            lines_shadow: make("vs_lines_shadow", true),
            layout,
            species,
            dummy,
            cell_material,
            cells: HashMap::new(),
            frame: 0,
            instances,
            capacity,
            main_draws: Vec::new(),
            shadow_draws: Vec::new(),
        }
    }

    fn instance_buffer(device: &wgpu::Device, capacity: u64) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lod instances"),
            size: capacity * LOD_INSTANCE_SIZE,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Whether a far cell's merged set is on the GPU.
    pub(crate) fn has_cell(&self, cell: u32) -> bool {
        self.cells.contains_key(&cell)
    }

    /// Uploads a far cell's merged points (positions relative to `origin`).
    pub(crate) fn upload_cell(&mut self, device: &wgpu::Device, cell: u32, origin: Vec3, points: &[GpuPoint]) {
        if points.is_empty() {
            return;
        }
        if self.cells.len() >= MAX_CELLS
            && let Some((&old, _)) = self.cells.iter().min_by_key(|(_, c)| c.last_used)
        {
            self.cells.remove(&old);
        }
        let data = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("cell points"),
            contents: bytemuck::cast_slice(points),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cell"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.cell_material.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: data.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: self.dummy.as_entire_binding() },
            ],
        });
        self.cells
            .insert(cell, CellGpu { set: SetGpu { bind, len: points.len() as u32 }, origin, last_used: self.frame });
    }

    fn set(&self, d: &LodDraw) -> Option<&SetGpu> {
        if let Some(c) = d.cell {
            return self.cells.get(&c).map(|c| &c.set);
        }
        let s = self.species.get(d.species?)?;
        match d.kind {
            SetKind::Organ => s.organ.as_ref(),
            SetKind::Stem => s.stem.as_ref(),
            SetKind::Lines => s.lines.as_ref(),
        }
    }

    /// Builds this frame's instance data and draw lists for the view and the shadow casters.
    pub(crate) fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        visible: &FrameDraws,
        casters: Option<&FrameDraws>,
        eye: Vec3,
    ) -> LodStats {
        self.frame += 1;
        let mut data: Vec<GpuLodInstance> = Vec::new();
        let mut stats = LodStats::default();
        let mut main = Vec::new();
        self.collect(visible, eye, &mut data, &mut main, &mut stats, true);
        let mut shadow = Vec::new();
        if let Some(c) = casters {
            self.collect(c, eye, &mut data, &mut shadow, &mut LodStats::default(), false);
        }
        if data.len() as u64 > self.capacity {
            self.capacity = (data.len() as u64).next_power_of_two();
            self.instances = Self::instance_buffer(device, self.capacity);
        }
        queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&data));
        stats.draw_calls = main.len() as u32;
        self.main_draws = main;
        self.shadow_draws = shadow;
        stats
    }

    fn collect(
        &mut self,
        draws: &FrameDraws,
        eye: Vec3,
        data: &mut Vec<GpuLodInstance>,
        out: &mut Vec<LodDraw>,
        stats: &mut LodStats,
        with_cells: bool,
    ) {
        for (si, sd) in draws.species.iter().enumerate() {
            let Some(sets) = self.species.get(si) else { continue };
            // A fixed order of sets keeps frames deterministic.
            let mut entries: [(SetKind, Vec<(u32, &Instance)>); 3] =
                [(SetKind::Organ, Vec::new()), (SetKind::Stem, Vec::new()), (SetKind::Lines, Vec::new())];
            for rep in [Representation::Mixed, Representation::LinesPoints, Representation::Points] {
                for inst in sd.list(rep) {
                    let c = inst.counts;
                    entries[0].1.push((c.organ_points, inst));
                    if rep == Representation::LinesPoints {
                        entries[2].1.push((c.lines, inst));
                    }
                    if rep == Representation::Points {
                        entries[1].1.push((c.stem_points, inst));
                    }
                }
            }
            for (kind, mut list) in entries {
                let len = match kind {
                    SetKind::Organ => sets.organ.as_ref().map_or(0, |s| s.len),
                    SetKind::Stem => sets.stem.as_ref().map_or(0, |s| s.len),
                    SetKind::Lines => sets.lines.as_ref().map_or(0, |s| s.len),
                };
                if len == 0 {
                    continue;
                }
                list.retain(|(n, _)| *n > 0);
                // Stable: equal counts keep the population's order.
                list.sort_by_key(|(n, _)| std::cmp::Reverse(*n));
                let mut i = 0;
                while i < list.len() {
                    let max = list[i].0.min(len);
                    let octave = 32 - max.leading_zeros();
                    let first = data.len() as u64;
                    while i < list.len() && 32 - list[i].0.min(len).leading_zeros() == octave {
                        let (n, inst) = list[i];
                        let n = n.min(len);
                        let c = inst.sphere.center - eye;
                        data.push(GpuLodInstance {
                            model: inst.transform.matrix_relative(eye).to_cols_array_2d(),
                            sphere: [c.x, c.y, c.z, 2.0 * inst.sphere.radius],
                            counts: [n, 0, (kind == SetKind::Organ) as u32, 0],
                            scale: [if kind == SetKind::Lines { 1.0 } else { inst.point_scale }, 0.0, 0.0, 0.0],
                        });
                        if kind == SetKind::Lines {
                            stats.lines += n as u64;
                        } else {
                            stats.points += n as u64;
                        }
                        i += 1;
                    }
                    out.push(LodDraw {
                        species: Some(si),
                        cell: None,
                        kind,
                        first,
                        count: (data.len() as u64 - first) as u32,
                        max_prefix: max,
                    });
                }
            }
        }
        if with_cells {
            for cd in &draws.cells {
                let Some(cell) = self.cells.get_mut(&cd.cell) else { continue };
                cell.last_used = self.frame;
                let n = cd.count.min(cell.set.len);
                let t = cell.origin - eye;
                data.push(GpuLodInstance {
                    model: glam::Mat4::from_translation(t).to_cols_array_2d(),
                    sphere: [t.x, t.y, t.z, 0.0],
                    counts: [n, 0, 1, 0],
                    scale: [cd.point_scale, 0.0, 0.0, 0.0],
                });
                stats.points += n as u64;
                out.push(LodDraw {
                    species: None,
                    cell: Some(cd.cell),
                    kind: SetKind::Organ,
                    first: data.len() as u64 - 1,
                    count: 1,
                    max_prefix: n,
                });
            }
        }
    }

    /// Records the lighting-pass draws (frame bind group 0 must be set).
    pub(crate) fn draw_main(&self, pass: &mut wgpu::RenderPass) {
        self.draw(pass, &self.main_draws, false);
    }

    /// Records the shadow-pass draws (frame bind group 0 must be set, scene layout).
    pub(crate) fn draw_shadow(&self, pass: &mut wgpu::RenderPass) -> u32 {
        self.draw(pass, &self.shadow_draws, true);
        self.shadow_draws.len() as u32
    }

    fn draw(&self, pass: &mut wgpu::RenderPass, draws: &[LodDraw], shadow: bool) {
        for d in draws {
            let Some(set) = self.set(d) else { continue };
            let pipe = match (d.kind == SetKind::Lines, shadow) {
                (false, false) => &self.points_scene,
                (true, false) => &self.lines_scene,
                (false, true) => &self.points_shadow,
                (true, true) => &self.lines_shadow,
            };
            pass.set_pipeline(pipe);
            pass.set_bind_group(1, &set.bind, &[]);
            pass.set_vertex_buffer(
                0,
                self.instances.slice(d.first * LOD_INSTANCE_SIZE..(d.first + d.count as u64) * LOD_INSTANCE_SIZE),
            );
            pass.draw(0..d.max_prefix * 6, 0..d.count);
        }
    }
}
