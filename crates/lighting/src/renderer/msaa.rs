//! Whether the adapter can multisample the frame's targets as a config asks.

use crate::error::LightingError;
use crate::gpu::Gpu;
use crate::settings::RendererConfig;
use crate::targets::COLOR_FORMAT;

/// The MSAA sample count of a config, if the adapter supports it for the frame's formats.
pub(super) fn check_msaa(gpu: &Gpu, config: &RendererConfig) -> Result<u32, LightingError> {
    let n = config.msaa.max(1);
    if n == 1 {
        return Ok(1);
    }
    let lit = if config.hdr { crate::targets::HDR_FORMAT } else { COLOR_FORMAT };
    let ok = |n: u32| {
        [lit, crate::targets::DEPTH_FORMAT]
            .iter()
            .all(|f| gpu.adapter.get_texture_format_features(*f).flags.sample_count_supported(n))
    };
    if !ok(n) {
        let have: Vec<String> = [2, 4, 8, 16].into_iter().filter(|&k| ok(k)).map(|k| format!("msaa{k}")).collect();
        return Err(LightingError::Invalid(format!(
            "msaa{n} is not supported by {} for these targets (supported: none{}{})",
            gpu.info.name,
            if have.is_empty() { "" } else { ", " },
            have.join(", ")
        )));
    }
    Ok(n)
}
