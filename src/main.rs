//! `sylva`: render, inspect and benchmark large plant populations.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};
use glam::Vec3;
use sylva_population::{DEFAULT_FOV_DEG, DEFAULT_NEAR, WALKER_FAR};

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
    /// Interactive window: WASD + mouse-look, arrows move the sun, 1–9 effects, +/− quality.
    View(sylva::commands::view::ViewArgs),
    /// Render one frame of the default scene (terrain, plants, sky) to a PNG.
    Render(sylva::commands::render::RenderArgs),
    /// Derive an L-system, interpret it with the 3D turtle and print counts as JSON.
    Lsystem(sylva::commands::lsystem::LsystemArgs),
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
        /// Light every figure by the sun of this date at the built-in scene's place (as
        /// `render --date`), instead of each figure's own; the files' names end `_at_DATE`.
        #[arg(long)]
        date: Option<String>,
    },
    /// Benchmarks, written as JSON reports.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
    /// A scene's plants and sources: `info`, `dump` and `export`.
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
        #[arg(long, value_parser = sylva::cli::parse_vec3_arg, allow_hyphen_values = true)]
        eye: Vec3,
        /// Target X,Y,Z.
        #[arg(long, value_parser = sylva::cli::parse_vec3_arg, allow_hyphen_values = true)]
        target: Vec3,
        /// Vertical field of view in degrees.
        #[arg(long, default_value_t = DEFAULT_FOV_DEG)]
        fov: f32,
        /// Width / height.
        #[arg(long, default_value_t = 16.0 / 9.0)]
        aspect: f32,
        /// Near plane.
        #[arg(long, default_value_t = DEFAULT_NEAR)]
        near: f32,
        /// Far plane.
        #[arg(long, default_value_t = WALKER_FAR)]
        far: f32,
        /// Output JSON.
        #[arg(long, default_value = "cull.json")]
        json: PathBuf,
    },
    /// Ray-traced sun visibility through one plant against the renderer's model; fits the falloff.
    Reference(sylva::commands::reference::ReferenceArgs),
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
    /// The sun's azimuth and elevation at a date and a place (NREL's SPA), and its colour.
    Sun(sylva::commands::sun::SunArgs),
    /// Hours of direct sun on the ground over a day or days: a GeoTIFF on the DEM's grid, or one spot's timeline.
    Shade(sylva::commands::shade::ShadeArgs),
    /// A walk split into shards over a Slurm job array, and the shards put back together.
    Farm {
        #[command(subcommand)]
        command: FarmCommand,
    },
}

#[derive(Subcommand)]
enum FarmCommand {
    /// Write a farm folder: the plan, a job-array script (one task a shard) and a merge
    /// script that runs after every task succeeded; `--submit` submits both.
    Slurm(sylva::farm::slurm::SlurmArgs),
    /// One array task: render the frames of shard `--task` that are not done yet.
    Shard(sylva::farm::shard::ShardArgs),
    /// Put the shards together: every frame once, or an error naming the missing ones.
    Merge(sylva::farm::merge::MergeArgs),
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
        /// Each species' leaves on this date (`YYYY-MM-DD` or `MM-DD`; default: the file's `[sun] date`).
        #[arg(long)]
        date: Option<String>,
        /// The year the inventories are drawn in (default: the file's `[time] year`, else as surveyed).
        #[arg(long)]
        year: Option<f64>,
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
        /// Every plant's leaves on this date (`YYYY-MM-DD` or `MM-DD`; default: the file's `[sun] date`).
        #[arg(long)]
        date: Option<String>,
        /// The year the inventories are drawn in (default: the file's `[time] year`, else as surveyed).
        #[arg(long)]
        year: Option<f64>,
    },
    /// Write the planted landscape as one glTF: terrain, species meshes, plants as instances.
    Export(sylva::commands::export::ExportArgs),
    /// Build a streamed scene's far-field cache (SCENE.sylva-far beside it) now, with a
    /// progress bar: every streamed plant read once (a start builds it when missing or stale).
    Pack {
        /// Scene file (one that streams its sources).
        #[arg(long)]
        scene: PathBuf,
        /// Build it even when the cache matches the scene and its sources.
        #[arg(long)]
        force: bool,
        /// Whether the scene streams (as `fly --stream`: `auto` past its `[stream] budget`).
        #[arg(long, value_enum, default_value_t = sylva::cli::StreamChoice::Auto)]
        stream: sylva::cli::StreamChoice,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Frame time of each lighting effect against plain Phong on the same scene, in one run.
    Effects(sylva::bench::effects::EffectsArgs),
    /// BVH cull + LOD + batching against brute force along the default walk.
    Cull(sylva::bench::cull::CullArgs),
    /// Level of detail: frame time against image error (FLIP, RMSE) over quality settings.
    Lod(sylva::bench::lod::LodArgs),
    /// Anti-aliasing methods against a 16-samples-a-pixel truth: frame time, FLIP, shimmer.
    Aa(sylva::bench::aa::AaArgs),
    /// Frame cost along the walk: the baseline against each speed-up and all together.
    Frame(sylva::bench::frame::FrameArgs),
    /// Ground vegetation: bare ground, the bands, every blade a polygon; time, FLIP, popping.
    Ground(sylva::bench::ground::GroundArgs),
    /// Sun shadows: one map, 2–4 cascades and the cached default against a fine truth;
    /// frame time, FLIP near the eye and far away, cascades drawn a frame.
    Shadows(sylva::bench::shadows::ShadowsArgs),
    /// Landscapes of millions of plants streamed by cells: start, peak memory, frame times.
    Stream(sylva::bench::stream::StreamArgs),
    /// A walk rendered whole and as shards run back to back: wall time and FLIP per warm-up.
    Farm(sylva::bench::farm::FarmArgs),
    /// Wind: the walk in calm air and in a wind, interleaved: frame time, cascades drawn a
    /// frame, TAA's FLIP against a truth of the same instant.
    Wind(sylva::bench::wind::WindBenchArgs),
    /// Shade maps: the park's summer day timed, and its hours against the truths (open ground, the terrain's ray march, light traced through the crowns).
    Shade(sylva::bench::shade::ShadeBenchArgs),
    /// The physical atmosphere against the analytic sky along the walk, what a new sun
    /// costs, and its tables against the brute-force truth (600 directions, ten suns).
    Sky(sylva::bench::sky::SkyArgs),
}

#[derive(Subcommand)]
enum SpeciesCommand {
    /// Write every built-in species to DIR/<name>.glb and its textures to DIR/textures/.
    Export {
        /// Output folder.
        #[arg(long, default_value = "data/plants")]
        out: PathBuf,
    },
    /// List the built-in species with their counts, phenology and growth curves (with sources).
    List,
    /// A built-in species' growth curves at ages: height, crown diameter, crown base, DBH.
    Growth {
        /// Built-in species (`sylva species list`).
        #[arg(long)]
        species: String,
        /// Ages in years, comma-separated.
        #[arg(long, default_value = "0,5,10,20,30,50,80,100,150")]
        ages: String,
        /// Output JSON (`-` for standard output).
        #[arg(long, default_value = "-")]
        json: PathBuf,
    },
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
    sylva::report::progress::show_engine_progress();
    sylva_lighting::atmosphere::cache::set_cache_dir(sylva::cli::cache_dir_from_env());
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of a pipe went away (`| head`): stop quietly, as if by SIGPIPE.
        Err(e) if e.downcast_ref::<sylva::output::StdoutClosed>().is_some() => ExitCode::from(141),
        Err(e) if e.downcast_ref::<sylva::fly::output::Interrupted>().is_some() => {
            let i = e.downcast_ref::<sylva::fly::output::Interrupted>().copied();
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
            eprintln!("sylva: {}", clip(&sylva::output::escape_controls(&line), 400));
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Fly(a) => sylva::fly::fly(&a),
        Command::CheckModel { file, parts } => sylva::commands::check_model::check_model(&file, &parts),
        Command::Reference(a) => sylva::commands::reference::reference(&a),
        Command::View(a) => sylva::commands::view::view(a),
        Command::Render(a) if a.years.is_some() || a.dates.is_some() => {
            sylva::commands::render_series::render_series(&a)
        }
        Command::Render(a) => sylva::commands::render::render(&a),
        Command::Lsystem(a) => sylva::commands::lsystem::lsystem(&a),
        Command::Figures { out, species, size, date } => {
            for f in sylva::commands::figures::render_figures(&out, &species, size, date.as_deref())? {
                sylva::outln!("{}", out.join(f).display())?;
            }
            Ok(())
        }
        Command::Scene { command: SceneCommand::Dump { scene, plants, seed, json, date, year } } => {
            let when = sylva::commands::inspect::When { date, year };
            sylva::commands::inspect::scene_dump(scene.as_deref(), plants, seed, &json, &when)
        }
        Command::Scene { command: SceneCommand::Export(a) } => sylva::commands::export::export(&a),
        Command::Scene { command: SceneCommand::Pack { scene, force, stream } } => {
            sylva::commands::pack::pack(&scene, force, stream)
        }
        Command::Scene { command: SceneCommand::Info { scene, plants, date, year } } => {
            sylva::commands::inspect::scene_info(
                scene.as_deref(),
                plants,
                &sylva::commands::inspect::When { date, year },
            )
        }
        Command::Cull { plants, seed, eye, target, fov, aspect, near, far, json } => {
            let c = sylva::commands::cull::CullCamera { eye, target, fov, aspect, near, far };
            sylva::commands::cull::cull(plants, seed, &c, &json)
        }
        Command::Bench { command } => match command {
            BenchCommand::Effects(a) => sylva::bench::effects::effects(&a),
            BenchCommand::Cull(a) => sylva::bench::cull::cull(&a),
            BenchCommand::Lod(a) => sylva::bench::lod::lod(&a),
            BenchCommand::Aa(a) => sylva::bench::aa::aa(&a),
            BenchCommand::Frame(a) => sylva::bench::frame::frame(&a),
            BenchCommand::Ground(a) => sylva::bench::ground::ground(&a),
            BenchCommand::Shadows(a) => sylva::bench::shadows::shadows(&a),
            BenchCommand::Stream(a) => sylva::bench::stream::stream(&a),
            BenchCommand::Farm(a) => sylva::bench::farm::farm(&a),
            BenchCommand::Shade(a) => sylva::bench::shade::shade(&a),
            BenchCommand::Sky(a) => sylva::bench::sky::sky(&a),
            BenchCommand::Wind(a) => sylva::bench::wind::wind(&a),
        },
        Command::Sun(a) => sylva::commands::sun::sun(&a),
        Command::Shade(a) => sylva::commands::shade::shade(&a),
        Command::Farm { command } => match command {
            FarmCommand::Slurm(a) => sylva::farm::slurm::slurm(&a),
            FarmCommand::Shard(a) => sylva::farm::shard::shard(&a),
            FarmCommand::Merge(a) => sylva::farm::merge::merge(&a),
        },
        Command::Species { command } => match command {
            SpeciesCommand::Export { out } => sylva::commands::species::export_species(&out),
            SpeciesCommand::List => sylva::commands::species::list_species(),
            SpeciesCommand::Growth { species, ages, json } => {
                sylva::commands::species::species_growth(&species, &ages, &json)
            }
        },
    }
}
