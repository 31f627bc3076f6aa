//! Exposure and tone mapping of the HDR path: a compute pass measures the frame's
//! log-average luminance and sets the exposure (smoothed over frames, or fixed), then a
//! full-screen pass maps the HDR target through the ACES fit into the 8-bit sRGB frame.

use super::blit::{begin_fullscreen, fullscreen_pipeline};
use crate::error::LightingError;
use crate::gpu::Gpu;
use crate::shaders;
use crate::targets::FrameTargets;

/// Middle grey the automatic exposure maps the log-average luminance to.
pub const EXPOSURE_KEY: f32 = 0.11;

/// Frames the automatic exposure remembers (`EXPOSURE_WINDOW` in tonemap.wgsl): frame i's
/// exposure depends on frames i − 15 … i only, so a shard of a walk warmed up over 15 frames
/// gets a whole run's exposure.
pub const EXPOSURE_WINDOW: usize = 16;

/// Weight of each older frame's target against the next newer one's (`EXPOSURE_DECAY`).
pub const EXPOSURE_DECAY: f32 = 0.85;

/// Floats of the exposure state: exposure, frames measured, key, fixed exposure, the ring.
const STATE_LEN: usize = 4 + EXPOSURE_WINDOW;

/// The CPU twin of `cs_exposure`'s smoothing: the exposure after frames whose target
/// exposures (key ÷ log-average luminance, clamped) were `targets`, oldest first: their
/// geometric mean over the last [`EXPOSURE_WINDOW`], weighted [`EXPOSURE_DECAY`]^age.
pub fn exposure_from_window(targets: &[f32]) -> f32 {
    let (mut sum, mut weights, mut w) = (0.0f32, 0.0f32, 1.0f32);
    for t in targets.iter().rev().take(EXPOSURE_WINDOW) {
        sum += w * t.clamp(0.01, 100.0).ln();
        weights += w;
        w *= EXPOSURE_DECAY;
    }
    if weights > 0.0 { (sum / weights).exp() } else { 1.0 }
}

/// The exposure state before the first frame: exposure 1, nothing measured.
fn initial_state() -> [f32; STATE_LEN] {
    let mut s = [0.0f32; STATE_LEN];
    (s[0], s[2]) = (1.0, EXPOSURE_KEY);
    s
}

/// The exposure state and the two pipelines.
pub(crate) struct ToneMapPass {
    exposure: wgpu::Buffer,
    measure: wgpu::ComputePipeline,
    map: wgpu::RenderPipeline,
    measure_bind: wgpu::BindGroup,
    map_bind: wgpu::BindGroup,
}

impl ToneMapPass {
    /// Pipelines writing `output`; bound to the targets' HDR texture.
    pub(crate) fn new(device: &wgpu::Device, targets: &FrameTargets, output: wgpu::TextureFormat) -> Self {
        let module = shaders::TONEMAP.module(device);
        let measure = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("exposure"),
            layout: None,
            module: &module,
            entry_point: Some("cs_exposure"),
            compilation_options: Default::default(),
            cache: None,
        });
        let map = fullscreen_pipeline(device, "tonemap", None, &module, "fs_tonemap", output);
        let exposure = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("exposure"),
                contents: bytemuck::cast_slice(&initial_state()),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
            },
        );
        let (measure_bind, map_bind) = Self::binds(device, &measure, &map, targets, &exposure);
        Self { exposure, measure, map, measure_bind, map_bind }
    }

    fn binds(
        device: &wgpu::Device,
        measure: &wgpu::ComputePipeline,
        map: &wgpu::RenderPipeline,
        targets: &FrameTargets,
        exposure: &wgpu::Buffer,
    ) -> (wgpu::BindGroup, wgpu::BindGroup) {
        let entries = [
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(targets.lit_view()) },
            wgpu::BindGroupEntry { binding: 1, resource: exposure.as_entire_binding() },
        ];
        let bind = |label: &str, layout: wgpu::BindGroupLayout| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &layout,
                entries: &entries,
            })
        };
        (bind("exposure", measure.get_bind_group_layout(0)), bind("tonemap", map.get_bind_group_layout(0)))
    }

    /// Rebinds to the targets after a resize.
    pub(crate) fn resize(&mut self, device: &wgpu::Device, targets: &FrameTargets) {
        (self.measure_bind, self.map_bind) = Self::binds(device, &self.measure, &self.map, targets, &self.exposure);
    }

    /// Records exposure and tone mapping into `output`; a finite `fixed` > 0 sets the exposure.
    pub(crate) fn record(
        &self,
        queue: &wgpu::Queue,
        enc: &mut wgpu::CommandEncoder,
        output: &wgpu::TextureView,
        fixed: Option<f32>,
    ) {
        let f = fixed.filter(|e| e.is_finite() && *e > 0.0).unwrap_or(0.0);
        queue.write_buffer(&self.exposure, 8, bytemuck::cast_slice(&[EXPOSURE_KEY, f]));
        {
            let mut pass = enc
                .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("exposure"), timestamp_writes: None });
            pass.set_pipeline(&self.measure);
            pass.set_bind_group(0, &self.measure_bind, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        let mut pass = begin_fullscreen(enc, "tonemap", output);
        pass.set_pipeline(&self.map);
        pass.set_bind_group(0, &self.map_bind, &[]);
        pass.draw(0..3, 0..1);
    }

    /// Forgets the frames measured: the next frame's exposure is its own target.
    pub(crate) fn reset(&self, queue: &wgpu::Queue) {
        queue.write_buffer(&self.exposure, 4, bytemuck::cast_slice(&[0.0f32]));
    }

    /// The current exposure (waits for the GPU).
    pub(crate) fn exposure(&self, gpu: &Gpu) -> Result<f32, LightingError> {
        let b = gpu.read_buffer(&self.exposure, 16)?;
        Ok(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// The target exposures of the frames the exposure remembers, oldest first (waits for
    /// the GPU).
    pub(crate) fn targets(&self, gpu: &Gpu) -> Result<Vec<f32>, LightingError> {
        let b = gpu.read_buffer(&self.exposure, (STATE_LEN * 4) as u64)?;
        let f: Vec<f32> = b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        let n = f[1] as usize;
        let m = (n + 1).min(EXPOSURE_WINDOW + 1) - 1;
        Ok((0..m).rev().map(|age| f[4 + (n + EXPOSURE_WINDOW - 1 - age) % EXPOSURE_WINDOW].exp()).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The window forgets: histories that agree in their last frames give one exposure;
    /// one frame gives its own target; a steady scene gives its target.
    #[test]
    fn exposure_depends_on_the_last_window_only() {
        let tail: Vec<f32> = (0..EXPOSURE_WINDOW).map(|i| 0.2 + 0.05 * i as f32).collect();
        let a: Vec<f32> = [vec![5.0; 30], tail.clone()].concat();
        let b: Vec<f32> = [vec![0.02; 3], tail.clone()].concat();
        assert_eq!(exposure_from_window(&a), exposure_from_window(&b));
        assert!((exposure_from_window(&[0.7]) - 0.7).abs() < 1e-6);
        assert!((exposure_from_window(&[2.0; 40]) - 2.0).abs() < 1e-5);
        // Newer frames weigh more: a jump is followed, not averaged flat.
        let jump: Vec<f32> = [vec![1.0; 8], vec![4.0; 4]].concat();
        let e = exposure_from_window(&jump);
        assert!(e > 2.0 && e < 4.0, "{e}");
    }
}
