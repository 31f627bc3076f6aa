//! The atmosphere's tables on the GPU: the transmittance table (once per air), the
//! sky-view table and the aerial-perspective volume (once per sun, camera altitude and
//! reach) by the compute passes of `shaders/atmosphere.wgsl`, from the multiple-scattering
//! density the CPU iterates once per air and uploads.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::multiple::Grid;
use super::reference::Tables;
use super::size::{AERIAL, SKY_VIEW, TRANSMITTANCE};
use super::{Atmosphere, Coefficients};
use crate::error::LightingError;
use crate::gpu::Gpu;
use crate::shaders;

/// Twin of `AtmosphereParams` in `shaders/atmosphere.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct AtmosphereUniform {
    /// Rayleigh scattering at the ground (per km).
    pub rayleigh: [f32; 4],
    /// Mie scattering; w: Mie g.
    pub mie_scattering: [f32; 4],
    /// Mie extinction; w: ground albedo.
    pub mie_extinction: [f32; 4],
    /// Ozone absorption at its peak; w: the camera's altitude (km).
    pub ozone: [f32; 4],
    /// x: the sun's cos zenith at the camera; y: the aerial volume's reach (km).
    pub view: [f32; 4],
    /// The sky's irradiance on the ground by sun grid index.
    pub ground_sky: [[f32; 4]; 32],
}

/// What the sky-view table and aerial volume were made for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewKey {
    /// The air.
    pub air: Atmosphere,
    /// Unit vector toward the sun.
    pub to_sun: Vec3,
    /// Camera altitude (km).
    pub altitude_km: f32,
    /// Reach of the aerial volume (km).
    pub reach_km: f32,
}

fn texture(device: &wgpu::Device, label: &str, size: [u32; 3], dim: wgpu::TextureDimension) -> wgpu::Texture {
    texture_of(device, label, size, dim, wgpu::TextureFormat::Rgba16Float)
}

fn texture_of(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 3],
    dim: wgpu::TextureDimension,
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    use wgpu::TextureUsages as U;
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] },
        mip_level_count: 1,
        sample_count: 1,
        dimension: dim,
        format,
        usage: U::TEXTURE_BINDING | U::STORAGE_BINDING | U::COPY_SRC | U::COPY_DST,
        view_formats: &[],
    })
}

fn view(t: &wgpu::Texture, dim: wgpu::TextureViewDimension) -> wgpu::TextureView {
    t.create_view(&wgpu::TextureViewDescriptor { dimension: Some(dim), ..Default::default() })
}

/// The tables and the passes that make them.
pub struct AtmosphereTables {
    uniform: wgpu::Buffer,
    /// What the sky-view and aerial passes write, copied into their textures.
    staging: [wgpu::Buffer; 3],
    transmittance: wgpu::Texture,
    ms: [wgpu::Texture; 2],
    sky_view: wgpu::Texture,
    aerial: [wgpu::Texture; 2],
    views: TableViews,
    sampler: wgpu::Sampler,
    pipelines: [wgpu::ComputePipeline; 3],
    /// The CPU tables of the air uploaded last.
    cpu: Option<(Atmosphere, Arc<Tables>)>,
    key: Option<ViewKey>,
}

/// Views of the tables the lighting passes sample.
pub struct TableViews {
    transmittance: wgpu::TextureView,
    ms: [wgpu::TextureView; 2],
    /// The sky-view table (a 2D array of three layers).
    pub sky_view: wgpu::TextureView,
    /// The aerial-perspective in-scattering and transmittance (3D).
    pub aerial: [wgpu::TextureView; 2],
}

impl AtmosphereTables {
    /// Empty tables (black until [`AtmosphereTables::update`] fills them).
    pub fn new(device: &wgpu::Device) -> AtmosphereTables {
        use wgpu::TextureDimension::{D2, D3};
        use wgpu::TextureViewDimension as V;
        let grid = Grid::TABLE.dims;
        // Optical depth in f32: a twilight ray's depth of 15 would keep only 0.7 % in f16.
        let transmittance = texture_of(
            device,
            "atmosphere transmittance",
            [TRANSMITTANCE[0], TRANSMITTANCE[1], 1],
            D2,
            wgpu::TextureFormat::Rgba32Float,
        );
        let ms_size = [(grid[2] * grid[3]) as u32, grid[1] as u32, grid[0] as u32];
        let ms =
            [texture(device, "atmosphere ms rayleigh", ms_size, D3), texture(device, "atmosphere ms mie", ms_size, D3)];
        let sky_view = texture(device, "atmosphere sky view", SKY_VIEW, D2);
        let aerial = [texture(device, "aerial scatter", AERIAL, D3), texture(device, "aerial transmit", AERIAL, D3)];
        let views = TableViews {
            transmittance: view(&transmittance, V::D2),
            ms: [view(&ms[0], V::D3), view(&ms[1], V::D3)],
            sky_view: view(&sky_view, V::D2Array),
            aerial: [view(&aerial[0], V::D3), view(&aerial[1], V::D3)],
        };
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("atmosphere tables"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("atmosphere uniform"),
            size: size_of::<AtmosphereUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let staging_buffer = |label: &str, dims: [u32; 3]| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: u64::from(dims[0] * dims[1] * dims[2]) * 8,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let staging = [
            staging_buffer("sky view out", SKY_VIEW),
            staging_buffer("aerial scatter out", AERIAL),
            staging_buffer("aerial transmit out", AERIAL),
        ];
        let module = shaders::ATMOSPHERE.module(device);
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let pipelines = [pipeline("cs_transmittance"), pipeline("cs_sky_view"), pipeline("cs_aerial")];
        AtmosphereTables {
            uniform,
            staging,
            transmittance,
            ms,
            sky_view,
            aerial,
            views,
            sampler,
            pipelines,
            cpu: None,
            key: None,
        }
    }

    /// The views the lighting passes bind, and the sampler they read them with.
    pub fn views(&self) -> (&TableViews, &wgpu::Sampler) {
        (&self.views, &self.sampler)
    }

    /// The CPU tables of the air last uploaded.
    pub fn cpu(&self) -> Option<&Arc<Tables>> {
        self.cpu.as_ref().map(|(_, t)| t)
    }

    /// Brings the tables up to `key`: a new air iterates its multiple scattering on the CPU
    /// (shared by every renderer of the process) and remakes the transmittance table; a new
    /// sun, altitude or reach remakes the sky-view table and the aerial volume. Records the
    /// passes into `enc`; returns whether anything was remade.
    pub fn update(&mut self, gpu: &Gpu, enc: &mut wgpu::CommandEncoder, key: ViewKey) -> bool {
        if self.key == Some(key) {
            return false;
        }
        let (device, queue) = (&gpu.device, &gpu.queue);
        let new_air = self.cpu.as_ref().is_none_or(|(a, _)| *a != key.air);
        if new_air {
            let tables = Tables::shared(key.air.coefficients());
            self.upload_multiple(queue, &tables);
            self.cpu = Some((key.air, tables));
        }
        let tables = self.cpu.as_ref().map(|(_, t)| t.clone()).expect("tables were just made");
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform(&tables, key)));
        let mut pass =
            enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("atmosphere"), timestamp_writes: None });
        if new_air {
            let group = self.group(device, 0, &[(10, wgpu::BindingResource::TextureView(&self.views.transmittance))]);
            pass.set_pipeline(&self.pipelines[0]);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(TRANSMITTANCE[0].div_ceil(8), TRANSMITTANCE[1].div_ceil(8), 1);
        }
        drop(pass);
        // The sky view and the aerial volume read the transmittance table: a pass apart.
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("atmosphere views"),
            timestamp_writes: None,
        });
        let sky = self.group(device, 1, &[(11, self.staging[0].as_entire_binding())]);
        pass.set_pipeline(&self.pipelines[1]);
        pass.set_bind_group(0, &sky, &[]);
        pass.dispatch_workgroups(SKY_VIEW[0].div_ceil(8), SKY_VIEW[1].div_ceil(8), 1);
        let aerial = self.group(
            device,
            2,
            &[(12, self.staging[1].as_entire_binding()), (13, self.staging[2].as_entire_binding())],
        );
        pass.set_pipeline(&self.pipelines[2]);
        pass.set_bind_group(0, &aerial, &[]);
        pass.dispatch_workgroups(AERIAL[0].div_ceil(4), AERIAL[1].div_ceil(4), AERIAL[2].div_ceil(4));
        drop(pass);
        for (buffer, texture) in self.staging.iter().zip([&self.sky_view, &self.aerial[0], &self.aerial[1]]) {
            let size = texture.size();
            enc.copy_buffer_to_texture(
                wgpu::TexelCopyBufferInfo {
                    buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(size.width * 8),
                        rows_per_image: Some(size.height),
                    },
                },
                texture.as_image_copy(),
                size,
            );
        }
        self.key = Some(key);
        true
    }

    /// A bind group of pipeline `k`: the uniform, the tables it reads, and `outputs`.
    fn group(&self, device: &wgpu::Device, k: usize, outputs: &[(u32, wgpu::BindingResource)]) -> wgpu::BindGroup {
        let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: self.uniform.as_entire_binding() }];
        if k > 0 {
            entries.extend([
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&self.views.transmittance),
                },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&self.sampler) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&self.views.ms[0]) },
                wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(&self.views.ms[1]) },
            ]);
        }
        entries.extend(outputs.iter().map(|(b, r)| wgpu::BindGroupEntry { binding: *b, resource: r.clone() }));
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("atmosphere"),
            layout: &self.pipelines[k].get_bind_group_layout(0),
            entries: &entries,
        })
    }

    fn upload_multiple(&self, queue: &wgpu::Queue, tables: &Tables) {
        let Some(ms) = &tables.multiple else { return };
        for (texture, parts) in self.ms.iter().zip([&ms.rayleigh, &ms.mie]) {
            let data: Vec<u16> = parts
                .iter()
                .flat_map(|v| [v.x as f32, v.y as f32, v.z as f32, 1.0].map(|x| half::f16::from_f32(x).to_bits()))
                .collect();
            let size = texture.size();
            queue.write_texture(
                texture.as_image_copy(),
                bytemuck::cast_slice(&data),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(size.width * 8),
                    rows_per_image: Some(size.height),
                },
                size,
            );
        }
    }

    /// Reads the optical-depth table, the sky-view table (three layers) and the aerial
    /// volume (in-scattering, transmittance) back as RGBA f32, for the twin tests.
    pub fn read(&self, gpu: &Gpu) -> Result<[Vec<[f32; 4]>; 4], LightingError> {
        let read = |t: &wgpu::Texture| -> Result<Vec<[f32; 4]>, LightingError> {
            let bytes = gpu.read_texture(t, 8)?;
            let bits: Vec<f32> = bytes
                .chunks_exact(2)
                .map(|b| half::f16::from_bits(u16::from_le_bytes([b[0], b[1]])).to_f32())
                .collect();
            Ok(bits.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
        };
        let depth = gpu.read_texture(&self.transmittance, 16)?;
        let depth: Vec<[f32; 4]> =
            bytemuck::cast_slice::<u8, f32>(&depth).chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        Ok([depth, read(&self.sky_view)?, read(&self.aerial[0])?, read(&self.aerial[1])?])
    }
}

/// The uniform of `key` for the air's tables.
fn uniform(tables: &Tables, key: ViewKey) -> AtmosphereUniform {
    let c: Coefficients = tables.coefficients;
    let v4 = |v: glam::DVec3, w: f64| [v.x as f32, v.y as f32, v.z as f32, w as f32];
    let mut ground_sky = [[0.0f32; 4]; 32];
    if let Some(ms) = &tables.multiple {
        for (g, e) in ground_sky.iter_mut().zip(&ms.ground_sky) {
            *g = v4(*e, 0.0);
        }
    }
    AtmosphereUniform {
        rayleigh: v4(c.rayleigh, 0.0),
        mie_scattering: v4(c.mie_scattering, c.mie_g),
        mie_extinction: v4(c.mie_extinction, c.ground_albedo),
        ozone: v4(c.ozone, f64::from(key.altitude_km)),
        view: [key.to_sun.normalize_or(Vec3::Y).y, key.reach_km, 0.0, 0.0],
        ground_sky,
    }
}
