//! Temporal anti-aliasing: the lighting pass draws each frame with a sub-pixel jitter (a
//! Halton (2, 3) sequence of 16 offsets) into its own texture; this full-screen pass finds
//! each pixel in the previous frame by depth, limits that history to the current
//! neighbourhood's colour range and blends it in, writing the lit target (what tone mapping
//! and read-back see) and the history for the next frame.

use glam::{DMat4, DVec3, Mat4, Vec2};
use sylva_population::Camera;

use super::blit::fullscreen_pipeline_targets;
use crate::shaders;
use crate::targets::FrameTargets;

/// Format of the history textures (linear colour; filterable for the Catmull-Rom taps).
const HISTORY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Offsets in one jitter cycle.
pub(crate) const JITTER_CYCLE: u32 = 16;
/// Weight of the new frame once the history is full: an exponential average of about
/// (2 − α) / α = 19 frames, a little more than a jitter cycle.
const ALPHA: f32 = 0.1;
/// Mip bias of material textures under TAA: the jittered frames together resolve what a
/// finer mip shows, as a supersampled frame would.
/// Two levels: the footprint of a 4×4 supersampled frame's texel, as the 16 offsets of a
/// jitter cycle sample the pixel (`bench aa`: FLIP against the truth 0.069 at −2, 0.087 at
/// −1, 0.123 at 0).
pub(crate) const MIP_BIAS: f32 = -2.0;

/// Relative difference between the distance the history saw and the one this pixel's
/// surface had then, from which the history is let go (fully at twice that).
const DEPTH_TOLERANCE: f32 = 0.1;
/// Half-width of the neighbourhood's colour box, in standard deviations.
const GAMMA: f32 = 1.0;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct TaaUniform {
    unproject: [[f32; 4]; 4],
    prev_view_proj: [[f32; 4]; 4],
    eye_delta: [f32; 3],
    depth_tolerance: f32,
    alpha: f32,
    gamma: f32,
    _pad: [f32; 2],
}

/// The i-th element (from 1) of the van der Corput sequence in `base`.
fn halton(mut i: u32, base: u32) -> f32 {
    let (mut f, mut r) = (1.0f32, 0.0f32);
    while i > 0 {
        f /= base as f32;
        r += f * (i % base) as f32;
        i /= base;
    }
    r
}

/// The jitter of frame `n` in pixels, within (−0.5, 0.5)².
pub(crate) fn jitter_pixels(n: u32) -> Vec2 {
    let i = n % JITTER_CYCLE + 1;
    Vec2::new(halton(i, 2), halton(i, 3)) - 0.5
}

/// A camera's unjittered, camera-relative view-projection in f64.
fn view_proj(c: &Camera) -> DMat4 {
    (c.projection() * c.view_rotation()).as_dmat4()
}

/// How a pixel of this frame is found in the previous one: its NDC and depth →
/// position relative to this eye → relative to the previous eye → the previous clip space.
/// The eyes' difference is taken in f64 (it is small, the eyes need not be).
#[derive(Debug, Clone, Copy)]
struct Reprojection {
    unproject: DMat4,
    prev_view_proj: DMat4,
    eye_delta: DVec3,
}

impl Reprojection {
    /// Each camera as its camera-relative view-projection and its eye.
    fn new(prev: (DMat4, DVec3), current: (DMat4, DVec3)) -> Self {
        Self { unproject: current.0.inverse(), prev_view_proj: prev.0, eye_delta: current.1 - prev.1 }
    }

    /// What `fs_taa` computes: the previous NDC of the surface at `ndc` (x, y, depth), and
    /// its distance from the previous eye.
    #[cfg(test)]
    fn apply(&self, ndc: DVec3) -> (DVec3, f64) {
        let then = self.unproject.project_point3(ndc) + self.eye_delta;
        (self.prev_view_proj.project_point3(then), then.length())
    }
}

/// The pass: pipeline, uniform, the two history textures and which one holds the last frame.
pub(crate) struct TaaPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    sampler: wgpu::Sampler,
    history: [wgpu::TextureView; 2],
    /// `binds[i]` reads `history[i]` and goes with writing `history[1 − i]`.
    binds: [wgpu::BindGroup; 2],
    /// The history texture holding the last frame.
    last: usize,
    /// Frames blended since the history was reset.
    frames: u32,
    /// Index of the next frame's jitter in the cycle: counts frames as `frames` does, but
    /// may be set, so that a walk's frame `i` gets the same jitter however many frames a
    /// run drew before it (a shard of a walk starts mid-way).
    jitter_index: u32,
    /// The previous frame's camera-relative view-projection and eye.
    prev: Option<(DMat4, DVec3)>,
    /// The previous frame's time (the wind's clock): the wind's motion is taken from it.
    prev_time: Option<f32>,
}

fn entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry { binding, visibility: wgpu::ShaderStages::FRAGMENT, ty, count: None }
}

fn texture_entry(binding: u32, sample_type: wgpu::TextureSampleType) -> wgpu::BindGroupLayoutEntry {
    entry(
        binding,
        wgpu::BindingType::Texture { sample_type, view_dimension: wgpu::TextureViewDimension::D2, multisampled: false },
    )
}

impl TaaPass {
    /// The pass for `targets` (made with TAA), writing the lit target of `output` format.
    pub(crate) fn new(device: &wgpu::Device, targets: &FrameTargets, output: wgpu::TextureFormat) -> Self {
        let module = shaders::TAA.module(device);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("taa"),
            entries: &[
                texture_entry(0, wgpu::TextureSampleType::Float { filterable: false }),
                texture_entry(1, wgpu::TextureSampleType::Float { filterable: false }),
                texture_entry(2, wgpu::TextureSampleType::Float { filterable: true }),
                entry(3, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering)),
                texture_entry(5, wgpu::TextureSampleType::Float { filterable: false }),
                entry(
                    4,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                ),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("taa"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let outputs = [Some(output.into()), Some(HISTORY_FORMAT.into())];
        let pipeline = fullscreen_pipeline_targets(device, "taa", Some(&pipeline_layout), &module, "fs_taa", &outputs);
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("taa"),
            size: std::mem::size_of::<TaaUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("taa history"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let (history, binds) = Self::history(device, &layout, targets, &uniform, &sampler);
        Self {
            pipeline,
            layout,
            uniform,
            sampler,
            history,
            binds,
            last: 0,
            frames: 0,
            jitter_index: 0,
            prev: None,
            prev_time: None,
        }
    }

    fn history(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        targets: &FrameTargets,
        uniform: &wgpu::Buffer,
        sampler: &wgpu::Sampler,
    ) -> ([wgpu::TextureView; 2], [wgpu::BindGroup; 2]) {
        let (w, h) = targets.size();
        let make = |label: &str| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: HISTORY_FORMAT,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        let history = [make("taa history 0"), make("taa history 1")];
        let current = targets.taa_input().expect("targets made with TAA");
        let bind = |read: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("taa"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(current) },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(targets.pass_depth_view()),
                    },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(read) },
                    wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::Sampler(sampler) },
                    wgpu::BindGroupEntry { binding: 4, resource: uniform.as_entire_binding() },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: wgpu::BindingResource::TextureView(
                            targets.motion_view().expect("targets made with TAA"),
                        ),
                    },
                ],
            })
        };
        let binds = [bind(&history[0]), bind(&history[1])];
        (history, binds)
    }

    /// Rebinds to new targets (a resize) and forgets the history.
    pub(crate) fn resize(&mut self, device: &wgpu::Device, targets: &FrameTargets) {
        (self.history, self.binds) = Self::history(device, &self.layout, targets, &self.uniform, &self.sampler);
        self.reset();
    }

    /// Forgets the history: the next frame is shown as drawn (a cut, or a new scene).
    pub(crate) fn reset(&mut self) {
        (self.frames, self.jitter_index, self.prev, self.prev_time) = (0, 0, None, None);
    }

    /// Sets the jitter of the next frame to the cycle's offset `index` (modulo the cycle);
    /// the history is kept.
    pub(crate) fn set_jitter_index(&mut self, index: u32) {
        self.jitter_index = index % JITTER_CYCLE;
    }

    /// The next frame's projection jitter, as a clip-space translation for a frame of
    /// `(width, height)` pixels (NDC y points up, pixel rows down).
    pub(crate) fn jitter_matrix(&self, (width, height): (u32, u32)) -> Mat4 {
        let j = self.jitter_ndc((width, height));
        Mat4::from_translation(j.extend(0.0))
    }

    fn jitter_ndc(&self, (width, height): (u32, u32)) -> Vec2 {
        let px = jitter_pixels(self.jitter_index);
        Vec2::new(2.0 * px.x / width as f32, -2.0 * px.y / height as f32)
    }

    /// The time of the frame the history holds (`None` before the first, or after a reset).
    pub(crate) fn prev_time(&self) -> Option<f32> {
        self.prev_time
    }

    /// Records the resolve of the frame just drawn with `camera` at `time` into `output`.
    pub(crate) fn record(
        &mut self,
        queue: &wgpu::Queue,
        enc: &mut wgpu::CommandEncoder,
        output: &wgpu::TextureView,
        (camera, time): (&Camera, f32),
    ) {
        let (vp, eye) = (view_proj(camera), camera.eye.as_dvec3());
        let (r, alpha) = match self.prev {
            Some(prev) => (Reprojection::new(prev, (vp, eye)), (1.0 / (self.frames + 1) as f32).max(ALPHA)),
            None => (Reprojection::new((vp, eye), (vp, eye)), 1.0),
        };
        let u = TaaUniform {
            unproject: r.unproject.as_mat4().to_cols_array_2d(),
            prev_view_proj: r.prev_view_proj.as_mat4().to_cols_array_2d(),
            eye_delta: r.eye_delta.as_vec3().to_array(),
            depth_tolerance: DEPTH_TOLERANCE,
            alpha,
            gamma: GAMMA,
            _pad: [0.0; 2],
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        let write = 1 - self.last;
        let attachment = |view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })
        };
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("taa"),
                color_attachments: &[attachment(output), attachment(&self.history[write])],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.binds[self.last], &[]);
            pass.draw(0..3, 0..1);
        }
        self.last = write;
        self.frames = self.frames.saturating_add(1);
        self.jitter_index = (self.jitter_index + 1) % JITTER_CYCLE;
        self.prev = Some((vp, eye));
        self.prev_time = Some(time);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The jitter covers the pixel evenly: 16 distinct offsets inside it, averaging its centre.
    #[test]
    fn jitter_cycle_covers_the_pixel() {
        let js: Vec<Vec2> = (0..JITTER_CYCLE).map(jitter_pixels).collect();
        let mean = js.iter().copied().sum::<Vec2>() / js.len() as f32;
        assert!(mean.abs().max_element() < 0.05, "{mean}");
        for (i, a) in js.iter().enumerate() {
            assert!(a.abs().max_element() < 0.5, "{a}");
            for b in &js[i + 1..] {
                assert!(a.distance(*b) > 0.05, "{a} {b}");
            }
        }
        // Each quarter of the pixel gets a quarter of the offsets.
        for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let n = js.iter().filter(|j| j.x * sx > 0.0 && j.y * sy > 0.0).count();
            assert!((3..=5).contains(&n), "{n}");
        }
        assert_eq!(jitter_pixels(0), jitter_pixels(JITTER_CYCLE));
    }

    /// A world point seen by this frame's camera lands, through the reprojection, where the
    /// previous camera saw it: also at survey-sized coordinates, and after a turn.
    #[test]
    fn reprojection_finds_the_point_in_the_previous_frame() {
        for base in [glam::Vec3::ZERO, glam::Vec3::new(5.0e5, 300.0, -4.0e5)] {
            let prev = Camera {
                eye: base + glam::Vec3::new(0.0, 1.7, 0.0),
                target: base + glam::Vec3::new(0.0, 1.5, -10.0),
                fov_y_deg: 60.0,
                aspect: 16.0 / 9.0,
                near: 0.1,
                far: 600.0,
            };
            let cur = Camera {
                eye: prev.eye + glam::Vec3::new(0.3, 0.02, -0.5),
                target: prev.target + glam::Vec3::new(2.0, 0.0, 0.0),
                ..prev
            };
            let r = Reprojection::new((view_proj(&prev), prev.eye.as_dvec3()), (view_proj(&cur), cur.eye.as_dvec3()));
            for p in [
                glam::DVec3::new(1.0, 1.0, -8.0),
                glam::DVec3::new(-3.0, 4.0, -30.0),
                glam::DVec3::new(0.5, 0.0, -200.0),
            ] {
                let world = base.as_dvec3() + p;
                let ndc = |c: &Camera| view_proj(c).project_point3(world - c.eye.as_dvec3());
                let (now, then) = (ndc(&cur), ndc(&prev));
                let (got, distance) = r.apply(now);
                assert!(got.truncate().distance(then.truncate()) < 1e-3, "{p}: {got} against {then}");
                let d = (world - prev.eye.as_dvec3()).length();
                assert!((distance - d).abs() < 1e-3 * d, "{p}: distance {distance} against {d}");
            }
        }
    }
}
