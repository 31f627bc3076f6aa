//! Headless GPU context: adapter choice (hardware first), device creation and readback.

use image::RgbaImage;

use crate::error::LightingError;

/// Device, queue and what was chosen.
pub struct Gpu {
    /// The wgpu instance.
    pub instance: wgpu::Instance,
    /// The chosen adapter.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter name, backend and type.
    pub info: wgpu::AdapterInfo,
    /// The first uncaptured device error or loss, reported by [`Gpu::wait`].
    fault: std::sync::Arc<std::sync::Mutex<Option<String>>>,
}

/// Ranks adapters: hardware before software, then Vulkan/Metal/DX12 before GL.
pub fn adapter_score(info: &wgpu::AdapterInfo) -> u32 {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 50,
        wgpu::DeviceType::IntegratedGpu => 40,
        wgpu::DeviceType::VirtualGpu => 30,
        wgpu::DeviceType::Other => 20,
        wgpu::DeviceType::Cpu => 10,
    };
    let backend = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 2,
        wgpu::Backend::Gl => 1,
        _ => 0,
    };
    kind + backend
}

/// Checks a `WGPU_BACKEND` value: a comma-separated list of backend names.
fn check_backends(value: &str) -> Result<(), LightingError> {
    const KNOWN: [&str; 7] = ["vulkan", "gl", "metal", "dx12", "webgpu", "primary", "secondary"];
    let bad: Vec<&str> =
        value.split(',').map(str::trim).filter(|b| !KNOWN.contains(&b.to_lowercase().as_str())).collect();
    if bad.is_empty() {
        Ok(())
    } else {
        Err(LightingError::Invalid(format!(
            "WGPU_BACKEND={value}: unknown backend `{}`; use {} (comma-separated)",
            bad.join("`, `"),
            KNOWN.join(", ")
        )))
    }
}

impl Gpu {
    /// Creates a headless device on the best adapter. `WGPU_BACKEND` limits the backends
    /// searched and `WGPU_ADAPTER_NAME` (a substring) picks an adapter by name.
    pub fn headless() -> Result<Gpu, LightingError> {
        if let Ok(b) = std::env::var("WGPU_BACKEND") {
            check_backends(&b)?;
        }
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let backends = wgpu::Backends::all().with_env();
        let adapters = pollster::block_on(instance.enumerate_adapters(backends));
        let wanted = std::env::var("WGPU_ADAPTER_NAME").ok().map(|s| s.to_lowercase());
        let names: Vec<String> =
            adapters.iter().map(|a| a.get_info()).map(|i| format!("{} ({:?})", i.name, i.backend)).collect();
        let adapter = adapters
            .into_iter()
            .filter(|a| wanted.as_ref().is_none_or(|w| a.get_info().name.to_lowercase().contains(w)))
            .max_by_key(|a| adapter_score(&a.get_info()));
        let adapter = match (adapter, wanted) {
            (Some(a), _) => a,
            (None, Some(w)) if !names.is_empty() => {
                return Err(LightingError::Invalid(format!(
                    "WGPU_ADAPTER_NAME={w}: no adapter's name contains it; adapters here: {}",
                    names.join(", ")
                )));
            }
            (None, _) => return Err(LightingError::NoAdapter),
        };
        Self::from_adapter(instance, adapter)
    }

    /// Creates the device on a given adapter, asking for its full limits.
    pub fn from_adapter(instance: wgpu::Instance, adapter: wgpu::Adapter) -> Result<Gpu, LightingError> {
        let info = adapter.get_info();
        let optional = wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sylva"),
            required_features: adapter.features() & optional,
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| LightingError::Device(format!("{} ({:?}): {e}", info.name, info.backend)))?;
        // Errors and device loss end the program with a message instead of wgpu's panic.
        let fault = std::sync::Arc::new(std::sync::Mutex::new(None::<String>));
        let f = fault.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| {
            let msg = match &e {
                wgpu::Error::OutOfMemory { .. } => "out of GPU memory".to_string(),
                other => {
                    use std::error::Error as _;
                    let mut m = other.to_string();
                    let mut src = other.source();
                    while let Some(e) = src {
                        m = format!("{m}: {e}");
                        src = e.source();
                    }
                    m.split_whitespace().collect::<Vec<_>>().join(" ")
                }
            };
            if let Ok(mut g) = f.lock() {
                g.get_or_insert(msg);
            }
        }));
        let f = fault.clone();
        device.set_device_lost_callback(move |reason, msg| {
            if let Ok(mut g) = f.lock() {
                g.get_or_insert(format!("device lost ({reason:?}): {msg}"));
            }
        });
        Ok(Gpu { instance, adapter, device, queue, info, fault })
    }

    /// One line naming the adapter, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Gl, Cpu)`.
    pub fn describe(&self) -> String {
        format!("{} ({:?}, {:?})", self.info.name, self.info.backend, self.info.device_type)
    }

    /// Waits for all submitted work; reports a device error or loss seen since.
    pub fn wait(&self) -> Result<(), LightingError> {
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: None })
            .map_err(|e| LightingError::Device(format!("waiting for the GPU: {e}")))?;
        self.check()
    }

    /// The first device error or loss since the device was created, if any.
    pub fn check(&self) -> Result<(), LightingError> {
        match self.fault.lock().ok().and_then(|g| g.clone()) {
            Some(msg) => Err(LightingError::Device(format!("{} on {}", msg, self.info.name))),
            None => Ok(()),
        }
    }

    /// Reads an `Rgba8Unorm(Srgb)` texture back into an image (waits for the GPU).
    pub fn read_rgba8(&self, texture: &wgpu::Texture) -> Result<RgbaImage, LightingError> {
        let bytes = self.read_texture(texture, 4)?;
        RgbaImage::from_raw(texture.width(), texture.height(), bytes)
            .ok_or_else(|| LightingError::Device("readback size mismatch".into()))
    }

    /// Reads a texture of `bytes_per_texel` back, every layer or slice, rows unpadded (they
    /// are padded to 256 bytes on the GPU side).
    pub fn read_texture(&self, texture: &wgpu::Texture, bytes_per_texel: u32) -> Result<Vec<u8>, LightingError> {
        let (w, h) = (texture.width(), texture.height() * texture.depth_or_array_layers());
        let (rows, layers) = (texture.height(), texture.depth_or_array_layers());
        let unpadded = w * bytes_per_texel;
        let padded = unpadded.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: padded as u64 * h as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(rows),
                },
            },
            wgpu::Extent3d { width: w, height: rows, depth_or_array_layers: layers },
        );
        self.queue.submit([enc.finish()]);
        let bytes = self.map_read(&buffer)?;
        let mut out = Vec::with_capacity((unpadded * h) as usize);
        for row in bytes.chunks_exact(padded as usize) {
            out.extend_from_slice(&row[..unpadded as usize]);
        }
        Ok(out)
    }

    /// Copies the first `size` bytes of a `COPY_SRC` buffer back (waits for the GPU).
    pub fn read_buffer(&self, source: &wgpu::Buffer, size: u64) -> Result<Vec<u8>, LightingError> {
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("buffer readback"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(source, 0, &buffer, 0, size);
        self.queue.submit([enc.finish()]);
        self.map_read(&buffer)
    }

    /// Maps a `MAP_READ` buffer and copies its contents out.
    pub fn map_read(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>, LightingError> {
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|_| LightingError::Device("map callback dropped".into()))?
            .map_err(|e| LightingError::Device(format!("mapping a buffer: {e}")))?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| LightingError::Device(format!("reading a mapped buffer: {e}")))?
            .to_vec();
        buffer.unmap();
        Ok(data)
    }
}
