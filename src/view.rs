//! `sylva view`: an interactive window (winit + wgpu surface). Mouse-look with the left button
//! held, WASD to fly (Space/Shift up/down, Ctrl faster), arrow keys move the sun, 1–8 toggle
//! the effects, +/− change the LOD quality, L toggles LOD, Esc quits. Frame time and counts
//! are shown in the title bar. Resizes, minimising and lost or outdated surfaces are handled.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use glam::Vec3;
use sylva_lighting::model::Effects;
use sylva_lighting::{FrameSettings, Gpu, shaders};
use sylva_population::{Camera, LodSettings};
use winit::application::ApplicationHandler;
use winit::event::{DeviceEvent, ElementState, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

use crate::frame::{Frames, draw_frame, frames_with};
use crate::scene::Scene;

/// Arguments of `sylva view`.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// Plants of the built-in scene.
    #[arg(long, default_value_t = 2000)]
    pub plants: usize,
    /// Scene file (TOML) instead of the built-in scene.
    #[arg(long)]
    pub scene: Option<std::path::PathBuf>,
    /// Close after this many frames (for smoke tests); 0 runs until closed.
    #[arg(long, default_value_t = 0)]
    pub frames: u64,
}

struct Gfx {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    frames: Frames,
    blit: wgpu::RenderPipeline,
    blit_layout: wgpu::BindGroupLayout,
    blit_bind: wgpu::BindGroup,
    sampler: wgpu::Sampler,
}

struct App {
    scene: Scene,
    args: ViewArgs,
    gfx: Option<Gfx>,
    error: Option<anyhow::Error>,
    eye: Vec3,
    yaw: f32,
    pitch: f32,
    sun: (f32, f32),
    effects: Effects,
    quality: f32,
    lod: bool,
    keys: std::collections::HashSet<KeyCode>,
    looking: bool,
    last: Instant,
    drawn: u64,
    ms: f64,
}

fn blit_bind(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    view: &wgpu::TextureView,
    sampler: &wgpu::Sampler,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("blit"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(view) },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(sampler) },
        ],
    })
}

impl App {
    fn init(&mut self, event_loop: &ActiveEventLoop) -> Result<Gfx> {
        let attrs =
            Window::default_attributes().with_title("sylva").with_inner_size(winit::dpi::LogicalSize::new(1024, 576));
        let window = Arc::new(event_loop.create_window(attrs).context("creating the window")?);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(
            event_loop.owned_display_handle(),
        )));
        let surface =
            instance.create_surface(window.clone()).map_err(|e| anyhow!("creating the window surface: {e}"))?;
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all().with_env()));
        let adapter = adapters
            .into_iter()
            .filter(|a| a.is_surface_supported(&surface))
            .max_by_key(|a| sylva_lighting::gpu::adapter_score(&a.get_info()))
            .ok_or_else(|| anyhow!("{}", sylva_lighting::gpu::NO_ADAPTER_HELP))?;
        let gpu = Gpu::from_adapter(instance, adapter)?;
        let size = window.inner_size();
        let caps = surface.get_capabilities(&gpu.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| f.is_srgb())
            .or(caps.formats.first().copied())
            .ok_or_else(|| anyhow!("the surface offers no format"))?;
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            color_space: wgpu::SurfaceColorSpace::Auto,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
        };
        surface.configure(&gpu.device, &config);
        let frames = frames_with(&gpu, &self.scene, config.width, config.height, LodSettings::default())?;
        let device = &gpu.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("blit"),
            source: wgpu::ShaderSource::Wgsl(shaders::BLIT.into()),
        });
        let blit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blit"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blit"),
            bind_group_layouts: &[Some(&blit_layout)],
            immediate_size: 0,
        });
        let blit =
            sylva_lighting::fullscreen_pipeline(device, "blit", Some(&pl), &module, ("vs_blit", "fs_blit"), format);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let blit_bind = blit_bind(device, &blit_layout, frames.renderer.color_view(), &sampler);
        Ok(Gfx { window, surface, config, gpu, frames, blit, blit_layout, blit_bind, sampler })
    }

    fn camera(&self, aspect: f32) -> Camera {
        let dir = Vec3::new(self.yaw.sin() * self.pitch.cos(), self.pitch.sin(), -self.yaw.cos() * self.pitch.cos());
        Camera { eye: self.eye, target: self.eye + dir, fov_y_deg: 60.0, aspect, near: 0.1, far: 700.0 }
    }

    fn step(&mut self, dt: f32) {
        let fwd = Vec3::new(self.yaw.sin(), 0.0, -self.yaw.cos());
        let right = Vec3::new(self.yaw.cos(), 0.0, self.yaw.sin());
        let speed = if self.keys.contains(&KeyCode::ControlLeft) { 30.0 } else { 6.0 } * dt;
        let k = |c| self.keys.contains(&c) as i32 as f32;
        let mv = fwd * (k(KeyCode::KeyW) - k(KeyCode::KeyS))
            + right * (k(KeyCode::KeyD) - k(KeyCode::KeyA))
            + Vec3::Y * (k(KeyCode::Space) - k(KeyCode::ShiftLeft));
        self.eye += mv * speed;
        let ground = self.scene.terrain.height(self.eye.x, self.eye.z) + 0.3;
        self.eye.y = self.eye.y.max(ground);
        self.sun.0 += (k(KeyCode::ArrowRight) - k(KeyCode::ArrowLeft)) * 40.0 * dt;
        self.sun.1 = (self.sun.1 + (k(KeyCode::ArrowUp) - k(KeyCode::ArrowDown)) * 20.0 * dt).clamp(-10.0, 90.0);
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let dt = self.last.elapsed().as_secs_f32().min(0.5);
        self.last = Instant::now();
        self.step(dt);
        let cam = self.camera(0.0);
        let (sun, effects, quality, lod) = (self.sun, self.effects, self.quality, self.lod);
        let Some(g) = self.gfx.as_mut() else { return Ok(()) };
        if g.config.width == 0 || g.config.height == 0 {
            return Ok(()); // minimised
        }
        let frame = match g.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return Ok(()),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                g.surface.configure(&g.gpu.device, &g.config);
                return Ok(());
            }
            other => return Err(anyhow!("acquiring a frame: {other:?}")),
        };
        let aspect = g.config.width as f32 / g.config.height as f32;
        let mut s = FrameSettings::daylight(Camera { aspect, ..cam }, FrameSettings::sun_direction(sun.0, sun.1));
        s.effects = effects;
        g.frames.lod.settings.quality = quality;
        g.frames.lod.settings.enabled = lod;
        let t = Instant::now();
        let stats = draw_frame(&g.gpu, &mut g.frames, &self.scene, &s)?;
        let view = frame.texture.create_view(&Default::default());
        let mut enc = g.gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("blit"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&g.blit);
            pass.set_bind_group(0, &g.blit_bind, &[]);
            pass.draw(0..3, 0..1);
        }
        g.gpu.queue.submit([enc.finish()]);
        g.window.pre_present_notify();
        g.gpu.queue.present(frame);
        g.gpu.wait()?;
        self.ms = self.ms * 0.8 + t.elapsed().as_secs_f64() * 1e3 * 0.2;
        g.window.set_title(&format!(
            "sylva — {:.0} ms — {} plants, {} k triangles, {} k points, {} draws — quality {quality:.2}{} — sun {:.0}°/{:.0}°",
            self.ms,
            stats.instances,
            stats.triangles / 1000,
            stats.points / 1000,
            stats.draw_calls,
            if lod { "" } else { " (LOD off)" },
            sun.0,
            sun.1
        ));
        self.drawn += 1;
        if self.args.frames > 0 && self.drawn >= self.args.frames {
            event_loop.exit();
        } else {
            g.window.request_redraw();
        }
        Ok(())
    }

    fn key(&mut self, code: KeyCode, event_loop: &ActiveEventLoop) {
        let toggle = |e: &mut Effects, i: usize| {
            let flags = [
                &mut e.ambient,
                &mut e.diffuse,
                &mut e.shift,
                &mut e.specular,
                &mut e.align,
                &mut e.shadows,
                &mut e.luminance,
                &mut e.translucency,
            ];
            if let Some(f) = flags.into_iter().nth(i) {
                *f = !*f;
            }
        };
        match code {
            KeyCode::Escape => event_loop.exit(),
            KeyCode::Digit1
            | KeyCode::Digit2
            | KeyCode::Digit3
            | KeyCode::Digit4
            | KeyCode::Digit5
            | KeyCode::Digit6
            | KeyCode::Digit7
            | KeyCode::Digit8 => {
                let i = [
                    KeyCode::Digit1,
                    KeyCode::Digit2,
                    KeyCode::Digit3,
                    KeyCode::Digit4,
                    KeyCode::Digit5,
                    KeyCode::Digit6,
                    KeyCode::Digit7,
                    KeyCode::Digit8,
                ]
                .iter()
                .position(|k| *k == code)
                .unwrap_or(0);
                toggle(&mut self.effects, i);
            }
            KeyCode::Equal | KeyCode::NumpadAdd => self.quality = (self.quality * 1.25).min(8.0),
            KeyCode::Minus | KeyCode::NumpadSubtract => self.quality = (self.quality / 1.25).max(0.1),
            KeyCode::KeyL => self.lod = !self.lod,
            _ => {}
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        match self.init(event_loop) {
            Ok(g) => {
                g.window.request_redraw();
                self.gfx = Some(g);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(g) = self.gfx.as_mut() {
                    g.config.width = size.width;
                    g.config.height = size.height;
                    if size.width > 0 && size.height > 0 {
                        g.surface.configure(&g.gpu.device, &g.config);
                        if let Err(e) = g.frames.renderer.resize(&g.gpu, size.width, size.height) {
                            self.error = Some(e.into());
                            event_loop.exit();
                            return;
                        }
                        g.frames.lod.settings.viewport_height = size.height as f32;
                        g.blit_bind =
                            blit_bind(&g.gpu.device, &g.blit_layout, g.frames.renderer.color_view(), &g.sampler);
                        g.window.request_redraw();
                    }
                }
            }
            WindowEvent::KeyboardInput { event, .. } => {
                if let PhysicalKey::Code(code) = event.physical_key {
                    if event.state == ElementState::Pressed {
                        self.keys.insert(code);
                        if !event.repeat {
                            self.key(code, event_loop);
                        }
                    } else {
                        self.keys.remove(&code);
                    }
                }
            }
            WindowEvent::MouseInput { state, button: MouseButton::Left, .. } => {
                self.looking = state == ElementState::Pressed
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(event_loop) {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
            _ => {}
        }
    }

    fn device_event(&mut self, _event_loop: &ActiveEventLoop, _id: winit::event::DeviceId, event: DeviceEvent) {
        if let DeviceEvent::MouseMotion { delta } = event
            && self.looking
        {
            self.yaw += delta.0 as f32 * 0.003;
            self.pitch = (self.pitch - delta.1 as f32 * 0.003).clamp(-1.5, 1.5);
        }
    }
}

/// Runs `sylva view`.
pub fn view(args: ViewArgs) -> Result<()> {
    let scene = match &args.scene {
        Some(p) => crate::scene_file::load_scene_file(p)?.scene,
        None => Scene::default_scene(args.plants, 1)?,
    };
    let eye = scene.eye_at(0.0, scene.terrain.size * 0.5 - 8.0, 1.7);
    let event_loop = EventLoop::new()
        .map_err(|e| anyhow!("no window system ({e}); `sylva view` needs a display, `sylva fly` runs headless"))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        scene,
        args,
        gfx: None,
        error: None,
        eye,
        yaw: 0.0,
        pitch: 0.0,
        sun: (215.0, 25.0),
        effects: Effects::ALL,
        quality: 1.0,
        lod: true,
        keys: Default::default(),
        looking: false,
        last: Instant::now(),
        drawn: 0,
        ms: 0.0,
    };
    event_loop.run_app(&mut app).map_err(|e| anyhow!("event loop: {e}"))?;
    match app.error {
        Some(e) => Err(e),
        None => {
            eprintln!("{} frames shown", app.drawn);
            Ok(())
        }
    }
}
