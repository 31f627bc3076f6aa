//! GPU times of the shadow, lighting, ground choosing and ground drawing passes from timestamp queries, where the
//! adapter has them.

use crate::error::LightingError;
use crate::gpu::Gpu;
use crate::settings::PassTimes;

/// The query set, its resolve and readback buffers.
pub(crate) struct PassTimer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f32,
    shadow_ran: bool,
    ground_ran: bool,
}

/// Query indices: shadow pass begin/end, lighting pass begin/end, ground drawing pass
/// begin/end, ground choosing (compute) pass begin/end.
const SHADOW: u32 = 0;
const LIGHTING: u32 = 2;
const GROUND: u32 = 4;
const GROUND_SELECT: u32 = 6;

impl PassTimer {
    /// A timer, or `None` when the device has no timestamp queries.
    pub(crate) fn new(gpu: &Gpu) -> Option<Self> {
        let device = &gpu.device;
        device.features().contains(wgpu::Features::TIMESTAMP_QUERY).then(|| Self {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass times"),
                ty: wgpu::QueryType::Timestamp,
                count: 8,
            }),
            // Resolve offsets must be 256-aligned: shadow queries at 0, lighting at 256,
            // ground at 512, ground choosing at 768.
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamps"),
                size: 1024,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamps readback"),
                size: 64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            }),
            period_ns: gpu.queue.get_timestamp_period(),
            shadow_ran: false,
            ground_ran: false,
        })
    }

    fn writes(&self, first: u32) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(first),
            end_of_pass_write_index: Some(first + 1),
        }
    }

    /// Timestamp writes of the shadow passes: the first of `n` cascade passes drawn this
    /// frame writes the start, the last the end (`pass` counts from 0).
    /// Passes between the first and the last write none.
    pub(crate) fn shadow(&self, pass: usize, n: usize) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        let (first, last) = (pass == 0, pass + 1 == n);
        (first || last).then_some(wgpu::RenderPassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: first.then_some(SHADOW),
            end_of_pass_write_index: last.then_some(SHADOW + 1),
        })
    }

    /// Timestamp writes of the lighting pass.
    pub(crate) fn lighting(&self) -> wgpu::RenderPassTimestampWrites<'_> {
        self.writes(LIGHTING)
    }

    /// Timestamp writes of the ground pass.
    pub(crate) fn ground(&self) -> wgpu::RenderPassTimestampWrites<'_> {
        self.writes(GROUND)
    }

    /// Timestamp writes of the ground's choosing compute pass.
    pub(crate) fn ground_select(&self) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(GROUND_SELECT),
            end_of_pass_write_index: Some(GROUND_SELECT + 1),
        }
    }

    /// Resolves the queries of the passes that ran into the readback buffer.
    pub(crate) fn resolve(&mut self, enc: &mut wgpu::CommandEncoder, shadow_ran: bool, ground_ran: bool) {
        if shadow_ran {
            enc.resolve_query_set(&self.set, SHADOW..SHADOW + 2, &self.resolve, 0);
            enc.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, 16);
        }
        enc.resolve_query_set(&self.set, LIGHTING..LIGHTING + 2, &self.resolve, 256);
        enc.copy_buffer_to_buffer(&self.resolve, 256, &self.readback, 16, 16);
        if ground_ran {
            enc.resolve_query_set(&self.set, GROUND..GROUND + 2, &self.resolve, 512);
            enc.copy_buffer_to_buffer(&self.resolve, 512, &self.readback, 32, 16);
            enc.resolve_query_set(&self.set, GROUND_SELECT..GROUND_SELECT + 2, &self.resolve, 768);
            enc.copy_buffer_to_buffer(&self.resolve, 768, &self.readback, 48, 16);
        }
        self.shadow_ran = shadow_ran;
        self.ground_ran = ground_ran;
    }

    /// The last frame's pass times (waits for it).
    pub(crate) fn read(&self, gpu: &Gpu) -> Result<PassTimes, LightingError> {
        let bytes = gpu.map_read(&self.readback)?;
        let v: Vec<u64> = bytes.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect();
        let ms = |a: u64, b: u64| b.saturating_sub(a) as f64 * self.period_ns as f64 / 1e6;
        Ok(PassTimes {
            shadow_ms: if self.shadow_ran { ms(v[0], v[1]) } else { 0.0 },
            lighting_ms: ms(v[2], v[3]),
            ground_ms: if self.ground_ran { ms(v[4], v[5]) } else { 0.0 },
            ground_select_ms: if self.ground_ran { ms(v[6], v[7]) } else { 0.0 },
        })
    }
}
