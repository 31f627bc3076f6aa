//! A GPU validation error becomes a clear `LightingError` from `Gpu::wait`, not a panic.

use sylva_lighting::{Gpu, LightingError};

#[test]
fn validation_errors_are_reported_not_panicked() {
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    assert!(gpu.wait().is_ok());
    // MAP_READ may only be combined with COPY_DST: invalid on every adapter.
    let _bad = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("invalid on purpose"),
        size: 64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::VERTEX,
        mapped_at_creation: false,
    });
    match gpu.wait() {
        Err(LightingError::Device(msg)) => {
            assert!(msg.contains("invalid on purpose") || msg.to_lowercase().contains("usage"), "{msg}");
            assert!(!msg.contains('\n'), "multi-line message: {msg}");
        }
        other => panic!("expected a device error, got {other:?}"),
    }
}
