//! The Sylva application: scenes, frames, figures, benchmarks and output files, around the
//! crates that do the work.

pub mod bench;
pub mod bench_cull;
pub mod bench_frame;
pub mod bench_lod;
pub mod figures;
pub mod fly;
pub mod frame;
pub mod inspect;
pub mod optics_store;
pub mod output;
pub mod plot;
pub mod reference_cmd;
pub mod scene;
pub mod scene_file;
pub mod view;

/// Folder of the shipped plant models and the optics store (`data/plants`).
pub fn plants_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/plants")
}

/// On or off, for command-line switches such as `--hdr on|off`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    /// Switched on.
    On,
    /// Switched off.
    Off,
}

impl Switch {
    /// Whether it is on.
    pub fn on(self) -> bool {
        self == Switch::On
    }
}

/// Parses `A,B` into two finite numbers (for command-line arguments).
pub fn parse_pair_arg(s: &str) -> Result<(f32, f32), String> {
    let v = parse_numbers(s)?;
    match v[..] {
        [a, b] => Ok((a, b)),
        _ => Err(format!("`{s}`: expected two finite numbers like 135,35")),
    }
}

/// Parses `X,Y,Z` into a vector of three finite numbers (for command-line arguments).
pub fn parse_vec3_arg(s: &str) -> Result<glam::Vec3, String> {
    let v = parse_numbers(s)?;
    match v[..] {
        [x, y, z] => Ok(glam::Vec3::new(x, y, z)),
        _ => Err(format!("`{s}`: expected three finite numbers like 0,1.7,80")),
    }
}

fn parse_numbers(s: &str) -> Result<Vec<f32>, String> {
    let v: Vec<f32> =
        s.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().map_err(|e| format!("`{s}`: {e}"))?;
    if v.iter().all(|x| x.is_finite()) { Ok(v) } else { Err(format!("`{s}`: numbers must be finite")) }
}
