//! What a frame reads back: the image, the HDR target, the exposure, pass times and the
//! ground vegetation's blades. Each waits for the frame.

use image::RgbaImage;

use super::Renderer;
use crate::error::LightingError;
use crate::gpu::Gpu;
use crate::settings::PassTimes;

impl Renderer {
    /// The last frame's HDR target as linear RGBA f32 (`None` on the 8-bit path).
    pub fn read_hdr(&self, gpu: &Gpu) -> Result<Option<Vec<f32>>, LightingError> {
        self.targets.read_hdr(gpu)
    }

    /// The exposure used for the last frame (`None` on the 8-bit path).
    pub fn exposure(&self, gpu: &Gpu) -> Result<Option<f32>, LightingError> {
        self.tonemap.as_ref().map(|t| t.exposure(gpu)).transpose()
    }

    /// The target exposures of the frames the automatic exposure remembers, oldest first
    /// (`None` on the 8-bit path): the exposure is [`crate::exposure_from_window`] of them.
    pub fn exposure_targets(&self, gpu: &Gpu) -> Result<Option<Vec<f32>>, LightingError> {
        self.tonemap.as_ref().map(|t| t.targets(gpu)).transpose()
    }

    /// GPU pass times of the last frame (waits for it); `None` without timestamp queries.
    pub fn pass_times(&self, gpu: &Gpu) -> Result<Option<PassTimes>, LightingError> {
        self.timer.as_ref().map(|t| t.read(gpu)).transpose()
    }

    /// Blades of ground vegetation the last frame drew as polygons and as lines (waits for
    /// it); zeros without a ground cover.
    pub fn ground_blades(&self, gpu: &Gpu) -> Result<(u64, u64), LightingError> {
        self.ground.as_ref().map_or(Ok((0, 0)), |g| g.read_counts(gpu))
    }

    /// Whether the last frame chose more blades than the device's largest storage binding
    /// holds, so that some were not drawn (waits for it); false without a ground cover.
    pub fn ground_cut(&self, gpu: &Gpu) -> Result<bool, LightingError> {
        self.ground.as_ref().map_or(Ok(false), |g| g.read_cut(gpu))
    }

    /// The blades the last frame drew (camera-relative), as polygons and as lines: for tests
    /// against the CPU reference and for tools. Waits for the frame.
    pub fn ground_lists(
        &self,
        gpu: &Gpu,
    ) -> Result<(Vec<crate::gpu_types::GpuBlade>, Vec<crate::gpu_types::GpuLineBlade>), LightingError> {
        self.ground.as_ref().map_or(Ok((Vec::new(), Vec::new())), |g| g.read_lists(gpu))
    }

    /// Reads the last frame back (waits for the GPU).
    pub fn read_frame(&self, gpu: &Gpu) -> Result<RgbaImage, LightingError> {
        gpu.read_rgba8(&self.targets.color)
    }
}
