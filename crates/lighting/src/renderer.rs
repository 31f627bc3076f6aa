//! The frame: a shadow pass from the sun, then sky, terrain and plants lit by the full model,
//! into an offscreen sRGB target. Instanced draws are batched per species and part.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use image::RgbaImage;
use sylva_plants::Optics;
use sylva_plants::lod_sets::LodSets;
use sylva_population::{Camera, FrameDraws, Instance, TerrainMesh};
use wgpu::util::DeviceExt;

use crate::LightingError;
use crate::gpu::Gpu;
use crate::hdr::{HDR_FORMAT, HdrStage};
use crate::lod_draw::{GpuPoint, LodGpu};
use crate::model::{Effects, Falloff};
use crate::pipelines::{
    GpuInstance, GpuVertex, INSTANCE_SIZE, InstanceChunks, Pipelines, create_pipelines, create_targets, uniform_entry,
};
pub use crate::settings::{DebugView, FrameSettings, FrameStats, PassTimes, RenderTimings, SpeciesAsset};
use crate::shadow_fit::{self, LightFit};
use crate::sky::{Sh9, SkyModel};
use crate::textures;

/// Sun and sky scale of the HDR path (relative to the 8-bit path's display-referred values).
const HDR_SUN: f32 = 5.0;
const HDR_SKY: f32 = 1.6;

/// Colour target format: 8-bit sRGB.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
pub(crate) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    light_view_proj: [[f32; 4]; 4],
    inv_view_proj: [[f32; 4]; 4],
    to_sun: [f32; 4],
    sun_color: [f32; 4],
    ambient: [f32; 4],
    sky_zenith: [f32; 4],
    sky_horizon: [f32; 4],
    effects: u32,
    pcf_radius: u32,
    view: u32,
    _pad: u32,
    cam_right: [f32; 4],
    cam_up: [f32; 4],
    light_right: [f32; 4],
    light_up: [f32; 4],
    sh: [[f32; 4]; 9],
    sh_scale: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, PartialEq)]
struct MaterialUniform {
    alpha_cutoff: f32,
    two_sided: u32,
    luminance_on: u32,
    falloff: u32,
    shift: f32,
    specular: f32,
    shininess: f32,
    transmission: f32,
    fit: [f32; 4],
}

/// Falloff index and fitted parameters for the shaders (kind 3 = fitted family).
fn falloff_of(o: &Optics, over: Option<Falloff>) -> (u32, [f32; 4]) {
    match (over, o.fit) {
        (Some(f), _) => (f.index(), [1.0, 1.0, 0.0, 0.0]),
        (None, Some(f)) => (3, [f.gamma, f.scale, f.offset, 0.0]),
        (None, None) => (o.falloff.index(), [1.0, 1.0, 0.0, 0.0]),
    }
}

struct Part {
    vertex: wgpu::Buffer,
    index: wgpu::Buffer,
    index_count: u32,
    material: wgpu::BindGroup,
    material_buf: wgpu::Buffer,
    uniform: MaterialUniform,
    two_sided: bool,
    masked: bool,
}

struct SpeciesGpu {
    parts: Vec<Part>,
    optics: Optics,
    triangles: u64,
}

/// The renderer: GPU-resident species, terrain, targets and pipelines.
pub struct Renderer {
    width: u32,
    height: u32,
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    shadow_view: wgpu::TextureView,
    shadow_size: u32,
    frame_buf: wgpu::Buffer,
    scene_frame: wgpu::BindGroup,
    basic_frame: wgpu::BindGroup,
    pipelines: Pipelines,
    species: Vec<SpeciesGpu>,
    terrain: Part,
    terrain_triangles: u64,
    terrain_origin: Vec3,
    instances: InstanceChunks,
    last_fit: Option<LightFit>,
    lod: LodGpu,
    timestamps: Option<Timestamps>,
    timings: RenderTimings,
    sky_cache: Option<(SkyModel, Sh9)>,
    hdr: Option<HdrStage>,
}

struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f32,
    shadow_ran: bool,
}

impl Renderer {
    /// Uploads species, terrain (its mesh placed at `terrain_origin`) and ground texture, and
    /// creates targets of `width` × `height` and a shadow map of `shadow_size`².
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gpu: &Gpu,
        species: &[SpeciesAsset],
        terrain: &TerrainMesh,
        terrain_origin: Vec3,
        ground: &RgbaImage,
        width: u32,
        height: u32,
        shadow_size: u32,
        hdr: bool,
    ) -> Result<Self, LightingError> {
        let target_format = if hdr { HDR_FORMAT } else { COLOR_FORMAT };
        let max_side = gpu.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max_side || height > max_side {
            return Err(LightingError::Invalid(format!("frame size {width}×{height} must be within 1..={max_side}")));
        }
        let shadow_size = shadow_size.clamp(16, max_side);
        let device = &gpu.device;
        let frame_basic_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame (basic)"),
            entries: &[uniform_entry(0)],
        });
        let frame_scene_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame (scene)"),
            entries: &[
                uniform_entry(0),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material"),
            entries: &[
                uniform_entry(0),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let pipelines =
            create_pipelines(device, &frame_scene_layout, &frame_basic_layout, &material_layout, target_format);

        let frame_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniform"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let shadow_tex = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow map"),
            size: wgpu::Extent3d { width: shadow_size, height: shadow_size, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let shadow_view = shadow_tex.create_view(&Default::default());
        let compare = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow compare"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let scene_frame = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame (scene)"),
            layout: &frame_scene_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: frame_buf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&shadow_view) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&compare) },
            ],
        });
        let basic_frame = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame (basic)"),
            layout: &frame_basic_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: frame_buf.as_entire_binding() }],
        });
        let clamp_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("organ"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let repeat_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("repeat"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            anisotropy_clamp: 1,
            ..Default::default()
        });
        let make_part = |positions: &[[f32; 3]],
                         normals: &[[f32; 3]],
                         uvs: &[[f32; 2]],
                         indices: &[u32],
                         tex: &RgbaImage,
                         uniform: MaterialUniform,
                         masked: bool,
                         sampler: &wgpu::Sampler,
                         label: &str| {
            let verts: Vec<GpuVertex> = positions
                .iter()
                .zip(normals)
                .zip(uvs)
                .map(|((p, n), uv)| GpuVertex { position: *p, normal: *n, uv: *uv })
                .collect();
            let vertex = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(&verts),
                usage: wgpu::BufferUsages::VERTEX,
            });
            let index = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(indices),
                usage: wgpu::BufferUsages::INDEX,
            });
            let texture = textures::upload(device, &gpu.queue, tex, masked.then_some(uniform.alpha_cutoff), label);
            let view = texture.create_view(&Default::default());
            let material_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::bytes_of(&uniform),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
            let material = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &material_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: material_buf.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&view) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(sampler) },
                ],
            });
            Part {
                vertex,
                index,
                index_count: indices.len() as u32,
                material,
                material_buf,
                uniform,
                two_sided: uniform.two_sided != 0,
                masked,
            }
        };

        let mut species_gpu = Vec::new();
        for (si, s) in species.iter().enumerate() {
            let mut parts = Vec::new();
            let mut triangles = 0u64;
            for (pi, p) in s.model.primitives.iter().enumerate() {
                if p.indices.is_empty() {
                    continue;
                }
                let mat = s.model.materials.get(p.material).ok_or_else(|| {
                    LightingError::Invalid(format!(
                        "{}: primitive {pi} uses missing material {}",
                        s.model.name, p.material
                    ))
                })?;
                let (falloff, fit) = falloff_of(&s.optics, None);
                let uniform = MaterialUniform {
                    fit,
                    alpha_cutoff: mat.alpha_cutoff.unwrap_or(0.0),
                    two_sided: mat.double_sided as u32,
                    luminance_on: 1,
                    falloff,
                    shift: 1.0,
                    specular: s.optics.specular,
                    shininess: s.optics.shininess,
                    transmission: s.optics.transmission,
                };
                let label = format!("species {si} part {pi}");
                parts.push(make_part(
                    &p.positions,
                    &p.normals,
                    &p.uvs,
                    &p.indices,
                    &mat.base_color,
                    uniform,
                    mat.alpha_cutoff.is_some(),
                    &clamp_sampler,
                    &label,
                ));
                triangles += p.triangles() as u64;
            }
            species_gpu.push(SpeciesGpu { parts, optics: s.optics, triangles });
        }
        let ground_uniform = MaterialUniform {
            fit: [1.0, 1.0, 0.0, 0.0],
            alpha_cutoff: 0.0,
            two_sided: 0,
            luminance_on: 0,
            falloff: 0,
            shift: 1.0,
            specular: 0.04,
            shininess: 8.0,
            transmission: 0.0,
        };
        let terrain_part = make_part(
            &terrain.positions,
            &terrain.normals,
            &terrain.uvs,
            &terrain.indices,
            ground,
            ground_uniform,
            false,
            &repeat_sampler,
            "terrain",
        );
        let lod_sets: Vec<Option<&LodSets>> = species.iter().map(|s| s.lod).collect();
        let optics: Vec<Optics> = species.iter().map(|s| s.optics).collect();
        let point_material = |i: usize, organ: bool| {
            let o = optics.get(i).copied().unwrap_or_default();
            let (falloff, fit) = falloff_of(&o, None);
            let u = MaterialUniform {
                fit,
                alpha_cutoff: 0.0,
                two_sided: organ as u32,
                luminance_on: (i != usize::MAX) as u32,
                falloff,
                shift: 1.0,
                specular: o.specular,
                shininess: o.shininess,
                transmission: if organ { o.transmission } else { 0.0 },
            };
            bytemuck::bytes_of(&u).to_vec()
        };
        let lod = LodGpu::new(
            device,
            &frame_scene_layout,
            &frame_basic_layout,
            DEPTH_FORMAT,
            target_format,
            point_material,
            &lod_sets,
            uniform_entry(0),
        );
        let (color, color_view, depth_view) = create_targets(device, width, height);
        let instances = InstanceChunks::new(device);
        Ok(Self {
            width,
            height,
            color,
            color_view,
            depth_view,
            shadow_view,
            shadow_size,
            frame_buf,
            scene_frame,
            basic_frame,
            pipelines,
            species: species_gpu,
            terrain: terrain_part,
            terrain_triangles: terrain.indices.len() as u64 / 3,
            terrain_origin,
            instances,
            last_fit: None,
            lod,
            timestamps: gpu.device.features().contains(wgpu::Features::TIMESTAMP_QUERY).then(|| Timestamps {
                set: gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("pass times"),
                    ty: wgpu::QueryType::Timestamp,
                    count: 4,
                }),
                // Resolve offsets must be 256-aligned: shadow queries at 0, lighting at 256.
                resolve: gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("timestamps"),
                    size: 512,
                    usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }),
                readback: gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("timestamps readback"),
                    size: 32,
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                }),
                period_ns: gpu.queue.get_timestamp_period(),
                shadow_ran: false,
            }),
            timings: RenderTimings::default(),
            sky_cache: None,
            hdr: hdr.then(|| HdrStage::new(device, width, height, COLOR_FORMAT)),
        })
    }

    /// Frame width and height.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Fits the sun's shadow map to a frame's view; use its frustum to cull shadow casters.
    pub fn fit_shadow(&self, settings: &FrameSettings) -> LightFit {
        shadow_fit::fit(
            &settings.camera,
            settings.to_sun,
            settings.shadow_distance,
            settings.shadow_reach,
            self.shadow_size,
        )
    }

    /// Records and submits one frame. `visible` are the plants in the view, `casters` those in
    /// the light volume of `fit` (see [`Renderer::fit_shadow`]).
    pub fn render(
        &mut self,
        gpu: &Gpu,
        settings: &FrameSettings,
        visible: &FrameDraws,
        casters: &FrameDraws,
        fit: &LightFit,
    ) -> Result<FrameStats, LightingError> {
        let t_start = std::time::Instant::now();
        let cam = settings.camera;
        let eye = cam.eye;
        let view_proj = cam.projection() * cam.view_rotation();
        let sun_up = settings.to_sun.y > 0.0;
        let shadows = settings.effects.shadows && sun_up;
        let effects =
            settings.effects.bits() & if shadows { !0 } else { !Effects { shadows: true, ..Effects::NONE }.bits() };
        let l = settings.to_sun.normalize_or(Vec3::Y);
        let pixel_angle = 2.0 * (cam.fov_y_deg.to_radians() * 0.5).tan() / self.height as f32;
        // Physical-ish units in HDR: a clear-sky sun gives about eight times the sky's light.
        let (sun_k, sky_k) = if self.hdr.is_some() { (HDR_SUN, HDR_SKY) } else { (1.0, 1.0) };
        let uniform = FrameUniform {
            view_proj: view_proj.to_cols_array_2d(),
            light_view_proj: fit.view_proj_rel.to_cols_array_2d(),
            inv_view_proj: view_proj.inverse().to_cols_array_2d(),
            to_sun: [l.x, l.y, l.z, fit.texel_world * 1.5],
            sun_color: (settings.sun_color * sun_k).extend(1.0 / self.shadow_size as f32).to_array(),
            ambient: (settings.ambient * sky_k).extend(settings.fog_density.max(0.0)).to_array(),
            sky_zenith: (settings.sky_zenith * sky_k).extend(1.0).to_array(),
            sky_horizon: (settings.sky_horizon * sky_k).extend(1.0).to_array(),
            effects,
            pcf_radius: settings.pcf_radius.min(4),
            view: settings.view as u32,
            _pad: 0,
            cam_right: cam_basis(&cam).0.extend(pixel_angle).to_array(),
            cam_up: cam_basis(&cam).1.extend(0.0).to_array(),
            light_right: light_basis(l).0.extend(0.0).to_array(),
            light_up: light_basis(l).1.extend(0.0).to_array(),
            sh: self.sky_sh(settings).c.map(|c| c.extend(0.0).to_array()),
            sh_scale: [settings.sky_scale * sky_k, 0.0, 0.0, 0.0],
        };
        gpu.queue.write_buffer(&self.frame_buf, 0, bytemuck::bytes_of(&uniform));
        self.update_materials(gpu, settings);

        // Instance data: terrain, then per species the visible run and the caster run.
        let mut data: Vec<GpuInstance> = Vec::with_capacity(1 + visible.instances() + casters.instances());
        let t = self.terrain_origin - eye;
        data.push(GpuInstance { model: Mat4::from_translation(t).to_cols_array_2d(), sphere: [0.0; 4] });
        let mut runs = Vec::with_capacity(self.species.len());
        let mut mixed_runs = Vec::with_capacity(self.species.len());
        for si in 0..self.species.len() {
            let v0 = data.len() as u64;
            push_instances(&mut data, visible.species.get(si).map(|s| &s.polygons[..]).unwrap_or(&[]), eye);
            let c0 = data.len() as u64;
            if shadows {
                push_instances(&mut data, casters.species.get(si).map(|s| &s.polygons[..]).unwrap_or(&[]), eye);
            }
            runs.push(((v0, c0 - v0), (c0, data.len() as u64 - c0)));
            // Mixed plants draw their stems as polygons (and organs as points).
            let m0 = data.len() as u64;
            push_instances(&mut data, visible.species.get(si).map(|s| &s.mixed[..]).unwrap_or(&[]), eye);
            let s0 = data.len() as u64;
            if shadows {
                push_instances(&mut data, casters.species.get(si).map(|s| &s.mixed[..]).unwrap_or(&[]), eye);
            }
            mixed_runs.push(((m0, s0 - m0), (s0, data.len() as u64 - s0)));
        }
        let lod_stats = self.lod.prepare(&gpu.device, &gpu.queue, visible, shadows.then_some(casters), eye);
        self.instances.write(&gpu.device, &gpu.queue, &data);

        let t_encode = std::time::Instant::now();
        let mut stats = FrameStats::default();
        let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        let ts = |i: u32| {
            self.timestamps.as_ref().map(|t| wgpu::RenderPassTimestampWrites {
                query_set: &t.set,
                beginning_of_pass_write_index: Some(i),
                end_of_pass_write_index: Some(i + 1),
            })
        };
        if shadows {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.shadow_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: ts(0),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.basic_frame, &[]);
            draw_part(&mut pass, &self.pipelines.shadow_opaque, &self.terrain, &self.instances, 0, 1, &mut stats);
            stats.shadow_triangles += self.terrain_triangles;
            for (sp, (_, (first, count))) in self.species.iter().zip(&runs) {
                if *count == 0 {
                    continue;
                }
                for part in &sp.parts {
                    let pipe = if part.masked { &self.pipelines.shadow_masked } else { &self.pipelines.shadow_opaque };
                    draw_part(&mut pass, pipe, part, &self.instances, *first, *count, &mut stats);
                }
                stats.shadow_instances += count;
                stats.shadow_triangles += sp.triangles * count;
            }
            for (sp, (_, (first, count))) in self.species.iter().zip(&mixed_runs) {
                if *count > 0 {
                    for part in sp.parts.iter().filter(|p| !p.two_sided) {
                        draw_part(
                            &mut pass,
                            &self.pipelines.shadow_opaque,
                            part,
                            &self.instances,
                            *first,
                            *count,
                            &mut stats,
                        );
                    }
                }
            }
            stats.draw_calls += self.lod.draw_shadow(&mut pass);
        }
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("lighting"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: self.hdr.as_ref().map_or(&self.color_view, |h| h.view()),
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: ts(2),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipelines.sky);
            pass.set_bind_group(0, &self.basic_frame, &[]);
            pass.draw(0..3, 0..1);
            stats.draw_calls += 1;
            pass.set_bind_group(0, &self.scene_frame, &[]);
            draw_part(&mut pass, &self.pipelines.scene_one_sided, &self.terrain, &self.instances, 0, 1, &mut stats);
            stats.triangles += self.terrain_triangles;
            for (sp, ((first, count), _)) in self.species.iter().zip(&runs) {
                if *count == 0 {
                    continue;
                }
                for part in &sp.parts {
                    let pipe =
                        if part.two_sided { &self.pipelines.scene_two_sided } else { &self.pipelines.scene_one_sided };
                    draw_part(&mut pass, pipe, part, &self.instances, *first, *count, &mut stats);
                }
                stats.instances += count;
                stats.triangles += sp.triangles * count;
            }
            for (sp, ((first, count), _)) in self.species.iter().zip(&mixed_runs) {
                if *count > 0 {
                    for part in sp.parts.iter().filter(|p| !p.two_sided) {
                        draw_part(
                            &mut pass,
                            &self.pipelines.scene_one_sided,
                            part,
                            &self.instances,
                            *first,
                            *count,
                            &mut stats,
                        );
                        stats.triangles += part.index_count as u64 / 3 * count;
                    }
                }
            }
            self.lod.draw_main(&mut pass);
            stats.draw_calls += lod_stats.draw_calls;
            stats.points = lod_stats.points;
            stats.lines = lod_stats.lines;
            stats.instances +=
                visible.instances() as u64 - visible.count(sylva_population::Representation::Polygons) as u64;
        }
        if let Some(h) = &self.hdr {
            h.encode(&gpu.queue, &mut enc, &self.color_view, settings.exposure);
            stats.draw_calls += 1;
        }
        if let Some(t) = &mut self.timestamps {
            if shadows {
                enc.resolve_query_set(&t.set, 0..2, &t.resolve, 0);
                enc.copy_buffer_to_buffer(&t.resolve, 0, &t.readback, 0, 16);
            }
            enc.resolve_query_set(&t.set, 2..4, &t.resolve, 256);
            enc.copy_buffer_to_buffer(&t.resolve, 256, &t.readback, 16, 16);
            t.shadow_ran = shadows;
        }
        let t_submit = std::time::Instant::now();
        gpu.queue.submit([enc.finish()]);
        let t_end = std::time::Instant::now();
        self.timings = RenderTimings {
            upload_ms: (t_encode - t_start).as_secs_f64() * 1e3,
            encode_ms: (t_submit - t_encode).as_secs_f64() * 1e3,
            submit_ms: (t_end - t_submit).as_secs_f64() * 1e3,
        };
        self.last_fit = Some(*fit);
        Ok(stats)
    }

    /// The offscreen colour target (sRGB), e.g. to show it in a window.
    pub fn color_view(&self) -> &wgpu::TextureView {
        &self.color_view
    }

    /// Recreates the frame targets at a new size (a window was resized).
    pub fn resize(&mut self, gpu: &Gpu, width: u32, height: u32) -> Result<(), LightingError> {
        let max_side = gpu.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max_side || height > max_side {
            return Err(LightingError::Invalid(format!("frame size {width}×{height} must be within 1..={max_side}")));
        }
        let (c, cv, dv) = create_targets(&gpu.device, width, height);
        (self.color, self.color_view, self.depth_view, self.width, self.height) = (c, cv, dv, width, height);
        if let Some(h) = &mut self.hdr {
            h.resize(&gpu.device, width, height);
        }
        Ok(())
    }

    /// The SH projection of the analytic sky for these settings (cached per sky).
    fn sky_sh(&mut self, s: &FrameSettings) -> Sh9 {
        let sky = SkyModel {
            zenith: s.sky_zenith,
            horizon: s.sky_horizon,
            ground: Vec3::new(0.11, 0.14, 0.06),
            to_sun: s.to_sun,
            glow: s.sun_color * 0.6,
        };
        match &self.sky_cache {
            Some((k, sh)) if *k == sky => *sh,
            _ => {
                let sh = sky.sh();
                self.sky_cache = Some((sky, sh));
                sh
            }
        }
    }

    /// Limits instance buffers to `n` instances each (tests of the split; default: 1 M or the
    /// adapter's limit).
    pub fn set_instance_chunk(&mut self, n: u64) {
        self.instances = InstanceChunks { buffers: Vec::new(), per_chunk: n.max(1) };
    }

    /// Whether frames go through the HDR target and tone mapping.
    pub fn is_hdr(&self) -> bool {
        self.hdr.is_some()
    }

    /// The last frame's HDR target as linear RGBA f32 (`None` on the 8-bit path).
    pub fn read_hdr(&self, gpu: &Gpu) -> Result<Option<Vec<f32>>, LightingError> {
        self.hdr.as_ref().map(|h| h.read(gpu)).transpose()
    }

    /// The exposure used for the last frame (`None` on the 8-bit path).
    pub fn exposure(&self, gpu: &Gpu) -> Result<Option<f32>, LightingError> {
        self.hdr.as_ref().map(|h| h.exposure(gpu)).transpose()
    }

    /// CPU stage times of the last [`Renderer::render`].
    pub fn timings(&self) -> RenderTimings {
        self.timings
    }

    /// Whether the adapter gives GPU timestamps.
    pub fn has_timestamps(&self) -> bool {
        self.timestamps.is_some()
    }

    /// GPU pass times of the last frame (waits for it); `None` without timestamp queries.
    pub fn pass_times(&self, gpu: &Gpu) -> Result<Option<PassTimes>, LightingError> {
        let Some(t) = &self.timestamps else { return Ok(None) };
        let bytes = gpu.map_read(&t.readback)?;
        let v: Vec<u64> = bytes.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect();
        let ms = |a: u64, b: u64| b.saturating_sub(a) as f64 * t.period_ns as f64 / 1e6;
        Ok(Some(PassTimes { shadow_ms: if t.shadow_ran { ms(v[0], v[1]) } else { 0.0 }, lighting_ms: ms(v[2], v[3]) }))
    }

    /// Whether a far cell's merged point set still has to be uploaded.
    pub fn needs_cell(&self, cell: u32) -> bool {
        !self.lod.has_cell(cell)
    }

    /// Uploads a far cell's merged point set (positions relative to `origin`).
    pub fn upload_cell(&mut self, gpu: &Gpu, cell: u32, origin: Vec3, points: &[GpuPoint]) {
        self.lod.upload_cell(&gpu.device, cell, origin, points);
    }

    /// Reads the last frame back (waits for the GPU).
    pub fn read_frame(&self, gpu: &Gpu) -> Result<RgbaImage, LightingError> {
        gpu.read_rgba8(&self.color)
    }

    fn update_materials(&mut self, gpu: &Gpu, settings: &FrameSettings) {
        for sp in &mut self.species {
            let (falloff, fit) = falloff_of(&sp.optics, settings.falloff_override);
            for part in &mut sp.parts {
                let u = MaterialUniform { falloff, fit, shift: settings.shift, ..part.uniform };
                if u != part.uniform {
                    part.uniform = u;
                    gpu.queue.write_buffer(&part.material_buf, 0, bytemuck::bytes_of(&u));
                }
            }
        }
        let t = &mut self.terrain;
        let u = MaterialUniform { shift: settings.shift, ..t.uniform };
        if u != t.uniform {
            t.uniform = u;
            gpu.queue.write_buffer(&t.material_buf, 0, bytemuck::bytes_of(&u));
        }
    }
}

/// Camera right and up vectors.
fn cam_basis(cam: &Camera) -> (Vec3, Vec3) {
    let f = cam.forward();
    let hint = if f.cross(Vec3::Y).length_squared() < 1e-8 { Vec3::Z } else { Vec3::Y };
    let r = f.cross(hint).normalize();
    (r, r.cross(f))
}

/// Right and up of the sun's view.
fn light_basis(l: Vec3) -> (Vec3, Vec3) {
    let hint = if l.cross(Vec3::Y).length_squared() < 1e-8 { Vec3::Z } else { Vec3::Y };
    let r = (-l).cross(hint).normalize();
    (r, r.cross(-l))
}

fn push_instances(out: &mut Vec<GpuInstance>, list: &[Instance], eye: Vec3) {
    out.extend(list.iter().map(|i| {
        let c = i.sphere.center - eye;
        GpuInstance {
            model: i.transform.matrix_relative(eye).to_cols_array_2d(),
            sphere: [c.x, c.y, c.z, 2.0 * i.sphere.radius],
        }
    }));
}

fn draw_part(
    pass: &mut wgpu::RenderPass,
    pipeline: &wgpu::RenderPipeline,
    part: &Part,
    instances: &InstanceChunks,
    first: u64,
    count: u64,
    stats: &mut FrameStats,
) {
    pass.set_pipeline(pipeline);
    pass.set_bind_group(1, &part.material, &[]);
    pass.set_vertex_buffer(0, part.vertex.slice(..));
    pass.set_index_buffer(part.index.slice(..), wgpu::IndexFormat::Uint32);
    for (buffer, off, n) in instances.pieces(first, count) {
        // Offset the instance buffer instead of using first_instance (not on every GL).
        pass.set_vertex_buffer(1, buffer.slice(off * INSTANCE_SIZE..(off + n) * INSTANCE_SIZE));
        pass.draw_indexed(0..part.index_count, 0, 0..n as u32);
        stats.draw_calls += 1;
    }
}
