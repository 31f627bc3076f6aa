//! `sylva farm shard DIR --task K`: one array task. Finds which frames of its range are done
//! (in any part under `DIR/parts/`) and renders each run of missing ones as a part, a `fly
//! --range` with the plan's warm-up, in this process.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, ensure};

use super::{Plan, parse_fly, part_dir};

/// Arguments of `sylva farm shard`.
#[derive(clap::Args, Debug)]
pub struct ShardArgs {
    /// The farm folder (written by `farm slurm`).
    pub dir: PathBuf,
    /// The task index, 0 … shards − 1 (`$SLURM_ARRAY_TASK_ID`).
    #[arg(long)]
    pub task: usize,
}

/// One done frame: the part folder holding it and its row of the part's report.
#[derive(Debug, Clone)]
pub struct DoneFrame {
    /// The part's folder.
    pub part: PathBuf,
    /// The frame's row in the part's `report.json`.
    pub row: serde_json::Value,
    /// The part's host (`report.json`'s `host`).
    pub host: String,
    /// The part's adapter.
    pub adapter: String,
}

/// The part folders under `DIR/parts/`, in name order (their ranges' order).
fn parts(dir: &Path) -> Result<Vec<PathBuf>> {
    let root = dir.join("parts");
    if !root.is_dir() {
        return Ok(Vec::new());
    }
    let mut v: Vec<PathBuf> = std::fs::read_dir(&root)
        .with_context(|| root.display().to_string())?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    v.sort();
    Ok(v)
}

/// The frames done in every part, by frame index: the PNG decodes and the part's report has
/// the row. Where two parts hold a frame, the later part's is kept (a re-run's).
pub fn done_frames(dir: &Path, frames: usize) -> Result<BTreeMap<usize, DoneFrame>> {
    let mut done = BTreeMap::new();
    for part in parts(dir)? {
        let Ok(bytes) = std::fs::read(part.join("report.json")) else { continue };
        let Ok(report) = serde_json::from_slice::<serde_json::Value>(&bytes) else { continue };
        let host = report["host"].as_str().unwrap_or("").to_string();
        let adapter = report["adapter"].as_str().unwrap_or("").to_string();
        for row in report["frames"].as_array().into_iter().flatten() {
            let Some(i) = row["frame"].as_u64().map(|i| i as usize) else { continue };
            if i >= frames {
                continue;
            }
            let png = part.join("frames").join(format!("{i:04}.png"));
            if image::open(&png).is_ok() {
                done.insert(
                    i,
                    DoneFrame { part: part.clone(), row: row.clone(), host: host.clone(), adapter: adapter.clone() },
                );
            }
        }
    }
    Ok(done)
}

/// The maximal runs of indices in `range` not in `done`.
pub fn missing_runs(range: std::ops::Range<usize>, done: &BTreeMap<usize, DoneFrame>) -> Vec<std::ops::Range<usize>> {
    let mut runs: Vec<std::ops::Range<usize>> = Vec::new();
    for i in range.filter(|i| !done.contains_key(i)) {
        match runs.last_mut() {
            Some(r) if r.end == i => r.end = i + 1,
            _ => runs.push(i..i + 1),
        }
    }
    runs
}

/// Runs `sylva farm shard`.
pub fn shard(a: &ShardArgs) -> Result<()> {
    let plan = Plan::read(&a.dir)?;
    let ranges = plan.ranges();
    ensure!(a.task < ranges.len(), "--task {}: the farm has {} shards (0..{})", a.task, ranges.len(), ranges.len() - 1);
    let range = ranges[a.task].clone();
    let done = done_frames(&a.dir, plan.frames)?;
    let runs = missing_runs(range.clone(), &done);
    if runs.is_empty() {
        return crate::outln!("shard {}: frames {}..{} are all done", a.task, range.start, range.end);
    }
    for run in runs {
        let out = part_dir(&a.dir, &run);
        let args = parse_fly(&plan.fly_args(&run, &out))?;
        crate::outln!("shard {}: rendering frames {}..{} into {}", a.task, run.start, run.end, out.display())?;
        crate::fly::fly(&args)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_frames_make_runs() {
        let d = DoneFrame {
            part: PathBuf::new(),
            row: serde_json::Value::Null,
            host: String::new(),
            adapter: String::new(),
        };
        let done: BTreeMap<usize, DoneFrame> = [2, 3, 6].iter().map(|&i| (i, d.clone())).collect();
        assert_eq!(missing_runs(0..8, &done), vec![0..2, 4..6, 7..8]);
        assert_eq!(missing_runs(2..4, &done), Vec::<std::ops::Range<usize>>::new());
    }
}
