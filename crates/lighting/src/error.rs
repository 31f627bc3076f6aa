//! Errors of the GPU side: adapters, devices, shaders, read-backs.

/// The message for a machine without any usable adapter.
pub const NO_ADAPTER_HELP: &str = "no GPU adapter found: install a Vulkan driver (Debian/Ubuntu: \
`apt-get install mesa-vulkan-drivers libvulkan1` for the lavapipe software driver) or Mesa's GL \
(`apt-get install libegl1 libgl1-mesa-dri` for llvmpipe); WGPU_BACKEND=vulkan|gl picks a backend";

/// Errors of the GPU side.
#[derive(Debug, thiserror::Error)]
pub enum LightingError {
    /// No adapter at all.
    #[error("{}", NO_ADAPTER_HELP)]
    NoAdapter,
    /// Device creation, loss, mapping or validation.
    #[error("GPU: {0}")]
    Device(String),
    /// Bad input to the renderer.
    #[error("{0}")]
    Invalid(String),
}
