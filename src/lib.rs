//! The Sylva application: scenes, frames, figures, benchmarks and output files, around the
//! crates that do the work.

pub mod bench;
pub mod bench_cull;
pub mod bench_lod;
pub mod figures;
pub mod fly;
pub mod frame;
pub mod inspect;
pub mod output;
pub mod plot;
pub mod reference_cmd;
pub mod scene;
pub mod scene_file;
pub mod view;

/// Parses `A,B` into two finite numbers (for command-line arguments).
pub fn parse_pair_arg(s: &str) -> Result<(f32, f32), String> {
    let v: Vec<f32> =
        s.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().map_err(|e| format!("`{s}`: {e}"))?;
    match v[..] {
        [a, b] if a.is_finite() && b.is_finite() => Ok((a, b)),
        _ => Err(format!("`{s}`: expected two finite numbers like 135,35")),
    }
}
