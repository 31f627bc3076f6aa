//! Point and line sets on the GPU: each species' sets live in storage buffers once, and far
//! cells' merged point sets are uploaded when first seen (least recently drawn go first).

use std::collections::HashMap;

use glam::Vec3;
use sylva_plants::Optics;
use sylva_plants::lod_sets::{LodLine, LodSets};
use wgpu::util::DeviceExt;

use sylva_population::{PointChunk, chunk_points};

use crate::gpu_types::{GpuLine, GpuPoint, MaterialUniform, pack_rgb};
use crate::settings::FrameSettings;
use crate::species_gpu::ModelConsts;

/// Most far cells kept on the GPU.
const MAX_CELLS: usize = 4096;
/// Most bytes of far cells' points kept on the GPU: a walk's view draws a few hundred cells
/// (a streamed forest's near cells of 4,000 points and far-field nodes of 1,024, 25 MB), and
/// the cells it left behind go first once this is passed (a software adapter's buffers are
/// the process's memory).
const MAX_CELL_BYTES: usize = 64 << 20;

fn gpu_line(l: &LodLine) -> GpuLine {
    GpuLine { a: l.a, width: l.width, b: l.b, color: pack_rgb(l.color) }
}

/// One bound set: its bind group, length and material.
pub(crate) struct SetGpu {
    pub(crate) bind: wgpu::BindGroup,
    pub(crate) len: u32,
    /// Side of its points' quads in model space, before an instance's scales (0: lines, or
    /// a far cell's merged points, whose sizes vary).
    pub(crate) point_size: f32,
    material: Option<SetMaterial>,
}

/// A species set's material uniform, rewritten when a frame's falloff or shift changes it.
struct SetMaterial {
    buffer: wgpu::Buffer,
    uniform: MaterialUniform,
    optics: Optics,
}

/// Which set of a species.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub(crate) enum SetKind {
    Organ,
    Stem,
    Lines,
}

/// A species' three sets (absent when empty).
pub(crate) struct SpeciesSets {
    /// Its leaf points, then their chunked copy (`organ_chunks`' runs after the set's length).
    organ: Option<SetGpu>,
    /// The chunks of the leaf points ([`sylva_population::chunk_points`]).
    pub(crate) organ_chunks: Vec<PointChunk>,
    stem: Option<SetGpu>,
    lines: Option<SetGpu>,
}

impl SpeciesSets {
    pub(crate) fn get(&self, kind: SetKind) -> Option<&SetGpu> {
        match kind {
            SetKind::Organ => self.organ.as_ref(),
            SetKind::Stem => self.stem.as_ref(),
            SetKind::Lines => self.lines.as_ref(),
        }
    }

    /// Length of a set (0 when absent).
    pub(crate) fn len(&self, kind: SetKind) -> u32 {
        self.get(kind).map_or(0, |s| s.len)
    }
}

struct CellGpu {
    set: SetGpu,
    origin: Vec3,
    last_used: u64,
    /// Bytes of its points.
    bytes: usize,
}

/// Every species' sets and the far cells.
pub(crate) struct LodSetsGpu {
    layout: wgpu::BindGroupLayout,
    pub(crate) species: Vec<SpeciesSets>,
    dummy: wgpu::Buffer,
    cell_material: wgpu::Buffer,
    cells: HashMap<u32, CellGpu>,
    /// Bytes of the cells' points.
    cell_bytes: usize,
}

impl LodSetsGpu {
    /// Uploads the sets of each species (`None`: drawn with polygons only).
    pub(crate) fn new(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        sets: &[(Option<&LodSets>, Optics, ModelConsts)],
    ) -> Self {
        let dummy = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lod dummy"),
            size: 32,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let init = |label: &str, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
        };
        let make_set = |bytes: &[u8],
                        (len, point_size): (usize, f32),
                        is_lines: bool,
                        material: MaterialUniform,
                        optics: Optics,
                        label: &str| {
            if len == 0 {
                return None;
            }
            let data = init(label, bytes, wgpu::BufferUsages::STORAGE);
            let mat =
                init(label, bytemuck::bytes_of(&material), wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST);
            let (pts, lns) = if is_lines { (&dummy, &data) } else { (&data, &dummy) };
            let bind = bind(device, layout, &mat, pts, lns, label);
            Some(SetGpu {
                bind,
                len: len as u32,
                point_size,
                material: Some(SetMaterial { buffer: mat, uniform: material, optics }),
            })
        };
        let species = sets
            .iter()
            .map(|(s, optics, consts)| {
                let Some(s) = s else {
                    return SpeciesSets { organ: None, organ_chunks: Vec::new(), stem: None, lines: None };
                };
                let mut organ: Vec<GpuPoint> =
                    s.organ_points.iter().map(|p| GpuPoint::from_sample(p, s.organ_point_size)).collect();
                let (order, organ_chunks) = chunk_points(&s.organ_positions());
                let chunked: Vec<GpuPoint> = order.iter().map(|&i| organ[i as usize]).collect();
                organ.extend(chunked);
                let stem: Vec<GpuPoint> =
                    s.stem_points.iter().map(|p| GpuPoint::from_sample(p, s.stem_point_size)).collect();
                let lines: Vec<GpuLine> = s.lines.iter().map(gpu_line).collect();
                let shaped = |organ| MaterialUniform {
                    knee: consts.knee,
                    stem: consts.stem,
                    ..MaterialUniform::lod_set(Some(optics), organ)
                };
                let (organ_mat, plain_mat) = (shaped(true), shaped(false));
                SpeciesSets {
                    organ: make_set(
                        bytemuck::cast_slice(&organ),
                        (s.organ_points.len(), s.organ_point_size),
                        false,
                        organ_mat,
                        *optics,
                        "organ points",
                    ),
                    organ_chunks,
                    stem: make_set(
                        bytemuck::cast_slice(&stem),
                        (stem.len(), s.stem_point_size),
                        false,
                        plain_mat,
                        *optics,
                        "stem points",
                    ),
                    lines: make_set(
                        bytemuck::cast_slice(&lines),
                        (lines.len(), 0.0),
                        true,
                        plain_mat,
                        *optics,
                        "lines",
                    ),
                }
            })
            .collect();
        let cell_material = init(
            "cell material",
            bytemuck::bytes_of(&MaterialUniform::lod_set(None, true)),
            wgpu::BufferUsages::UNIFORM,
        );
        Self { layout: layout.clone(), species, dummy, cell_material, cells: HashMap::new(), cell_bytes: 0 }
    }

    /// Applies a frame's falloff override and shift to the species sets' materials (far
    /// cells have no crown, so no falloff; they keep the default shift).
    pub(crate) fn update(&mut self, queue: &wgpu::Queue, settings: &FrameSettings) {
        let sets = self.species.iter_mut().flat_map(|s| [&mut s.organ, &mut s.stem, &mut s.lines]);
        for m in sets.flatten().filter_map(|s| s.material.as_mut()) {
            let u = m.uniform.for_frame(Some(&m.optics), settings);
            if u != m.uniform {
                m.uniform = u;
                queue.write_buffer(&m.buffer, 0, bytemuck::bytes_of(&u));
            }
        }
    }

    /// Whether a far cell's merged set is on the GPU.
    pub(crate) fn has_cell(&self, cell: u32) -> bool {
        self.cells.contains_key(&cell)
    }

    /// Uploads a far cell's merged points (positions relative to `origin`).
    pub(crate) fn upload_cell(
        &mut self,
        device: &wgpu::Device,
        cell: u32,
        origin: Vec3,
        points: &[GpuPoint],
        frame: u64,
    ) {
        if points.is_empty() {
            return;
        }
        let bytes = std::mem::size_of_val(points);
        // Least recently drawn first, never one drawn in the last frame (this frame's are
        // marked after the uploads): past the budget then, rather than uploading every frame.
        while self.cells.len() >= MAX_CELLS || self.cell_bytes + bytes > MAX_CELL_BYTES {
            let Some((&old, c)) = self.cells.iter().min_by_key(|(_, c)| c.last_used) else { break };
            if c.last_used + 1 >= frame && self.cells.len() < MAX_CELLS {
                break;
            }
            self.forget_cell(old);
        }
        let data = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("cell points"),
            contents: bytemuck::cast_slice(points),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let bind = bind(device, &self.layout, &self.cell_material, &data, &self.dummy, "cell");
        let set = SetGpu { bind, len: points.len() as u32, point_size: 0.0, material: None };
        self.cell_bytes += bytes;
        if let Some(old) = self.cells.insert(cell, CellGpu { set, origin, last_used: frame, bytes }) {
            self.cell_bytes -= old.bytes;
        }
    }

    /// Drops a cell's merged set (its plants changed); it is built again when next seen.
    pub(crate) fn forget_cell(&mut self, cell: u32) {
        if let Some(c) = self.cells.remove(&cell) {
            self.cell_bytes -= c.bytes;
        }
    }

    /// A cell's set and origin, marked as used in `frame`.
    pub(crate) fn use_cell(&mut self, cell: u32, frame: u64) -> Option<(u32, Vec3)> {
        let c = self.cells.get_mut(&cell)?;
        c.last_used = frame;
        Some((c.set.len, c.origin))
    }

    /// A cell's set.
    pub(crate) fn cell(&self, cell: u32) -> Option<&SetGpu> {
        self.cells.get(&cell).map(|c| &c.set)
    }
}

fn bind(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    material: &wgpu::Buffer,
    points: &wgpu::Buffer,
    lines: &wgpu::Buffer,
    label: &str,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: material.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: points.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: lines.as_entire_binding() },
        ],
    })
}
