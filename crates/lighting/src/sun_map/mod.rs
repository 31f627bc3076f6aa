//! Direct sun on the ground over many sun positions, for shade maps: each position draws one
//! orthographic map from the sun over the whole scene (through the plants, the product of
//! what every leaf layer lets pass, zero through a stem: the light the ray-traced reference
//! of [`crate::reference`] computes, one ray a texel; the terrain drawn first as depth, so
//! plants behind a hill take no light), then a compute pass adds each ground cell's
//! visibility × the hours the position stands for, where the caller's mask says the terrain
//! itself lets the sun through. The cells' hours stay on the GPU until read.

use glam::{Mat4, Vec3};
use image::RgbaImage;
use sylva_population::{TerrainMesh, Transform, WorldSphere};
use wgpu::util::DeviceExt;

use crate::error::LightingError;
use crate::gpu::Gpu;
use crate::gpu_types::{FrameUniform, GpuInstance, MaterialUniform, SunMapParams};
use crate::instances::{InstanceChunks, Run, TERRAIN};
use crate::layouts::BindLayouts;
use crate::passes::{PolygonPipeline, depth_state, draw_part, polygon_pipeline};
use crate::reference::LEAF_TRANSMITTANCE;
use crate::settings::{FrameStats, SpeciesAsset};
use crate::species_gpu::{MeshData, Part, Samplers, SpeciesGpu};
use crate::targets::DEPTH_FORMAT;

mod cell;
pub use cell::{SUB_SAMPLES, SunCell};

/// Format of the transmittance map (blendable, multiplied into).
const TRANSMIT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// Workgroups a row of the cells' dispatch (the limit of one dimension).
const MAX_GROUPS_PER_ROW: u32 = 65_535;

/// Bytes a cell takes in the largest of its storage buffers (its two vec4).
const CELL_BYTES: u64 = 32;

/// Widest map side, texels (a larger scene takes coarser texels).
pub const MAX_MAP_SIDE: u32 = 8192;

/// What a sun map is drawn over.
pub struct SunMapScene<'a> {
    /// Species in index order.
    pub species: &'a [SpeciesAsset<'a>],
    /// Every plant: its species index, placement and world bounding sphere.
    pub plants: &'a [(usize, Transform, WorldSphere)],
    /// The terrain mesh and the world position of its origin.
    pub terrain: (&'a TerrainMesh, Vec3),
    /// The ground cells (`None`: no ground there, no sun counted).
    pub cells: &'a [Option<SunCell>],
    /// A cell's extent along world x and z, metres: its sun is the mean over
    /// [`SUB_SAMPLES`]² points spread over it.
    pub footprint: glam::Vec2,
    /// Side of a map texel, metres (coarser where the scene needs more than
    /// [`MAX_MAP_SIDE`] texels).
    pub texel: f32,
    /// Where the cells all lie within `.1` metres (across the sun) of world point `.0`: the
    /// map covers that square only (`None`: the whole scene).
    pub window: Option<(Vec3, f32)>,
}

/// The sun maps' GPU state and the cells' accumulated hours.
pub struct SunMapper {
    species: Vec<SpeciesGpu>,
    terrain: Part,
    instances: InstanceChunks<GpuInstance>,
    runs: Vec<Run>,
    /// World position that the GPU's coordinates are relative to.
    eye: Vec3,
    /// Camera-relative box around everything drawn.
    bounds: (Vec3, Vec3),
    /// The map's square: its camera-relative centre and half side.
    window: Option<(Vec3, f32)>,
    frame: (wgpu::Buffer, wgpu::BindGroup),
    depth: wgpu::TextureView,
    transmit: wgpu::TextureView,
    side: u32,
    terrain_pipe: wgpu::RenderPipeline,
    /// Leaf pipelines (plain, masked), then stem pipelines (plain, masked).
    plant_pipes: [wgpu::RenderPipeline; 4],
    compute: wgpu::ComputePipeline,
    params: wgpu::Buffer,
    group: wgpu::BindGroup,
    hours: wgpu::Buffer,
    visibility: wgpu::Buffer,
    terrain_lit: wgpu::Buffer,
    count: u32,
    /// Texel side, metres, as drawn.
    pub texel: f32,
}

fn storage(device: &wgpu::Device, label: &str, contents: &[u8]) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
    })
}

fn map_texture(device: &wgpu::Device, side: u32, format: wgpu::TextureFormat, label: &str) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: side, height: side, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

/// The box (camera-relative to `eye`) around the terrain and every plant's sphere.
fn scene_bounds(scene: &SunMapScene, eye: Vec3) -> (Vec3, Vec3) {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let (mesh, origin) = scene.terrain;
    for p in &mesh.positions {
        let q = Vec3::from(*p) + origin - eye;
        lo = lo.min(q);
        hi = hi.max(q);
    }
    for (_, _, s) in scene.plants {
        lo = lo.min(s.center - eye - Vec3::splat(s.radius));
        hi = hi.max(s.center - eye + Vec3::splat(s.radius));
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (Vec3::splat(-1.0), Vec3::ONE);
    }
    (lo, hi)
}

impl SunMapper {
    /// Uploads the scene's species, plants, terrain and cells.
    pub fn new(gpu: &Gpu, scene: &SunMapScene) -> Result<Self, LightingError> {
        let (device, queue) = (&gpu.device, &gpu.queue);
        let count = u32::try_from(scene.cells.len())
            .map_err(|_| LightingError::Invalid(format!("{} cells: too many for one map", scene.cells.len())))?;
        let limit = device.limits().max_storage_buffer_binding_size;
        if count as u64 * CELL_BYTES > limit {
            return Err(LightingError::Invalid(format!(
                "{count} cells: more than this adapter's storage buffers hold ({} cells); choose coarser cells",
                limit / CELL_BYTES
            )));
        }
        if !(scene.texel.is_finite() && scene.texel > 0.0) {
            return Err(LightingError::Invalid(format!("sun map texel {} m: must be positive", scene.texel)));
        }
        let (mesh, origin) = scene.terrain;
        let eye = {
            let (lo, hi) = scene_bounds(scene, Vec3::ZERO);
            (lo + hi) * 0.5
        };
        let bounds = scene_bounds(scene, eye);
        let layouts = BindLayouts::new(device);
        let samplers = Samplers::new(device, false);
        let species = (scene.species.iter().enumerate())
            .map(|(i, s)| SpeciesGpu::new((device, queue), &layouts, &samplers, s, i))
            .collect::<Result<Vec<_>, _>>()?;
        let blank = RgbaImage::from_pixel(1, 1, image::Rgba([0, 0, 0, 255]));
        let data = MeshData {
            positions: &mesh.positions,
            normals: &mesh.normals,
            uvs: &mesh.uvs,
            offsets: &[],
            codes: &[],
            indices: &mesh.indices,
        };
        let terrain = Part::new(
            (device, queue),
            &layouts,
            data,
            (&blank, &samplers.repeat),
            MaterialUniform::ground(),
            false,
            "sun map terrain",
        );
        // The terrain's instance, then each species' plants.
        let mut data = vec![GpuInstance::new(Mat4::from_translation(origin - eye), [0.0; 4])];
        let mut runs = Vec::with_capacity(species.len());
        for si in 0..species.len() {
            let first = data.len() as u64;
            for (_, t, s) in scene.plants.iter().filter(|p| p.0 == si) {
                let c = s.center - eye;
                data.push(GpuInstance::shaped(t.gpu_columns(eye), [c.x, c.y, c.z, 2.0 * s.radius]));
            }
            runs.push(Run { first, count: data.len() as u64 - first });
        }
        let mut instances = InstanceChunks::new(device, "sun map instances");
        instances.write(device, queue, &data);

        // A square map over the box's bounding sphere: every sun direction fits.
        let window = scene.window.map(|(c, w)| (c - eye, w.max(1.0)));
        let diameter = window.map_or((bounds.1 - bounds.0).length(), |w| 2.0 * w.1).max(1e-3);
        let limit = device.limits().max_texture_dimension_2d.min(MAX_MAP_SIDE);
        let side = ((diameter / scene.texel).ceil() as u32).clamp(16, limit);
        let texel = diameter / side as f32;
        let depth = map_texture(device, side, DEPTH_FORMAT, "sun map depth");
        let transmit = map_texture(device, side, TRANSMIT_FORMAT, "sun map transmittance");

        let frame_buf = crate::layouts::frame_buffer(device, "sun map frame");
        let frame_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sun map frame"),
            layout: &layouts.frame_basic,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: frame_buf.as_entire_binding() }],
        });
        let module = crate::shaders::SHADOW.module(device);
        let layout = layouts.pipeline(device, "sun map", false, Some(&layouts.material));
        let pipe = |label: &str, fragment: &str, write: bool, blend: Option<wgpu::BlendState>| {
            let targets = [Some(wgpu::ColorTargetState {
                format: TRANSMIT_FORMAT,
                blend,
                write_mask: if blend.is_some() { wgpu::ColorWrites::ALL } else { wgpu::ColorWrites::empty() },
            })];
            polygon_pipeline(
                device,
                PolygonPipeline {
                    label,
                    layout: &layout,
                    module: &module,
                    vertex: "vs_shadow",
                    cull: None,
                    depth: depth_state(write, wgpu::CompareFunction::Less, Default::default()),
                    fragment: Some((fragment, &targets)),
                    multisample: Default::default(),
                },
            )
        };
        // What a fragment leaves of the light behind it: the blend constant (a leaf's
        // transmittance) or nothing (a stem).
        let multiply = |by: wgpu::BlendFactor| {
            let c = wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::Zero,
                dst_factor: by,
                operation: wgpu::BlendOperation::Add,
            };
            Some(wgpu::BlendState { color: c, alpha: c })
        };
        let (leaf, stem) = (multiply(wgpu::BlendFactor::Constant), multiply(wgpu::BlendFactor::Zero));
        let terrain_pipe = pipe("sun map terrain", "fs_transmit", true, None);
        let plant_pipes = [
            pipe("sun map leaves", "fs_transmit", false, leaf),
            pipe("sun map masked leaves", "fs_transmit_masked", false, leaf),
            pipe("sun map stems", "fs_transmit", false, stem),
            pipe("sun map masked stems", "fs_transmit_masked", false, stem),
        ];

        // Two vec4 a cell: its camera-relative centre (w 1; 0 off the ground), then its
        // footprint (x, z) and slope.
        let f = scene.footprint;
        let cells: Vec<[f32; 4]> = scene
            .cells
            .iter()
            .flat_map(|c| match c {
                Some(c) => {
                    let q = c.point - eye;
                    [[q.x, q.y, q.z, 1.0], [f.x, f.y, c.slope.x, c.slope.y]]
                }
                None => [[0.0; 4]; 2],
            })
            .collect();
        let cells = if cells.is_empty() { vec![[0.0; 4]; 2] } else { cells };
        let cells_buf = storage(device, "sun map cells", bytemuck::cast_slice(&cells));
        let zeros = vec![0.0f32; scene.cells.len().max(1)];
        let hours = storage(device, "sun map hours", bytemuck::cast_slice(&zeros));
        let visibility = storage(device, "sun map visibility", bytemuck::cast_slice(&zeros));
        let words = vec![0u32; scene.cells.len().div_ceil(32).max(1)];
        let terrain_lit = storage(device, "sun map terrain mask", bytemuck::cast_slice(&words));
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sun map params"),
            size: std::mem::size_of::<SunMapParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let compute_module = crate::shaders::SUN_MAP.module(device);
        let compute = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("sun map cells"),
            layout: None,
            module: &compute_module,
            entry_point: Some("cs_sun_map"),
            compilation_options: Default::default(),
            cache: None,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sun map cells"),
            layout: &compute.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&transmit) },
                wgpu::BindGroupEntry { binding: 2, resource: cells_buf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: hours.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: visibility.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 5, resource: terrain_lit.as_entire_binding() },
            ],
        });
        Ok(Self {
            species,
            terrain,
            instances,
            runs,
            eye,
            bounds,
            window,
            frame: (frame_buf, frame_group),
            depth,
            transmit,
            side,
            terrain_pipe,
            plant_pipes,
            compute,
            params,
            group,
            hours,
            visibility,
            terrain_lit,
            count,
            texel,
        })
    }

    /// Map side in texels.
    pub fn side(&self) -> u32 {
        self.side
    }

    /// The sun's orthographic projection (camera-relative world → clip) for unit `to_sun`.
    fn projection(&self, to_sun: Vec3) -> Mat4 {
        let l = to_sun.normalize_or(Vec3::Y);
        let middle = (self.bounds.0 + self.bounds.1) * 0.5;
        let (centre, half) = self.window.unwrap_or((middle, 0.0));
        // Depths over the whole box whatever the square: every caster toward the sun counts.
        let r = (self.bounds.1 - self.bounds.0).length() * 0.5 + (centre - middle).length() + 1.0;
        let w = if self.window.is_some() { half } else { r };
        let view = glam::camera::rh::view::look_at_mat4(centre + l * r, centre, sylva_population::up_hint(-l));
        glam::camera::rh::proj::directx::orthographic(-w, w, -w, w, 0.0, 2.0 * r) * view
    }

    /// Draws the map for unit vector `to_sun` and adds `hours` × each cell's visibility;
    /// `terrain_lit` holds a bit a cell (bit `i % 32` of word `i / 32`), set where the
    /// terrain lets this sun reach the cell.
    pub fn add(&mut self, gpu: &Gpu, to_sun: Vec3, hours: f32, terrain_lit: &[u32]) -> Result<(), LightingError> {
        let (device, queue) = (&gpu.device, &gpu.queue);
        let words = self.count.div_ceil(32) as usize;
        if terrain_lit.len() != words {
            return Err(LightingError::Invalid(format!("{} mask words for {} cells", terrain_lit.len(), self.count)));
        }
        if words > 0 {
            queue.write_buffer(&self.terrain_lit, 0, bytemuck::cast_slice(terrain_lit));
        }
        let proj = self.projection(to_sun);
        let frame = FrameUniform { light_view_proj: proj.to_cols_array_2d(), ..bytemuck::Zeroable::zeroed() };
        queue.write_buffer(&self.frame.0, 0, bytemuck::bytes_of(&frame));
        let params =
            SunMapParams { light_view_proj: proj.to_cols_array_2d(), size: [self.side; 2], count: self.count, hours };
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sun map") });
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("sun map"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.transmit,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let t = LEAF_TRANSMITTANCE;
            pass.set_blend_constant(wgpu::Color { r: t.x as f64, g: t.y as f64, b: t.z as f64, a: 1.0 });
            pass.set_bind_group(0, &self.frame.1, &[]);
            let mut stats = FrameStats::default();
            // The terrain first: a plant part behind the ground's surface takes no light.
            draw_part(&mut pass, &self.terrain_pipe, &self.terrain, &self.instances, TERRAIN, &mut stats);
            for (sp, run) in self.species.iter().zip(&self.runs) {
                if run.count == 0 {
                    continue;
                }
                for part in &sp.parts {
                    let k = 2 * usize::from(!part.organ) + usize::from(part.masked);
                    draw_part(&mut pass, &self.plant_pipes[k], part, &self.instances, *run, &mut stats);
                }
            }
        }
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sun map cells"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.compute);
            pass.set_bind_group(0, &self.group, &[]);
            let groups = self.count.div_ceil(64).max(1);
            let per_row = groups.min(MAX_GROUPS_PER_ROW);
            pass.dispatch_workgroups(per_row, groups.div_ceil(per_row), 1);
        }
        queue.submit([enc.finish()]);
        Ok(())
    }

    fn read(&self, gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<f32>, LightingError> {
        if self.count == 0 {
            return Ok(Vec::new());
        }
        let bytes = gpu.read_buffer(buffer, self.count as u64 * 4)?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }

    /// Each cell's hours of sun so far.
    pub fn hours(&self, gpu: &Gpu) -> Result<Vec<f32>, LightingError> {
        self.read(gpu, &self.hours)
    }

    /// Each cell's visibility of the sun at the last position added (0 shaded, 1 full sun).
    pub fn visibility(&self, gpu: &Gpu) -> Result<Vec<f32>, LightingError> {
        self.read(gpu, &self.visibility)
    }

    /// The world position the GPU's coordinates are relative to.
    pub fn origin(&self) -> Vec3 {
        self.eye
    }
}
