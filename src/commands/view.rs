//! `sylva view`: an interactive window (winit + wgpu surface). Mouse-look with the left button
//! held, WASD to fly (Space/Shift up/down, Ctrl faster), arrow keys move the sun, 1–9 toggle
//! the effects (in `Effects::NAMES` order), +/− change the LOD quality, L toggles LOD, M cycles
//! the anti-aliasing, P walks the scene's camera path, Esc quits. A scene file's sun, camera path and cell size
//! are used. Frame time and counts are shown in the title bar. Resizes, minimising and lost
//! or outdated surfaces are handled.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use glam::Vec3;
use sylva_lighting::model::Effects;
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::{Camera, DEFAULT_FOV_DEG, DEFAULT_NEAR, LodSettings};
use winit::application::ApplicationHandler;
use winit::event::{DeviceEvent, ElementState, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

use sylva_frames::{Frames, FramesConfig, draw_frame};
use sylva_scene::LoadedScene;

/// Far plane of the free-flying viewer, metres: a little past a walker's, for views from
/// above.
const VIEWER_FAR: f32 = 700.0;

/// Arguments of `sylva view`.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// Plants of the built-in scene.
    #[arg(long, default_value_t = 2000)]
    pub plants: usize,
    /// Scene file (TOML) instead of the built-in scene.
    #[arg(long)]
    pub scene: Option<std::path::PathBuf>,
    /// The sun of a date at the scene's place (as `fly --date`); the arrow keys move it on.
    #[arg(long)]
    pub date: Option<String>,
    /// The year the scene file's inventories are drawn in (trees grown from the survey,
    /// planted or felled; default: the file's `[time] year`, else as surveyed).
    #[arg(long)]
    pub year: Option<f64>,
    /// The physical atmosphere: the sun's colour through the air, the sky, its SH light and
    /// the aerial perspective from one model of the air (`off`: the analytic sky and fixed
    /// fog; default: the scene's `[atmosphere]`, on).
    #[arg(long, value_enum)]
    pub atmosphere: Option<crate::cli::Switch>,
    /// The wind (`--wind`, `--gustiness`).
    #[command(flatten)]
    pub wind: crate::cli::WindArgs,
    /// Close after this many frames (for smoke tests); 0 runs until closed.
    #[arg(long, default_value_t = 0)]
    pub frames: u64,
    /// Anti-aliasing to start with (M cycles through what the adapter offers).
    #[arg(long, value_enum, default_value_t = crate::cli::Aa::Taa)]
    pub aa: crate::cli::Aa,
    /// Ground vegetation to start with (G toggles the blades).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub ground: crate::cli::Switch,
}

struct Gfx {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    frames: Frames,
}

struct App {
    scene: LoadedScene,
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
    /// Whether the blades of the ground cover are drawn (G).
    blades: bool,
    /// Whether each pixel is tinted by the shadow cascade that shades it (C).
    cascades_view: bool,
    /// Position along the camera path (0..1) while it is being walked.
    walking: Option<f32>,
    keys: std::collections::HashSet<KeyCode>,
    looking: bool,
    last: Instant,
    drawn: u64,
    ms: f64,
    aa: crate::cli::Aa,
    /// The wind, and when the window opened (the wind's clock runs in real time).
    wind: sylva_population::Wind,
    opened: Instant,
}

/// Walking speed along the camera path (m/s).
const WALK_SPEED: f32 = 1.4;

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
            .max_by_key(|a| sylva_lighting::adapter_score(&a.get_info()))
            .ok_or_else(|| anyhow!("{}", sylva_lighting::NO_ADAPTER_HELP))?;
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
        // The sun's map is drawn again when the sun or the plants change or the view leaves it.
        let fc = FramesConfig::new(config.width, config.height)
            .cell_size(self.scene.cell_size)
            .shadows(&self.scene.shadows)
            .antialias(self.aa.samples(), self.aa.temporal())
            .shadow_cache(true)
            .ground(self.args.ground.on());
        let mut frames = Frames::new(&gpu, &self.scene.scene, &fc)?;
        frames.set_day(self.scene.day, &self.scene.scene);
        Ok(Gfx { window, surface, config, gpu, frames })
    }

    /// Looks from `eye` along `dir`.
    fn look(&mut self, eye: Vec3, dir: Vec3) {
        self.eye = eye;
        self.yaw = dir.x.atan2(-dir.z);
        self.pitch = dir.y.clamp(-1.0, 1.0).asin();
    }

    fn camera(&self, aspect: f32) -> Camera {
        let dir = Vec3::new(self.yaw.sin() * self.pitch.cos(), self.pitch.sin(), -self.yaw.cos() * self.pitch.cos());
        Camera {
            eye: self.eye,
            target: self.eye + dir,
            fov_y_deg: DEFAULT_FOV_DEG,
            aspect,
            near: DEFAULT_NEAR,
            far: VIEWER_FAR,
        }
    }

    fn step(&mut self, dt: f32) {
        if let Some(t) = self.walking {
            let path = &self.scene.path;
            let terrain = &self.scene.scene.terrain;
            let length = (0..64)
                .map(|i| path.ground(i as f32 / 64.0).distance(path.ground((i + 1) as f32 / 64.0)))
                .sum::<f32>()
                .max(1.0);
            let t = (t + dt * WALK_SPEED / length).fract();
            self.walking = Some(t);
            let cam = path.camera(terrain, t, DEFAULT_FOV_DEG, 1.0);
            self.look(cam.eye, cam.forward());
        }
        let fwd = Vec3::new(self.yaw.sin(), 0.0, -self.yaw.cos());
        let right = Vec3::new(self.yaw.cos(), 0.0, self.yaw.sin());
        let speed = if self.keys.contains(&KeyCode::ControlLeft) { 30.0 } else { 6.0 } * dt;
        let k = |c| self.keys.contains(&c) as i32 as f32;
        let mv = fwd * (k(KeyCode::KeyW) - k(KeyCode::KeyS))
            + right * (k(KeyCode::KeyD) - k(KeyCode::KeyA))
            + Vec3::Y * (k(KeyCode::Space) - k(KeyCode::ShiftLeft));
        self.eye += mv * speed;
        let ground = self.scene.scene.terrain.height(self.eye.x, self.eye.z) + 0.3;
        self.eye.y = self.eye.y.max(ground);
        self.sun.0 += (k(KeyCode::ArrowRight) - k(KeyCode::ArrowLeft)) * 40.0 * dt;
        self.sun.1 = (self.sun.1 + (k(KeyCode::ArrowUp) - k(KeyCode::ArrowDown)) * 20.0 * dt).clamp(-10.0, 90.0);
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let dt = self.last.elapsed().as_secs_f32().min(0.5);
        self.last = Instant::now();
        self.step(dt);
        let cam = self.camera(0.0);
        let (sun, effects, quality, lod, blades) = (self.sun, self.effects, self.quality, self.lod, self.blades);
        let view = if self.cascades_view { sylva_lighting::DebugView::Cascades } else { Default::default() };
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
        s.view = view;
        s.atmosphere = crate::cli::atmosphere_of(&self.scene.air, self.args.atmosphere);
        s.wind = self.wind;
        s.time = self.opened.elapsed().as_secs_f32();
        g.frames.set_lod_settings(LodSettings { quality, enabled: lod, ..*g.frames.lod_settings() });
        if let Some(ground) = g.frames.ground_mut() {
            ground.settings.enabled = blades;
        }
        let t = Instant::now();
        let stats = draw_frame(&g.gpu, &mut g.frames, &self.scene.scene, &s)?;
        let view = frame.texture.create_view(&Default::default());
        g.frames.renderer_mut().copy_to(&g.gpu, &view, g.config.format);
        g.window.pre_present_notify();
        g.gpu.queue.present(frame);
        g.gpu.wait()?;
        self.ms = self.ms * 0.8 + t.elapsed().as_secs_f64() * 1e3 * 0.2;
        g.window.set_title(&format!(
            "sylva — {:.0} ms — {} plants, {} k triangles, {} k points, {} draws — quality {quality:.2}{} — AA {:?} — sun {:.0}°/{:.0}°{}",
            self.ms,
            stats.instances,
            stats.triangles / 1000,
            stats.points / 1000,
            stats.draw_calls,
            if lod { "" } else { " (LOD off)" },
            self.aa,
            sun.0,
            sun.1,
            off_effects(effects)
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
        const DIGITS: [KeyCode; 9] = [
            KeyCode::Digit1,
            KeyCode::Digit2,
            KeyCode::Digit3,
            KeyCode::Digit4,
            KeyCode::Digit5,
            KeyCode::Digit6,
            KeyCode::Digit7,
            KeyCode::Digit8,
            KeyCode::Digit9,
        ];
        if let Some(i) = DIGITS.iter().position(|k| *k == code) {
            self.effects.toggle(i);
            return;
        }
        match code {
            KeyCode::Escape => event_loop.exit(),
            KeyCode::Equal | KeyCode::NumpadAdd => self.quality = (self.quality * 1.25).min(8.0),
            KeyCode::Minus | KeyCode::NumpadSubtract => self.quality = (self.quality / 1.25).max(0.1),
            KeyCode::KeyL => self.lod = !self.lod,
            KeyCode::KeyG => self.blades = !self.blades,
            KeyCode::KeyC => self.cascades_view = !self.cascades_view,
            KeyCode::KeyM => self.cycle_aa(),
            KeyCode::KeyP => self.walking = if self.walking.is_some() { None } else { Some(0.0) },
            _ => {}
        }
    }
}

impl App {
    /// Switches to the next anti-aliasing the adapter offers (the frames are set up again).
    fn cycle_aa(&mut self) {
        use crate::cli::Aa;
        let order = [Aa::None, Aa::Msaa2, Aa::Msaa4, Aa::Msaa8, Aa::Taa];
        let Some(g) = self.gfx.as_mut() else { return };
        let at = order.iter().position(|a| *a == self.aa).unwrap_or(0);
        for k in 1..=order.len() {
            let next = order[(at + k) % order.len()];
            let fc = FramesConfig::new(g.config.width, g.config.height)
                .cell_size(self.scene.cell_size)
                .shadows(&self.scene.shadows)
                .antialias(next.samples(), next.temporal())
                .shadow_cache(true)
                .ground(self.args.ground.on());
            if let Ok(mut f) = Frames::new(&g.gpu, &self.scene.scene, &fc) {
                f.set_day(self.scene.day, &self.scene.scene);
                g.frames = f;
                self.aa = next;
                return;
            }
        }
    }
}

/// The effects switched off, for the title (empty when all are on).
fn off_effects(e: Effects) -> String {
    let off: Vec<&str> = Effects::NAMES.iter().enumerate().filter(|(i, _)| !e.get(*i)).map(|(_, n)| *n).collect();
    if off.is_empty() { String::new() } else { format!(" — off: {}", off.join(",")) }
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
                        if let Err(e) = g.frames.resize(&g.gpu, size.width, size.height) {
                            self.error = Some(e);
                            event_loop.exit();
                            return;
                        }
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
    crate::cli::check_year_flag(args.year, args.scene.is_some())?;
    let mut scene = LoadedScene::load_at(args.scene.as_deref(), args.plants, sylva_scene::StreamMode::Off, args.year)?;
    if let Some(d) = &args.date {
        scene.sun = crate::cli::sun_of_date(&scene.place, d, args.scene.is_some())?;
        scene.day = Some(crate::cli::day_of(d)?);
    }
    let start = scene.path.camera(&scene.scene.terrain, 0.0, DEFAULT_FOV_DEG, 1.0);
    let sun = scene.sun;
    let args_aa = args.aa;
    let wind = args.wind.resolve(scene.wind)?;
    let event_loop = EventLoop::new()
        .map_err(|e| anyhow!("no window system ({e}); `sylva view` needs a display, `sylva fly` runs headless"))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        scene,
        args,
        gfx: None,
        error: None,
        eye: Vec3::ZERO,
        yaw: 0.0,
        pitch: 0.0,
        sun,
        effects: Effects::ALL,
        quality: 1.0,
        lod: true,
        blades: true,
        cascades_view: false,
        walking: None,
        keys: Default::default(),
        looking: false,
        last: Instant::now(),
        drawn: 0,
        ms: 0.0,
        aa: args_aa,
        wind,
        opened: Instant::now(),
    };
    app.look(start.eye, start.forward());
    event_loop.run_app(&mut app).map_err(|e| anyhow!("event loop: {e}"))?;
    match app.error {
        Some(e) => Err(e),
        None => {
            eprintln!("{} frames shown", app.drawn);
            Ok(())
        }
    }
}
