//! Texture formats and the frame's render targets: the 8-bit sRGB colour texture that frames
//! are read from, the depth buffer and, on the HDR path, the Rgba16Float texture the lighting
//! pass writes before tone mapping.

use crate::error::LightingError;
use crate::gpu::Gpu;

/// Colour target format: 8-bit sRGB.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Format of the HDR target.
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Depth format of the frame and the shadow map.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Format of the motion target: the NDC motion of each pixel's surface since the last frame
/// that the wind made (TAA only; the camera's is found from depth).
pub const MOTION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg16Float;

/// What the lighting pass's pipelines draw into: the lit colour's format and samples, and
/// whether the motion target follows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LitTarget {
    pub(crate) format: wgpu::TextureFormat,
    pub(crate) samples: u32,
    pub(crate) motion: bool,
}

impl LitTarget {
    /// A pipeline's colour targets: the lit colour as `colour` says, then the motion target
    /// (unblended: the nearest or, among blended blades, the last fragment's).
    pub(crate) fn targets(&self, colour: wgpu::ColorTargetState) -> Vec<Option<wgpu::ColorTargetState>> {
        let mut t = vec![Some(colour)];
        if self.motion {
            t.push(Some(MOTION_FORMAT.into()));
        }
        t
    }
}

/// The frame's textures at one size.
pub(crate) struct FrameTargets {
    pub(crate) color: wgpu::Texture,
    pub(crate) color_view: wgpu::TextureView,
    pub(crate) depth_view: wgpu::TextureView,
    /// The HDR texture and its view (HDR path only).
    pub(crate) hdr: Option<(wgpu::Texture, wgpu::TextureView)>,
    /// With MSAA: the multisampled colour (in the lit format) and depth the lighting pass
    /// draws into, resolved into [`FrameTargets::lit_view`].
    ms: Option<(wgpu::TextureView, wgpu::TextureView)>,
    /// With TAA: the jittered frame the lighting pass draws (lit format), resolved into
    /// [`FrameTargets::lit_view`] by the TAA pass, and the motion target beside it (what the
    /// wind moved each pixel's surface since the last frame, in NDC).
    taa: Option<(wgpu::TextureView, wgpu::TextureView)>,
    samples: u32,
}

fn texture(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> (wgpu::Texture, wgpu::TextureView) {
    texture_ms(device, label, (width, height), format, usage, 1)
}

fn texture_ms(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
    samples: u32,
) -> (wgpu::Texture, wgpu::TextureView) {
    let t = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    });
    let v = t.create_view(&Default::default());
    (t, v)
}

/// Checks a frame size against the adapter's texture limit.
pub(crate) fn check_size(device: &wgpu::Device, width: u32, height: u32) -> Result<(), LightingError> {
    let max_side = device.limits().max_texture_dimension_2d;
    if width == 0 || height == 0 || width > max_side || height > max_side {
        return Err(LightingError::Invalid(format!("frame size {width}×{height} must be within 1..={max_side}")));
    }
    Ok(())
}

impl FrameTargets {
    /// Targets of `width` × `height` (checked against the adapter's limits), the lighting
    /// pass's with `samples` per pixel.
    pub(crate) fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        hdr: bool,
        samples: u32,
        taa: bool,
    ) -> Result<Self, LightingError> {
        check_size(device, width, height)?;
        use wgpu::TextureUsages as U;
        let size = (width, height);
        let (color, color_view) =
            texture(device, "colour", size, COLOR_FORMAT, U::RENDER_ATTACHMENT | U::COPY_SRC | U::TEXTURE_BINDING);
        // Sampled by the TAA pass.
        let (_, depth_view) = texture(device, "depth", size, DEPTH_FORMAT, U::RENDER_ATTACHMENT | U::TEXTURE_BINDING);
        let hdr = hdr.then(|| {
            texture(device, "hdr frame", size, HDR_FORMAT, U::RENDER_ATTACHMENT | U::TEXTURE_BINDING | U::COPY_SRC)
        });
        let lit = if hdr.is_some() { HDR_FORMAT } else { COLOR_FORMAT };
        let ms = (samples > 1).then(|| {
            let (_, c) = texture_ms(device, "colour (multisampled)", size, lit, U::RENDER_ATTACHMENT, samples);
            let (_, d) = texture_ms(device, "depth (multisampled)", size, DEPTH_FORMAT, U::RENDER_ATTACHMENT, samples);
            (c, d)
        });
        let taa = (taa && samples <= 1).then(|| {
            let usage = U::RENDER_ATTACHMENT | U::TEXTURE_BINDING;
            (
                texture(device, "jittered frame", size, lit, usage).1,
                texture(device, "motion", size, MOTION_FORMAT, usage).1,
            )
        });
        Ok(Self { color, color_view, depth_view, hdr, ms, taa, samples: samples.max(1) })
    }

    /// Samples per pixel of the lighting pass.
    pub(crate) fn samples(&self) -> u32 {
        self.samples
    }

    /// The colour attachment of the lighting pass (multisampled with MSAA).
    pub(crate) fn pass_color_view(&self) -> &wgpu::TextureView {
        match (&self.ms, &self.taa) {
            (Some((c, _)), _) => c,
            (None, Some((t, _))) => t,
            (None, None) => self.lit_view(),
        }
    }

    /// The jittered frame the TAA pass resolves (TAA only).
    pub(crate) fn taa_input(&self) -> Option<&wgpu::TextureView> {
        self.taa.as_ref().map(|(t, _)| t)
    }

    /// The wind's motion target (TAA only).
    pub(crate) fn motion_view(&self) -> Option<&wgpu::TextureView> {
        self.taa.as_ref().map(|(_, m)| m)
    }

    /// What the lighting pass's pipelines draw into.
    pub(crate) fn lit_target(&self) -> LitTarget {
        LitTarget { format: self.lit_format(), samples: self.samples, motion: self.taa.is_some() }
    }

    /// The colour attachments of a pass in the lighting pass's targets: the lit colour
    /// (loaded or cleared to black) and, with TAA, the motion target (cleared to no motion
    /// with the colour).
    pub(crate) fn pass_attachments(&self, clear: bool) -> Vec<Option<wgpu::RenderPassColorAttachment<'_>>> {
        let ops = |c| wgpu::Operations {
            load: if clear { wgpu::LoadOp::Clear(c) } else { wgpu::LoadOp::Load },
            store: wgpu::StoreOp::Store,
        };
        let mut out = vec![Some(wgpu::RenderPassColorAttachment {
            view: self.pass_color_view(),
            depth_slice: None,
            resolve_target: self.resolve_view(),
            ops: ops(wgpu::Color::BLACK),
        })];
        if let Some(m) = self.motion_view() {
            out.push(Some(wgpu::RenderPassColorAttachment {
                view: m,
                depth_slice: None,
                resolve_target: None,
                ops: ops(wgpu::Color::TRANSPARENT),
            }));
        }
        out
    }

    /// Where the lighting pass resolves to (MSAA only).
    pub(crate) fn resolve_view(&self) -> Option<&wgpu::TextureView> {
        self.ms.as_ref().map(|_| self.lit_view())
    }

    /// The depth attachment of the lighting pass and the pre-pass.
    pub(crate) fn pass_depth_view(&self) -> &wgpu::TextureView {
        self.ms.as_ref().map_or(&self.depth_view, |(_, d)| d)
    }

    /// Width and height.
    pub(crate) fn size(&self) -> (u32, u32) {
        (self.color.width(), self.color.height())
    }

    /// Where the lighting pass draws: the HDR texture, or the 8-bit one.
    pub(crate) fn lit_view(&self) -> &wgpu::TextureView {
        self.hdr.as_ref().map_or(&self.color_view, |(_, v)| v)
    }

    /// Format of [`FrameTargets::lit_view`].
    pub(crate) fn lit_format(&self) -> wgpu::TextureFormat {
        if self.hdr.is_some() { HDR_FORMAT } else { COLOR_FORMAT }
    }

    /// The HDR frame as linear RGBA f32 (waits for the GPU); `None` on the 8-bit path.
    pub(crate) fn read_hdr(&self, gpu: &Gpu) -> Result<Option<Vec<f32>>, LightingError> {
        let Some((texture, _)) = &self.hdr else { return Ok(None) };
        let (w, h) = (texture.width(), texture.height());
        let bytes = gpu.read_texture(texture, 8)?;
        let mut out = Vec::with_capacity((w * h * 4) as usize);
        for c in bytes.chunks_exact(2) {
            out.push(half::f16::from_le_bytes([c[0], c[1]]).to_f32());
        }
        Ok(Some(out))
    }
}
