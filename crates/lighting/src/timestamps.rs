//! GPU times of the shadow and lighting passes from timestamp queries, where the adapter
//! has them.

use crate::LightingError;
use crate::gpu::Gpu;
use crate::settings::PassTimes;

/// The query set, its resolve and readback buffers.
pub(crate) struct PassTimer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f32,
    shadow_ran: bool,
}

/// Query indices: shadow pass begin/end, then lighting pass begin/end.
const SHADOW: u32 = 0;
const LIGHTING: u32 = 2;

impl PassTimer {
    /// A timer, or `None` when the device has no timestamp queries.
    pub(crate) fn new(gpu: &Gpu) -> Option<Self> {
        let device = &gpu.device;
        device.features().contains(wgpu::Features::TIMESTAMP_QUERY).then(|| Self {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass times"),
                ty: wgpu::QueryType::Timestamp,
                count: 4,
            }),
            // Resolve offsets must be 256-aligned: shadow queries at 0, lighting at 256.
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamps"),
                size: 512,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamps readback"),
                size: 32,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            }),
            period_ns: gpu.queue.get_timestamp_period(),
            shadow_ran: false,
        })
    }

    fn writes(&self, first: u32) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(first),
            end_of_pass_write_index: Some(first + 1),
        }
    }

    /// Timestamp writes of the shadow pass.
    pub(crate) fn shadow(&self) -> wgpu::RenderPassTimestampWrites<'_> {
        self.writes(SHADOW)
    }

    /// Timestamp writes of the lighting pass.
    pub(crate) fn lighting(&self) -> wgpu::RenderPassTimestampWrites<'_> {
        self.writes(LIGHTING)
    }

    /// Resolves the queries of the passes that ran into the readback buffer.
    pub(crate) fn resolve(&mut self, enc: &mut wgpu::CommandEncoder, shadow_ran: bool) {
        if shadow_ran {
            enc.resolve_query_set(&self.set, SHADOW..SHADOW + 2, &self.resolve, 0);
            enc.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, 16);
        }
        enc.resolve_query_set(&self.set, LIGHTING..LIGHTING + 2, &self.resolve, 256);
        enc.copy_buffer_to_buffer(&self.resolve, 256, &self.readback, 16, 16);
        self.shadow_ran = shadow_ran;
    }

    /// The last frame's pass times (waits for it).
    pub(crate) fn read(&self, gpu: &Gpu) -> Result<PassTimes, LightingError> {
        let bytes = gpu.map_read(&self.readback)?;
        let v: Vec<u64> = bytes.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect();
        let ms = |a: u64, b: u64| b.saturating_sub(a) as f64 * self.period_ns as f64 / 1e6;
        Ok(PassTimes { shadow_ms: if self.shadow_ran { ms(v[0], v[1]) } else { 0.0 }, lighting_ms: ms(v[2], v[3]) })
    }
}
