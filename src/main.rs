//! `sylva`: render, inspect and benchmark large plant populations.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use glam::Vec3;
use sylva::frame::{Frames, FramesConfig, render_frame};
use sylva::output::write_png;
use sylva_lighting::model::{Effects, Falloff};
use sylva_lighting::{FrameSettings, Gpu};
use sylva_plants::lsystem::LSystem;
use sylva_plants::mesh::{MeshParams, build_primitives};
use sylva_plants::turtle::{OrganKind, TurtleParams, interpret};
use sylva_population::{Camera, LodSettings};
use sylva_scene::{LoadedScene, Scene};

#[derive(Parser)]
#[command(name = "sylva", version, about = "Real-time rendering of large plant populations with natural lighting")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Walk the camera path through a scene (headless): frames, frame times, report, plot, trace.
    Fly(sylva::fly::FlyArgs),
    /// Interactive window: WASD + mouse-look, arrows move the sun, 1–8 effects, +/− quality.
    View(sylva::view::ViewArgs),
    /// Render one frame of the default scene (terrain, plants, sky) to a PNG.
    Render(RenderArgs),
    /// Derive an L-system, interpret it with the 3D turtle and print counts as JSON.
    Lsystem(LsystemArgs),
    /// Render the lighting model's figure sequence on one plant (one PNG per figure).
    Figures {
        /// Output folder.
        #[arg(long, default_value = "figures")]
        out: PathBuf,
        /// Built-in species to show.
        #[arg(long, default_value = "broadleaf")]
        species: String,
        /// Image side in pixels.
        #[arg(long, default_value_t = 480)]
        size: u32,
    },
    /// Benchmarks, written as JSON reports.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
    /// A scene's plants and sources: `info` and `dump`.
    Scene {
        #[command(subcommand)]
        command: SceneCommand,
    },
    /// Write the ids of the plants a camera sees (BVH cull, exact sphere test).
    Cull {
        /// Plants in the default scene.
        #[arg(long, default_value_t = 2000)]
        plants: usize,
        /// Scene seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Eye X,Y,Z.
        #[arg(long, value_parser = sylva::parse_vec3_arg, allow_hyphen_values = true)]
        eye: Vec3,
        /// Target X,Y,Z.
        #[arg(long, value_parser = sylva::parse_vec3_arg, allow_hyphen_values = true)]
        target: Vec3,
        /// Vertical field of view in degrees.
        #[arg(long, default_value_t = 60.0)]
        fov: f32,
        /// Width / height.
        #[arg(long, default_value_t = 16.0 / 9.0)]
        aspect: f32,
        /// Near plane.
        #[arg(long, default_value_t = 0.1)]
        near: f32,
        /// Far plane.
        #[arg(long, default_value_t = 600.0)]
        far: f32,
        /// Output JSON.
        #[arg(long, default_value = "cull.json")]
        json: PathBuf,
    },
    /// Ray-traced sun visibility through one plant against the renderer's model; fits the falloff.
    Reference(sylva::reference_cmd::ReferenceArgs),
    /// Load a glTF model as the renderer would; print a one-line summary or one error line.
    CheckModel {
        /// The `.gltf` or `.glb` file.
        file: PathBuf,
        /// Give a material a part, as a scene's `[species.parts]` would: `--part Blatt=leaf`.
        #[arg(long = "part", value_name = "MATERIAL=KIND")]
        parts: Vec<String>,
    },
    /// Built-in species: regenerate the shipped models and textures.
    Species {
        #[command(subcommand)]
        command: SpeciesCommand,
    },
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Number of plants scattered over the terrain.
    #[arg(long, default_value_t = 2000)]
    plants: usize,
    /// Seed of the scene (terrain, scatter, species mix).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Frame width in pixels.
    #[arg(long, default_value_t = 960)]
    width: u32,
    /// Frame height in pixels.
    #[arg(long, default_value_t = 540)]
    height: u32,
    /// Scene file (TOML, see data/scenes/); default: the built-in scene with --plants plants.
    #[arg(long, conflicts_with = "single")]
    scene: Option<PathBuf>,
    /// Sun azimuth (degrees clockwise from north, −Z) and elevation (degrees), e.g. `135,35`
    /// (default: the scene file's sun, else 200,28).
    #[arg(long, value_parser = sylva::parse_pair_arg, allow_hyphen_values = true)]
    sun: Option<(f32, f32)>,
    /// Effects: `all`, `none`, `phong`, or a list of ambient,diffuse,shift,specular,align,shadows,luminance,translucency,sky_sh.
    #[arg(long, default_value = "all")]
    effects: String,
    /// Override every species' luminance falloff: linear, quadratic or sqrt.
    #[arg(long)]
    luminance: Option<String>,
    /// Eye position X,Y,Z (default: 1.7 m above the ground at the south edge); with --scene,
    /// east,north,elevation in the scene's CRS (default: the start of its walk).
    #[arg(long, value_parser = sylva::parse_vec3_arg, allow_hyphen_values = true)]
    eye: Option<Vec3>,
    /// Point looked at X,Y,Z.
    #[arg(long, value_parser = sylva::parse_vec3_arg, allow_hyphen_values = true)]
    target: Option<Vec3>,
    /// Vertical field of view in degrees.
    #[arg(long, default_value_t = 60.0)]
    fov: f32,
    /// Level-of-detail quality: 1 default, higher draws more polygons and points.
    #[arg(long, default_value_t = 1.0)]
    quality: f32,
    /// Draw every visible plant with full polygons (the LOD reference).
    #[arg(long)]
    no_lod: bool,
    /// HDR rendering with exposure and ACES tone mapping (`off`: the 8-bit path).
    #[arg(long, value_enum, default_value_t = sylva::Switch::On)]
    hdr: sylva::Switch,
    /// Exposure of the HDR path: `auto` (log-average luminance) or a multiplier.
    #[arg(long, default_value = "auto")]
    exposure: String,
    /// Anti-aliasing: TAA (a still is accumulated over 16 jittered frames), none, or MSAA with
    /// alpha-to-coverage for leaves (see `bench aa`).
    #[arg(long, value_enum, default_value_t = sylva::Aa::Taa)]
    aa: sylva::Aa,
    /// Render one plant of this built-in species, framed, instead of the scene.
    #[arg(long)]
    single: Option<String>,
    /// Output PNG.
    #[arg(long, default_value = "render.png")]
    out: PathBuf,
}

#[derive(clap::Args)]
struct LsystemArgs {
    /// Start string.
    #[arg(long)]
    axiom: String,
    /// Production `A=successor` (repeatable; `A=(p)successor` for stochastic rules).
    #[arg(long = "rule")]
    rules: Vec<String>,
    /// Derivation steps.
    #[arg(long, default_value_t = 1)]
    iterations: u32,
    /// Turning angle in degrees.
    #[arg(long, default_value_t = 25.7)]
    angle: f32,
    /// Seed for stochastic rules.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print the counts as JSON (the default output).
    #[arg(long)]
    stats: bool,
    /// Also print the derived string.
    #[arg(long)]
    print: bool,
}

#[derive(Subcommand)]
enum SceneCommand {
    /// Print what a scene holds: CRS, DEM, plants per source and species, rows skipped.
    Info {
        /// Scene file (default: the built-in scene).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Plants of the built-in scene (ignored with --scene).
        #[arg(long, default_value_t = 2000)]
        plants: usize,
    },
    /// Write every plant's id, species, position (scene CRS, f64), height, sphere centre and radius.
    Dump {
        /// Scene file (default: the built-in scene).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Plants.
        #[arg(long, default_value_t = 2000)]
        plants: usize,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output JSON.
        #[arg(long, default_value = "scene.json")]
        json: PathBuf,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Frame time of each lighting effect against plain Phong on the same scene, in one run.
    Effects(sylva::bench::EffectsArgs),
    /// BVH cull + LOD + batching against brute force along the default walk.
    Cull(sylva::bench_cull::CullArgs),
    /// Level of detail: frame time against image error (FLIP, RMSE) over quality settings.
    Lod(sylva::bench_lod::LodArgs),
    /// Anti-aliasing methods against a 16-samples-a-pixel truth: frame time, FLIP, shimmer.
    Aa(sylva::bench_aa::AaArgs),
    /// Frame cost along the walk: the baseline against each speed-up and all together.
    Frame(sylva::bench_frame::FrameArgs),
}

#[derive(Subcommand)]
enum SpeciesCommand {
    /// Write every built-in species to DIR/<name>.glb and its textures to DIR/textures/.
    Export {
        /// Output folder.
        #[arg(long, default_value = "data/plants")]
        out: PathBuf,
    },
    /// List the built-in species with their counts.
    List,
}

/// Cuts a message to about `max` characters (a 4 MB value is not echoed whole).
fn clip(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        return s.to_string();
    }
    let head: String = s.chars().take(max).collect();
    format!("{head}… ({} more characters)", s.chars().count() - max)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<sylva::fly_output::Interrupted>().is_some() => {
            let i = e.downcast_ref::<sylva::fly_output::Interrupted>().copied();
            eprintln!("sylva: {e}");
            ExitCode::from(i.map_or(130, |i| i.code))
        }
        Err(e) => {
            // Each cause once: a cause whose text its context already carries is left out.
            let mut line = String::new();
            for c in e.chain().map(|c| c.to_string()) {
                if !line.contains(&c) {
                    line = if line.is_empty() { c } else { format!("{line}: {c}") };
                }
            }
            eprintln!("sylva: {}", clip(&line, 400));
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Fly(a) => sylva::fly::fly(&a),
        Command::CheckModel { file, parts } => check_model(&file, &parts),
        Command::Reference(a) => sylva::reference_cmd::reference(&a),
        Command::View(a) => sylva::view::view(a),
        Command::Render(a) => render(a),
        Command::Lsystem(a) => lsystem(a),
        Command::Figures { out, species, size } => {
            for f in sylva::figures::render_figures(&out, &species, size)? {
                println!("{}", out.join(f).display());
            }
            Ok(())
        }
        Command::Scene { command: SceneCommand::Dump { scene, plants, seed, json } } => {
            sylva::inspect::scene_dump(scene.as_deref(), plants, seed, &json)
        }
        Command::Scene { command: SceneCommand::Info { scene, plants } } => {
            sylva::inspect::scene_info(scene.as_deref(), plants)
        }
        Command::Cull { plants, seed, eye, target, fov, aspect, near, far, json } => {
            let c = sylva::inspect::CullCamera { eye, target, fov, aspect, near, far };
            sylva::inspect::cull(plants, seed, &c, &json)
        }
        Command::Bench { command } => match command {
            BenchCommand::Effects(a) => sylva::bench::effects(&a),
            BenchCommand::Cull(a) => sylva::bench_cull::cull(&a),
            BenchCommand::Lod(a) => sylva::bench_lod::lod(&a),
            BenchCommand::Aa(a) => sylva::bench_aa::aa(&a),
            BenchCommand::Frame(a) => sylva::bench_frame::frame(&a),
        },
        Command::Species { command } => match command {
            SpeciesCommand::Export { out } => export_species(&out),
            SpeciesCommand::List => {
                for r in sylva_plants::species::builtin() {
                    let (_, stats) = r.build()?;
                    println!("{} {}", r.name, serde_json::to_string(&stats)?);
                }
                Ok(())
            }
        },
    }
}

fn render(a: RenderArgs) -> Result<()> {
    let effects = Effects::parse(&a.effects).map_err(|e| anyhow::anyhow!("--effects: {e}"))?;
    let falloff = match &a.luminance {
        Some(s) => {
            Some(Falloff::parse(s).with_context(|| format!("--luminance `{s}`: expected linear, quadratic or sqrt"))?)
        }
        None => None,
    };
    sylva_scene::check_plants(a.plants, "--plants")?;
    if !(a.quality > 0.0 && a.quality.is_finite()) {
        bail!("--quality {}: must be a positive number", a.quality);
    }
    sylva::check_fov(a.fov, "--fov")?;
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
        sylva::check_sun(sun, "--sun")?;
    }
    if !a.hdr.on() && a.exposure != "auto" {
        bail!("--exposure {}: applies to the HDR path only; drop it or use --hdr on", a.exposure);
    }
    let aspect = a.width as f32 / a.height as f32;
    let (scene, walk, scene_sun) = match (&a.single, &a.scene) {
        (Some(name), _) => (Scene::single(name)?, None, None),
        (None, Some(file)) => {
            let l = LoadedScene::load(Some(file), 0)?;
            (l.scene, Some(l.path), Some(l.sun))
        }
        (None, None) => (Scene::default_scene(a.plants, a.seed)?, None, None),
    };
    let (default_eye, default_target, far) = match &walk {
        Some(path) => {
            let c = path.camera(&scene.terrain, 0.0, a.fov, aspect);
            (c.eye, c.target, c.far)
        }
        None if a.single.is_some() => {
            let (e, t) = scene.framing(20.0, 2.6);
            (e, t, 600.0)
        }
        None => (scene.eye_at(0.0, scene.terrain.size * 0.5 - 6.0, 1.7), scene.eye_at(0.0, 0.0, 4.0), 600.0),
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
    let sun = a.sun.or(scene_sun).unwrap_or((200.0, 28.0));
    if (target - eye).length_squared() == 0.0 {
        bail!("--target must differ from --eye");
    }
    let gpu = Gpu::headless()?;
    eprintln!("adapter: {}", gpu.describe());
    let camera = Camera { eye, target, fov_y_deg: a.fov, aspect, near: 0.1, far };
    let mut settings = FrameSettings::daylight(camera, FrameSettings::sun_direction(sun.0, sun.1));
    settings.effects = effects;
    settings.falloff_override = falloff;
    let lod = LodSettings { quality: a.quality, enabled: !a.no_lod, ..Default::default() };
    settings.exposure = exposure;
    let mut frames =
        Frames::new(&gpu, &scene, &FramesConfig::new(a.width, a.height).lod(lod).hdr(a.hdr.on()).aa(a.aa))?;
    // TAA accumulates a still over a jitter cycle; the frames before the last are not read.
    for _ in 1..a.aa.still_frames() {
        sylva::frame::draw_frame(&gpu, &mut frames, &scene, &settings)?;
    }
    let (img, stats) = render_frame(&gpu, &mut frames, &scene, &settings)?;
    write_png(&img, &a.out)?;
    eprintln!(
        "wrote {} ({}×{}): {} plants drawn, {} triangles, {} points, {} lines, {} draw calls",
        a.out.display(),
        a.width,
        a.height,
        stats.instances,
        stats.triangles,
        stats.points,
        stats.lines,
        stats.draw_calls
    );
    Ok(())
}

fn lsystem(a: LsystemArgs) -> Result<()> {
    let mut sys = LSystem::new(&a.axiom).with_seed(a.seed);
    for r in &a.rules {
        sys.add_rule(r).with_context(|| "--rule".to_string())?;
    }
    let text = sys.derive(a.iterations)?;
    let params = TurtleParams { angle_deg: a.angle, ..Default::default() };
    let sk = interpret(&text, &params)?;
    let prims = build_primitives(&sk, &MeshParams::default(), [0, 1, 2]);
    let triangles: usize = prims.iter().map(|p| p.triangles()).sum();
    let sphere = sylva_plants::BoundingSphere::from_points(prims.iter().flat_map(|p| p.positions.iter()));
    let mut out = serde_json::json!({
        "symbols": text.chars().count(),
        "segments": sk.segments.len(),
        "leaves": sk.organs.iter().filter(|o| o.kind == OrganKind::Leaf).count(),
        "petals": sk.organs.iter().filter(|o| o.kind == OrganKind::Petal).count(),
        "triangles": triangles,
        "bounding_sphere": { "center": sphere.center, "radius": sphere.radius, "diameter": sphere.diameter() },
    });
    if a.print {
        out["string"] = serde_json::Value::String(text);
    }
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

fn check_model(file: &std::path::Path, parts: &[String]) -> Result<()> {
    let mut map = sylva_plants::gltf_io::PartMap::new();
    for p in parts {
        let (mat, kind) = p.rsplit_once('=').with_context(|| format!("--part `{p}`: expected MATERIAL=KIND"))?;
        let k = sylva_plants::PartKind::ALL
            .into_iter()
            .find(|k| k.tag() == kind)
            .with_context(|| format!("--part `{p}`: `{kind}` is not stem, leaf or petal"))?;
        map.insert(mat.to_string(), k);
    }
    let limits = sylva_plants::gltf_io::LoadLimits::default();
    let (m, report) = sylva_plants::gltf_io::load_gltf_with(file, &limits, &map)?;
    for name in map.keys() {
        if !report.materials.iter().any(|r| &r.name == name) {
            let have: Vec<&str> = report.materials.iter().map(|r| r.name.as_str()).collect();
            bail!("--part: no material `{name}` in {} (materials: {})", file.display(), have.join(", "));
        }
    }
    sylva_scene::check_plant_size(&m, (1.0, 1.0)).with_context(|| file.display().to_string())?;
    let c = m.triangle_counts();
    let b = m.bounding_sphere();
    let tex: Vec<String> =
        m.materials.iter().map(|t| format!("{}×{}", t.base_color.width(), t.base_color.height())).collect();
    println!(
        "{}: {} triangles (stem {}, leaf {}, petal {}), bounding sphere centre [{:.3}, {:.3}, {:.3}] diameter {:.3} m, {} materials, textures [{}]",
        file.display(),
        c.total(),
        c.stem,
        c.leaf,
        c.petal,
        b.center[0],
        b.center[1],
        b.center[2],
        b.diameter(),
        m.materials.len(),
        tex.join(", ")
    );
    for r in &report.materials {
        let sides = if r.double_sided { "double-sided" } else { "one-sided" };
        println!("  material `{}`: {} ({}; {}, {sides})", r.name, r.part.tag(), r.why, r.alpha_mode);
    }
    let e = &report.extensions;
    let list = |v: &[String]| if v.is_empty() { "none".to_string() } else { v.join(", ") };
    println!("  extensions used: {}; required: {}; ignored: {}", list(&e.used), list(&e.required), list(&e.ignored));
    for n in &report.notes {
        println!("  note: {n}");
    }
    Ok(())
}

fn export_species(out: &std::path::Path) -> Result<()> {
    let tex_dir = out.join("textures");
    std::fs::create_dir_all(&tex_dir).with_context(|| format!("{}", tex_dir.display()))?;
    for r in sylva_plants::species::builtin() {
        let (model, stats) = r.build()?;
        let path = out.join(format!("{}.glb", r.name));
        sylva_plants::gltf_io::write_glb(&model, &path)?;
        for m in &model.materials {
            write_png(&m.base_color, &tex_dir.join(format!("{}_{}.png", r.name, m.name)))?;
        }
        println!("{} {} triangles {:?}", path.display(), stats.triangles, model.triangle_counts());
    }
    write_png(&sylva_plants::texture::ground(0x5eed ^ 1), &tex_dir.join("ground.png"))?;
    Ok(())
}
