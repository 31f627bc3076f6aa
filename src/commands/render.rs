//! `sylva render`: one frame of the built-in scene, a scene file or a single plant, to a PNG.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use glam::Vec3;
use sylva_lighting::model::{Effects, Falloff};
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::{Camera, DEFAULT_FOV_DEG, DEFAULT_NEAR, LodSettings, WALKER_FAR};
use sylva_scene::{LoadedScene, STILL_SUN, Scene};

use crate::output::write_png;
use sylva_frames::{Frames, FramesConfig, render_frame};

/// Arguments of `sylva render`.
#[derive(clap::Args, Clone)]
pub struct RenderArgs {
    /// Number of plants scattered over the terrain.
    #[arg(long, default_value_t = 2000)]
    pub plants: usize,
    /// Seed of the scene (terrain, scatter, species mix).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Frame width in pixels.
    #[arg(long, default_value_t = 960)]
    pub width: u32,
    /// Frame height in pixels.
    #[arg(long, default_value_t = 540)]
    pub height: u32,
    /// Scene file (TOML, see data/scenes/); default: the built-in scene with --plants plants.
    #[arg(long, conflicts_with = "single")]
    pub scene: Option<PathBuf>,
    /// Sun azimuth (degrees clockwise from north, −Z) and elevation (degrees), e.g. `135,35`
    /// (default: the scene file's sun, else the built-in still's, 200,28).
    #[arg(long, value_parser = crate::cli::parse_pair_arg, allow_hyphen_values = true)]
    pub sun: Option<(f32, f32)>,
    /// The sun of a date at the scene's place (NREL's SPA): `YYYY-MM-DD` (12:00 local) or
    /// `YYYY-MM-DDTHH:MM[:SS]` with an optional `±HH:MM`; overrides the scene file's sun.
    #[arg(long, conflicts_with = "sun")]
    pub date: Option<String>,
    /// The year the scene file's inventories are drawn in: trees grown along their species'
    /// curves from the survey, absent before planting, gone once felled (default: the
    /// file's `[time] year`, else as surveyed).
    #[arg(long)]
    pub year: Option<f64>,
    /// One frame a year from the same view (`2026,2036,2056`), and a strip of them side by
    /// side: OUT's stem with `_YEAR` and `_strip`.
    #[arg(long, conflicts_with_all = ["year", "dates"])]
    pub years: Option<String>,
    /// One frame a date from the same view (`05-01,07-15,10-20,12-15`, or full dates), each
    /// lit by its own sun unless --sun is given, and a strip of them side by side. A date
    /// without a year takes --year's, else --date's, else 2025's; --date's time of day, else noon.
    #[arg(long)]
    pub dates: Option<String>,
    /// The physical atmosphere: the sun's colour through the air, the sky, its SH light and
    /// the aerial perspective from one model of the air (`off`: the analytic sky and fixed
    /// fog; default: the scene's `[atmosphere]`, on).
    #[arg(long, value_enum)]
    pub atmosphere: Option<crate::cli::Switch>,
    /// Effects: `all`, `none`, `phong`, or a list of ambient,diffuse,shift,specular,align,shadows,luminance,translucency,sky_sh.
    #[arg(long, default_value = "all")]
    pub effects: String,
    /// Override every species' luminance falloff: linear, quadratic or sqrt.
    #[arg(long)]
    pub luminance: Option<String>,
    /// Eye position X,Y,Z (default: 1.7 m above the ground at the south edge); with --scene,
    /// east,north,elevation in the scene's CRS (default: the start of its walk).
    #[arg(long, value_parser = crate::cli::parse_vec3_arg, allow_hyphen_values = true)]
    pub eye: Option<Vec3>,
    /// Point looked at X,Y,Z.
    #[arg(long, value_parser = crate::cli::parse_vec3_arg, allow_hyphen_values = true)]
    pub target: Option<Vec3>,
    /// Vertical field of view in degrees.
    #[arg(long, default_value_t = DEFAULT_FOV_DEG)]
    pub fov: f32,
    /// Level-of-detail quality: 1 default, higher draws more polygons and points.
    #[arg(long, default_value_t = 1.0)]
    pub quality: f32,
    /// Draw every visible plant with full polygons (the LOD reference).
    #[arg(long)]
    pub no_lod: bool,
    /// Leave out plants hidden behind the crowns and trunks in front of them, and the parts
    /// of crowns outside the frame or hidden (`auto`: off, as a still's scene is resident).
    #[arg(long, value_enum, default_value_t = crate::cli::Occlusion::Auto)]
    pub occlusion: crate::cli::Occlusion,
    /// HDR rendering with exposure and ACES tone mapping (`off`: the 8-bit path).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub hdr: crate::cli::Switch,
    /// Ground vegetation of the scene's cover (`off`: bare, painted ground).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub ground: crate::cli::Switch,
    /// Exposure of the HDR path: `auto` (log-average luminance) or a multiplier.
    #[arg(long, default_value = "auto")]
    pub exposure: String,
    /// Anti-aliasing: TAA (a still is accumulated over 16 jittered frames), none, or MSAA with
    /// alpha-to-coverage for leaves (see `bench aa`).
    #[arg(long, value_enum, default_value_t = crate::cli::Aa::Taa)]
    pub aa: crate::cli::Aa,
    /// Render one plant of this built-in species, framed, instead of the scene.
    #[arg(long)]
    pub single: Option<String>,
    /// Shadow cascades (1 to 4; 1: one map to 120 m); default: the scene's `[shadows]`, else 4.
    #[arg(long)]
    pub cascades: Option<u32>,
    /// What the frame shows: the lit frame, or a debug view of one term.
    #[arg(long, value_enum, default_value_t = ViewArg::Lit)]
    pub view: ViewArg,
    /// Stream the scene's sources by cells around the eye (`auto`: past the scene's
    /// `[stream] budget`): the cells within reach loaded before the frame.
    #[arg(long, value_enum, default_value_t = crate::cli::StreamChoice::Auto)]
    pub stream: crate::cli::StreamChoice,
    /// A streamed scene's plants beyond its reach, from the far-field cache (see `fly --far`).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub far: crate::cli::Switch,
    /// The wind (`--wind`, `--gustiness`).
    #[command(flatten)]
    pub wind: crate::cli::WindArgs,
    /// Seconds into the wind's motion the still is posed at (a fly's frame i is at i / fps).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub time: f32,
    /// Output PNG.
    #[arg(long, default_value = "render.png")]
    pub out: PathBuf,
}

/// What `render --view` shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ViewArg {
    /// The lit frame.
    Lit,
    /// Texture colour times the shadow term.
    Shadow,
    /// Texture colour times the luminance term.
    Luminance,
    /// Texture colour times the sun visibility (shadow and luminance combined).
    Visibility,
    /// The shadow term tinted by the cascade that shades each pixel.
    Cascades,
}

impl ViewArg {
    fn debug_view(self) -> sylva_lighting::DebugView {
        use sylva_lighting::DebugView as D;
        match self {
            ViewArg::Lit => D::Lit,
            ViewArg::Shadow => D::ShadowTerm,
            ViewArg::Luminance => D::LuminanceTerm,
            ViewArg::Visibility => D::Visibility,
            ViewArg::Cascades => D::Cascades,
        }
    }
}

/// The cascades `--cascades n` asks for: 1 is one map to 120 m, more split the default range.
pub fn cascades_arg(n: u32) -> Result<sylva_lighting::CascadeConfig> {
    let c = match n {
        1 => sylva_lighting::CascadeConfig::single(120.0),
        n => sylva_lighting::CascadeConfig { count: n, ..Default::default() },
    };
    c.validate().map_err(|e| anyhow::anyhow!("--cascades {n}: {e}"))?;
    Ok(c)
}

/// Runs `sylva render`: one frame (a TAA still over a jitter cycle) to a PNG (`--years` and
/// `--dates` are `render_series`'s).
pub fn render(a: &RenderArgs) -> Result<()> {
    render_one(a).map(|_| ())
}

/// One frame of `render` to its PNG, returned.
pub(crate) fn render_one(a: &RenderArgs) -> Result<image::RgbaImage> {
    let effects = Effects::parse(&a.effects).map_err(|e| anyhow::anyhow!("--effects: {e}"))?;
    if !(a.time.is_finite() && a.time >= 0.0) {
        bail!("--time {}: must be seconds from 0 on", a.time);
    }
    a.wind.resolve(sylva_population::Wind::CALM)?;
    let falloff = match &a.luminance {
        Some(s) => {
            Some(Falloff::parse(s).with_context(|| format!("--luminance `{s}`: expected linear, quadratic or sqrt"))?)
        }
        None => None,
    };
    sylva_scene::check_plants(a.plants, "--plants")?;
    crate::cli::check_year_flag(a.year, a.scene.is_some())?;
    if !(a.quality > 0.0 && a.quality.is_finite()) {
        bail!("--quality {}: must be a positive number", a.quality);
    }
    crate::cli::check_fov(a.fov, "--fov")?;
    let exposure = match a.exposure.as_str() {
        "auto" => None,
        e => Some(
            e.parse::<f32>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
                .with_context(|| format!("--exposure `{e}`: expected auto or a positive number"))?,
        ),
    };
    if let Some(sun) = a.sun {
        crate::cli::check_sun(sun, "--sun")?;
    }
    if !a.hdr.on() && a.exposure != "auto" {
        bail!("--exposure {}: applies to the HDR path only; drop it or use --hdr on", a.exposure);
    }
    let aspect = a.width as f32 / a.height as f32;
    // A scene file's scene stays in its `LoadedScene` (its stream needs both).
    let (mut loaded, own, walk, scene_sun, shadows) = match (&a.single, &a.scene) {
        (Some(name), _) => (None, Some(Scene::single(name)?), None, None, Default::default()),
        (None, Some(file)) => {
            let l = LoadedScene::load_at(Some(file), 0, a.stream.mode(), a.year)?;
            let (path, sun, shadows) = (l.path.clone(), l.sun, l.shadows);
            (Some(l), None, Some(path), Some(sun), shadows)
        }
        (None, None) => (None, Some(Scene::default_scene(a.plants, a.seed)?), None, None, Default::default()),
    };
    let scene = match (&loaded, &own) {
        (Some(l), _) => &l.scene,
        (None, Some(s)) => s,
        (None, None) => bail!("no scene"),
    };
    let (default_eye, default_target, far) = match &walk {
        Some(path) => {
            let c = path.camera(&scene.terrain, 0.0, a.fov, aspect);
            (c.eye, c.target, c.far)
        }
        None if a.single.is_some() => {
            let (e, t) = scene.framing(20.0, 2.6);
            (e, t, WALKER_FAR)
        }
        None => {
            let c = scene.default_view(aspect);
            (c.eye, c.target, c.far)
        }
    };
    // With a scene file, --eye/--target are east, north, elevation in its CRS.
    let place = |v: Vec3| match &walk {
        Some(_) => {
            let w = scene.frame.to_world(v.x as f64, v.y as f64);
            Vec3::new(w.x, v.z, w.y)
        }
        None => v,
    };
    let eye = a.eye.map(place).unwrap_or(default_eye);
    let target = a.target.map(place).unwrap_or(default_target);
    let date_sun = match &a.date {
        Some(d) => {
            let place = loaded.as_ref().map_or_else(sylva_scene::SunPlace::built_in, |l| l.place.clone());
            Some(crate::cli::sun_of_date(&place, d, loaded.is_some())?)
        }
        None => None,
    };
    let sun = a.sun.or(date_sun).or(scene_sun).unwrap_or(STILL_SUN);
    if (target - eye).length_squared() == 0.0 {
        bail!("--target must differ from --eye");
    }
    let gpu = Gpu::headless()?;
    eprintln!("adapter: {}", gpu.describe());
    let camera = Camera { eye, target, fov_y_deg: a.fov, aspect, near: DEFAULT_NEAR, far };
    let lod = LodSettings {
        quality: a.quality,
        enabled: !a.no_lod,
        occlusion: a.occlusion.resolve(loaded.as_ref().is_some_and(|l| l.stream.is_some())),
        caster_occlusion: a.occlusion.casters(),
        ..Default::default()
    };
    let mut config = FramesConfig::new(a.width, a.height)
        .lod(lod)
        .hdr(a.hdr.on())
        .antialias(a.aa.samples(), a.aa.temporal())
        .ground(a.ground.on())
        .shadows(&shadows);
    if let Some(n) = a.cascades {
        config = config.cascades(cascades_arg(n)?);
    }
    let mut frames = Frames::new(&gpu, scene, &config)?;
    let day = match &a.date {
        Some(d) => Some(crate::cli::day_of(d)?),
        None => loaded.as_ref().and_then(|l| l.day),
    };
    frames.set_day(day, scene);
    let mut camera = camera;
    if let Some(l) = &mut loaded
        && let Some(mut s) = sylva_frames::stream::start_stream(l, &mut frames, a.scene.as_deref(), a.far.on())?
    {
        camera = sylva_frames::stream::stream_camera(l, frames.far_field().is_some(), camera);
        s.fill(&mut frames, &mut l.scene.population, glam::Vec2::new(eye.x, eye.z))?;
    }
    let scene = match (&loaded, &own) {
        (Some(l), _) => &l.scene,
        (None, Some(s)) => s,
        (None, None) => bail!("no scene"),
    };
    let scene_air = loaded.as_ref().map_or_else(sylva_scene::Air::default, |l| l.air);
    let mut settings = FrameSettings::daylight(camera, FrameSettings::sun_direction(sun.0, sun.1));
    if date_sun.is_some() {
        settings.sun_color = crate::cli::sun_colour(sun.1);
    }
    settings.effects = effects;
    settings.atmosphere = crate::cli::atmosphere_of(&scene_air, a.atmosphere);
    settings.falloff_override = falloff;
    settings.exposure = exposure;
    settings.view = a.view.debug_view();
    settings.wind = a.wind.resolve(loaded.as_ref().map_or(sylva_population::Wind::CALM, |l| l.wind))?;
    settings.time = a.time;
    // TAA accumulates a still over a jitter cycle; the frames before the last are not read.
    for _ in 1..a.aa.still_frames() {
        sylva_frames::draw_frame(&gpu, &mut frames, scene, &settings)?;
    }
    let (img, stats) = render_frame(&gpu, &mut frames, scene, &settings)?;
    write_png(&img, &a.out)?;
    let (blade_polygons, blade_lines) = frames.renderer().ground_blades(&gpu)?;
    eprintln!(
        "wrote {} ({}×{}): {} plants drawn, {} triangles, {} points, {} lines, {} grass blades ({} polygons, {} lines, of {} candidates), {} draw calls",
        a.out.display(),
        a.width,
        a.height,
        stats.instances,
        stats.triangles,
        stats.points,
        stats.lines,
        blade_polygons + blade_lines,
        blade_polygons,
        blade_lines,
        stats.ground_candidates,
        stats.draw_calls
    );
    Ok(img)
}
