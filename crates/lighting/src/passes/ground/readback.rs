//! What the ground pass drew, read back from the GPU: the blade lists, their counts and
//! whether a list was cut at the device's storage limit (for benches and tests).

use super::GroundPass;
use super::records::Grown;
use crate::error::LightingError;
use crate::gpu::Gpu;
use crate::gpu_types::{GpuBlade, GpuDrawArgs, GpuLineBlade};

impl GroundPass {
    /// The blades the last frame drew: its polygon list and its line list (waits for it).
    pub(crate) fn read_lists(&self, gpu: &Gpu) -> Result<(Vec<GpuBlade>, Vec<GpuLineBlade>), LightingError> {
        let (p, l) = self.read_counts(gpu)?;
        let read = |g: &Grown, n: u64| -> Result<Vec<u8>, LightingError> {
            if n == 0 { Ok(Vec::new()) } else { gpu.read_buffer(&g.buffer, n * g.stride) }
        };
        let polygons = bytemuck::cast_slice(&read(&self.polygon_list, p)?).to_vec();
        let lines = bytemuck::cast_slice(&read(&self.line_list, l)?).to_vec();
        Ok((polygons, lines))
    }

    /// Whether the last frame chose more blades than a list has room for on this device
    /// (its largest storage binding), so that some were cut (waits for it).
    pub(crate) fn read_cut(&self, gpu: &Gpu) -> Result<bool, LightingError> {
        let (p, l) = self.read_counts(gpu)?;
        let full = |n: u64, g: &Grown, bound: u64| n >= g.capacity && bound > g.capacity;
        Ok(full(p, &self.polygon_list, self.bounds.0) || full(l, &self.line_list, self.bounds.1))
    }

    /// Blades the last frame drew as polygons and as lines (waits for it).
    pub(crate) fn read_counts(&self, gpu: &Gpu) -> Result<(u64, u64), LightingError> {
        if self.dispatch == 0 {
            return Ok((0, 0));
        }
        let bytes = gpu.map_read(&self.readback)?;
        let a: &[GpuDrawArgs] = bytemuck::cast_slice(&bytes);
        Ok((a[0].instance_count as u64, a[1].vertex_count as u64 / 2))
    }
}
