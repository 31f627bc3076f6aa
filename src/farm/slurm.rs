//! `sylva farm slurm`: writes a farm folder's plan and its batch scripts (a job array, one
//! task a shard, and a merge job that runs after every task succeeded), and with `--submit`
//! submits both.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail, ensure};

use super::{Plan, parse_fly, part_dir};
use crate::output::write_bytes;

/// Arguments of `sylva farm slurm`.
#[derive(clap::Args, Debug)]
pub struct SlurmArgs {
    /// Scene file; default: the built-in scene.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Frames of the walk.
    #[arg(long, default_value_t = 120)]
    pub frames: usize,
    /// Shards: array tasks, each rendering a range of the walk.
    #[arg(long, default_value_t = 4)]
    pub shards: usize,
    /// The farm folder (on a filesystem every node sees).
    #[arg(long)]
    pub out: PathBuf,
    /// Slurm partition of both jobs.
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each task, HH:MM:SS.
    #[arg(long)]
    pub time: Option<String>,
    /// Memory of each task (`--mem` of sbatch: 8G, 16000M); none asked by default.
    #[arg(long)]
    pub mem: Option<String>,
    /// CPUs of each task (lavapipe renders on them); one by default.
    #[arg(long)]
    pub cpus_per_task: Option<u32>,
    /// Further `fly` arguments for every shard (one string, split as a shell would), e.g.
    /// "--width 1920 --height 1080"; `--shadow-cache off` is added unless set here.
    #[arg(long, default_value = "", allow_hyphen_values = true)]
    pub fly_args: String,
    /// Warm-up frames before each shard (as `fly --warmup`).
    #[arg(long, default_value_t = crate::fly::DEFAULT_WARMUP)]
    pub warmup: usize,
    /// Each shard also encodes its frames as a video; the merge joins them into `video.mp4`.
    #[arg(long)]
    pub video: bool,
    /// Frames per second of the video.
    #[arg(long, default_value_t = 30)]
    pub fps: u32,
    /// Submit the jobs with sbatch and print their ids.
    #[arg(long)]
    pub submit: bool,
}

/// The array script's name in the farm folder.
pub const SHARDS_SCRIPT: &str = "shards.sbatch";
/// The merge script's name in the farm folder.
pub const MERGE_SCRIPT: &str = "merge.sbatch";

/// Quotes a word for a POSIX shell.
fn quote(s: &str) -> String {
    shlex::try_quote(s).map_or_else(|_| format!("'{}'", s.replace('\'', "'\\''")), |q| q.into_owned())
}

fn check_time(t: &str) -> Result<()> {
    let parts: Vec<&str> = t.split(':').collect();
    let ok = parts.len() == 3
        && parts.iter().all(|p| !p.is_empty() && p.len() <= 4 && p.bytes().all(|b| b.is_ascii_digit()));
    ensure!(ok, "--time {t}: expected HH:MM:SS");
    Ok(())
}

/// The `#SBATCH` header both scripts share.
fn header(a: &SlurmArgs, name: &str, log: &str, dir: &Path) -> String {
    let mut h = format!("#!/bin/bash\n#SBATCH --job-name={name}\n#SBATCH --ntasks=1\n");
    h += &format!("#SBATCH --output={}\n", quote(&dir.join("logs").join(log).display().to_string()));
    if let Some(p) = &a.partition {
        h += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &a.time {
        h += &format!("#SBATCH --time={t}\n");
    }
    if let Some(m) = &a.mem {
        h += &format!("#SBATCH --mem={m}\n");
    }
    if let Some(c) = a.cpus_per_task {
        h += &format!("#SBATCH --cpus-per-task={c}\n");
    }
    h
}

/// The two scripts' texts: the array and the merge.
fn scripts(a: &SlurmArgs, plan: &Plan, dir: &Path) -> (String, String) {
    let exe = quote(&plan.sylva.display().to_string());
    let folder = quote(&dir.display().to_string());
    let mut shards = header(a, "sylva-shards", "shard-%a.log", dir);
    shards += &format!("#SBATCH --array=0-{}\n", plan.shards - 1);
    shards += "# One shard of the walk a task: the frames of its range that are not done yet.\n";
    shards += &format!("set -euo pipefail\nexec {exe} farm shard {folder} --task \"$SLURM_ARRAY_TASK_ID\"\n");
    let mut merge = header(a, "sylva-merge", "merge.log", dir);
    merge += "# Submitted with --dependency=afterok on the array: runs once every shard succeeded.\n";
    merge += &format!("set -euo pipefail\nexec {exe} farm merge {folder}\n");
    (shards, merge)
}

/// Runs `sbatch --parsable` with `args`; returns the job id.
fn sbatch(args: &[&str]) -> Result<String> {
    let out =
        Command::new("sbatch").arg("--parsable").args(args).output().context("running sbatch (is Slurm installed?)")?;
    if !out.status.success() {
        bail!("sbatch {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim());
    }
    let text = String::from_utf8_lossy(&out.stdout);
    // `--parsable` prints "id" or "id;cluster".
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    ensure!(!id.is_empty() && id.bytes().all(|b| b.is_ascii_digit()), "sbatch printed no job id: {text}");
    Ok(id)
}

/// Runs `sylva farm slurm`.
pub fn slurm(a: &SlurmArgs) -> Result<()> {
    let sylva = std::env::current_exe().context("finding the sylva binary")?;
    let sylva = sylva.canonicalize().unwrap_or(sylva);
    let scene =
        a.scene.as_ref().map(|s| s.canonicalize().with_context(|| format!("--scene {}", s.display()))).transpose()?;
    let fly_args =
        shlex::split(&a.fly_args).with_context(|| format!("--fly-args {:?}: unbalanced quotes", a.fly_args))?;
    for reserved in ["--range", "--warmup", "--out", "--frames", "--scene", "--video"] {
        ensure!(
            !fly_args.iter().any(|f| f == reserved || f.starts_with(&format!("{reserved}="))),
            "--fly-args: {reserved} is the farm's to set"
        );
    }
    if let Some(t) = &a.time {
        check_time(t)?;
    }
    if let Some(m) = &a.mem {
        let digits = m.trim_end_matches(['K', 'M', 'G', 'T']);
        ensure!(
            !digits.is_empty() && digits.len() + 1 >= m.len() && digits.bytes().all(|b| b.is_ascii_digit()),
            "--mem {m}: expected a size like 8G or 16000M"
        );
    }
    ensure!(a.cpus_per_task != Some(0), "--cpus-per-task 0: must be at least 1");
    if let Some(p) = &a.partition {
        ensure!(
            !p.is_empty() && p.bytes().all(|b| b.is_ascii_alphanumeric() || b"_-.,".contains(&b)),
            "--partition {p}: not a partition name"
        );
    }
    let plan = Plan {
        sylva,
        scene,
        frames: a.frames,
        shards: a.shards,
        warmup: a.warmup,
        fly_args: super::shard_fly_args(fly_args),
        video: a.video,
        fps: a.fps,
    };
    plan.check()?;
    // Every shard's arguments parse as `fly` parses them, before anything is written.
    for r in plan.ranges() {
        parse_fly(&plan.fly_args(&r, &part_dir(&a.out, &r)))?;
    }
    std::fs::create_dir_all(a.out.join("logs")).with_context(|| a.out.display().to_string())?;
    let dir = a.out.canonicalize().with_context(|| a.out.display().to_string())?;
    plan.write(&dir)?;
    let (shards, merge) = scripts(a, &plan, &dir);
    write_bytes(shards.as_bytes(), &dir.join(SHARDS_SCRIPT))?;
    write_bytes(merge.as_bytes(), &dir.join(MERGE_SCRIPT))?;
    let (s, m) = (dir.join(SHARDS_SCRIPT), dir.join(MERGE_SCRIPT));
    if !a.submit {
        return crate::outln!(
            "wrote {} and {}; submit with:\n  jid=$(sbatch --parsable {}) && sbatch --dependency=afterok:${{jid%%;*}} {}",
            s.display(),
            m.display(),
            quote(&s.display().to_string()),
            quote(&m.display().to_string())
        );
    }
    let array = sbatch(&[&s.display().to_string()])?;
    let merged = sbatch(&[&format!("--dependency=afterok:{array}"), &m.display().to_string()])?;
    crate::outln!("submitted shards as job {array} ({} tasks) and the merge as job {merged}", plan.shards)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_call_the_binary_by_path_and_the_merge_waits() {
        let a = SlurmArgs {
            scene: None,
            frames: 24,
            shards: 4,
            out: "/farm dir".into(),
            partition: Some("gpu".into()),
            time: Some("01:00:00".into()),
            mem: None,
            cpus_per_task: None,
            fly_args: String::new(),
            warmup: 8,
            video: false,
            fps: 30,
            submit: false,
        };
        let plan = Plan {
            sylva: "/opt/sylva/bin/sylva".into(),
            scene: None,
            frames: 24,
            shards: 4,
            warmup: 8,
            fly_args: vec![],
            video: false,
            fps: 30,
        };
        let (s, m) = scripts(&a, &plan, Path::new("/farm dir"));
        assert!(s.contains("#SBATCH --array=0-3\n") && s.contains("#SBATCH --partition=gpu\n"), "{s}");
        assert!(s.contains("exec /opt/sylva/bin/sylva farm shard '/farm dir' --task \"$SLURM_ARRAY_TASK_ID\""), "{s}");
        assert!(!s.contains("--mem") && !s.contains("--cpus"), "no resources beyond one task unless asked");
        assert!(m.contains("farm merge '/farm dir'") && !m.contains("--array"), "{m}");
        assert!(check_time("1:00").is_err() && check_time("01:00:00").is_ok());
    }
}
