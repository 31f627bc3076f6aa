//! `sylva farm`: a walk split into shards rendered by a Slurm job array and put back
//! together. `farm slurm` writes the plan (`farm.json`) and the batch scripts into a folder;
//! each array task runs `farm shard` (one `fly --range` per run of frames still missing,
//! with its warm-up), into `parts/` under the folder; `farm merge` checks that every frame
//! is there once and writes the walk's frames, report, CSV, video and `run.json`.
//!
//! A frame is done when its PNG decodes and its part's `report.json` holds its row; a
//! re-run of a task renders only the frames of its range that are not done.

pub mod merge;
pub mod shard;
pub mod slurm;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, ensure};
use serde::{Deserialize, Serialize};

use crate::output::write_bytes;

/// The plan of a farm run, `farm.json` in its folder: what every task and the merge read.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Plan {
    /// The sylva binary the scripts call (absolute).
    pub sylva: PathBuf,
    /// The scene file (absolute), or none for the built-in scene.
    pub scene: Option<PathBuf>,
    /// Frames of the walk.
    pub frames: usize,
    /// Shards (array tasks).
    pub shards: usize,
    /// Warm-up frames before each shard (`fly --warmup`).
    pub warmup: usize,
    /// Further `fly` arguments, one string each (with `--shadow-cache off` unless the user
    /// chose: see [`shard_fly_args`]).
    pub fly_args: Vec<String>,
    /// Whether each part also writes a video and the merge joins them.
    pub video: bool,
    /// Frames per second: the wind's clock (frame i at i / fps) and the video's rate.
    pub fps: u32,
}

/// The plan's file name in a farm folder.
pub const PLAN_FILE: &str = "farm.json";

/// Splits `frames` into `shards` ranges as even as can be, in order, none empty.
pub fn shard_ranges(frames: usize, shards: usize) -> Vec<std::ops::Range<usize>> {
    (0..shards).map(|k| k * frames / shards..(k + 1) * frames / shards).filter(|r| !r.is_empty()).collect()
}

impl Plan {
    /// Checks the counts.
    pub fn check(&self) -> Result<()> {
        ensure!((1..=1_000_000).contains(&self.frames), "--frames {}: must be in 1..=1000000", self.frames);
        ensure!(
            (1..=self.frames.min(10_000)).contains(&self.shards),
            "--shards {}: must be in 1..={} (at most one a frame)",
            self.shards,
            self.frames.min(10_000)
        );
        Ok(())
    }

    /// Reads `DIR/farm.json`.
    pub fn read(dir: &Path) -> Result<Plan> {
        let path = dir.join(PLAN_FILE);
        let text = std::fs::read(&path).with_context(|| format!("{}: not a farm folder", path.display()))?;
        let plan: Plan = serde_json::from_slice(&text).with_context(|| path.display().to_string())?;
        plan.check().with_context(|| path.display().to_string())?;
        Ok(plan)
    }

    /// Writes `DIR/farm.json`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_bytes(serde_json::to_string_pretty(self)?.as_bytes(), &dir.join(PLAN_FILE))
    }

    /// Frame ranges of the shards, by task index.
    pub fn ranges(&self) -> Vec<std::ops::Range<usize>> {
        shard_ranges(self.frames, self.shards)
    }

    /// The shard (task index) that frame `i` belongs to.
    pub fn shard_of(&self, i: usize) -> usize {
        self.ranges().iter().position(|r| r.contains(&i)).unwrap_or(0)
    }

    /// The `fly` arguments of a part rendering `range` into `out` (without the command name).
    pub fn fly_args(&self, range: &std::ops::Range<usize>, out: &Path) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(s) = &self.scene {
            v.extend(["--scene".to_string(), s.display().to_string()]);
        }
        v.extend(["--frames".to_string(), self.frames.to_string()]);
        v.extend(self.fly_args.iter().cloned());
        v.extend(["--range".to_string(), format!("{}..{}", range.start, range.end)]);
        v.extend(["--warmup".to_string(), self.warmup.to_string()]);
        // The wind's clock runs at it too, so every part is at its frames' times.
        v.extend(["--fps".to_string(), self.fps.to_string()]);
        if self.video {
            v.extend(["--video".to_string(), out.join(PART_VIDEO).display().to_string()]);
        }
        v.extend(["--out".to_string(), out.display().to_string()]);
        v
    }
}

/// The `fly` arguments every shard gets: the user's, and `--shadow-cache off` unless they
/// set `--shadow-cache`. A cached shadow map is drawn again on a schedule that depends on
/// every earlier frame (when its slice neared its edge, which cascade's deadline came
/// first), which no warm-up rebuilds: `bench farm` found shard frames 0.0043 mean FLIP (worst
/// 0.028) from a whole fly's with the cache, 0.0004 (worst 0.005) with every cascade drawn
/// every frame, which also gives the sharper shadows (docs/GUIDE.md).
pub fn shard_fly_args(user: Vec<String>) -> Vec<String> {
    let mut v = user;
    if !v.iter().any(|a| a == "--shadow-cache" || a.starts_with("--shadow-cache=")) {
        v.extend(["--shadow-cache".to_string(), "off".to_string()]);
    }
    v
}

/// A part's video file name.
pub const PART_VIDEO: &str = "video.mp4";

/// The folder of the part that renders `range`.
pub fn part_dir(dir: &Path, range: &std::ops::Range<usize>) -> PathBuf {
    dir.join("parts").join(format!("{:06}-{:06}", range.start, range.end))
}

/// The fly arguments as `sylva fly` parses them (checked before anything is written).
pub fn parse_fly(args: &[String]) -> Result<crate::fly::FlyArgs> {
    #[derive(clap::Parser)]
    #[command(name = "fly")]
    struct FlyCli {
        #[command(flatten)]
        fly: crate::fly::FlyArgs,
    }
    let cli = <FlyCli as clap::Parser>::try_parse_from(std::iter::once("fly".to_string()).chain(args.iter().cloned()))
        .map_err(|e| anyhow::anyhow!("fly arguments: {}", e.to_string().lines().next().unwrap_or("invalid")))?;
    Ok(cli.fly)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_the_walk_once_in_order() {
        for (frames, shards) in [(24, 4), (10, 3), (5, 5), (7, 1), (1000, 7)] {
            let r = shard_ranges(frames, shards);
            assert_eq!(r.len(), shards);
            assert_eq!(r[0].start, 0);
            assert_eq!(r.last().map(|r| r.end), Some(frames));
            assert!(r.windows(2).all(|w| w[0].end == w[1].start));
            let (lo, hi) = (r.iter().map(|r| r.len()).min(), r.iter().map(|r| r.len()).max());
            assert!(hi.unwrap() - lo.unwrap() <= 1, "{r:?}");
        }
    }

    #[test]
    fn a_part_flies_its_range_with_the_plan_arguments() {
        let plan = Plan {
            sylva: "/x/sylva".into(),
            scene: None,
            frames: 24,
            shards: 4,
            warmup: 8,
            fly_args: vec!["--width".into(), "320".into(), "--height".into(), "180".into()],
            video: false,
            fps: 30,
        };
        let a = parse_fly(&plan.fly_args(&(6..12), Path::new("/tmp/p"))).unwrap();
        assert_eq!((a.frames, a.width, a.height, a.range, a.warmup), (24, 320, 180, Some(6..12), 8));
        assert_eq!(shard_fly_args(vec![]), ["--shadow-cache", "off"]);
        assert_eq!(shard_fly_args(vec!["--shadow-cache=on".into()]), ["--shadow-cache=on"]);
        assert_eq!(plan.shard_of(11), 1);
        assert!(parse_fly(&["--bogus".into()]).is_err());
    }
}
