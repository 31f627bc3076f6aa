//! `sylva farm merge DIR`: puts a farm's parts together. Refuses a gap (naming the missing
//! frames); writes `frames/NNNN.png`, `report.json` (every frame once, with its shard, host
//! and part), `frame_times.csv`, the video when the plan asks for one (the parts' videos
//! joined without re-encoding where they cover the walk, else encoded from the frames) and
//! `run.json` naming every file, each through the one writer.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};

use super::shard::{DoneFrame, done_frames, missing_runs};
use super::{PART_VIDEO, Plan, slurm::SHARDS_SCRIPT};
use crate::output::write_bytes;

/// Arguments of `sylva farm merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The farm folder (written by `farm slurm`).
    pub dir: PathBuf,
}

/// Ranges as "3..5, 9" for messages.
fn describe(runs: &[std::ops::Range<usize>]) -> String {
    let shown: Vec<String> = runs
        .iter()
        .take(12)
        .map(|r| if r.len() == 1 { r.start.to_string() } else { format!("{}..{}", r.start, r.end) })
        .collect();
    let more = if runs.len() > 12 { format!(" and {} more runs", runs.len() - 12) } else { String::new() };
    format!("{}{more}", shown.join(", "))
}

/// The part's range from its `report.json`.
fn part_range(part: &Path) -> Option<std::ops::Range<usize>> {
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(part.join("report.json")).ok()?).ok()?;
    let r = v["range"].as_array()?;
    Some(r.first()?.as_u64()? as usize..r.get(1)?.as_u64()? as usize)
}

/// The CSV lines of a part's frames, by frame index, and its header.
fn part_csv(part: &Path) -> Result<(String, std::collections::HashMap<usize, String>)> {
    let path = part.join("frame_times.csv");
    let text = std::fs::read_to_string(&path).with_context(|| path.display().to_string())?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("frame").to_string();
    let rows = lines
        .filter_map(|l| l.split(',').next().and_then(|f| f.parse::<usize>().ok()).map(|i| (i, l.to_string())))
        .collect();
    Ok((header, rows))
}

/// The parts' videos joined in order when every part chosen gave its whole range and has a
/// video; `None` if they do not cover the walk that way.
fn concat_list(chosen: &[&DoneFrame], frames: usize) -> Option<Vec<PathBuf>> {
    let mut list: Vec<PathBuf> = Vec::new();
    let mut i = 0;
    while i < frames {
        let part = &chosen[i].part;
        let r = part_range(part)?;
        if r.start != i || r.end > frames || (r.clone()).any(|j| &chosen[j].part != part) {
            return None;
        }
        let v = part.join(PART_VIDEO);
        if !v.is_file() {
            return None;
        }
        list.push(v);
        i = r.end;
    }
    Some(list)
}

/// Joins `list` into `out` with ffmpeg's concat demuxer, copying the streams.
fn concat_videos(list: &[PathBuf], out: &Path) -> Result<()> {
    let dir = out.parent().unwrap_or(Path::new("."));
    let text: String =
        list.iter().map(|p| format!("file '{}'\n", p.display().to_string().replace('\'', "'\\''"))).collect();
    let list_file = dir.join(format!(".concat.{}.txt", std::process::id()));
    std::fs::write(&list_file, text).with_context(|| list_file.display().to_string())?;
    let tmp = dir.join(format!(".video.{}.tmp.mp4", std::process::id()));
    let status = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "concat", "-safe", "0", "-i"])
        .arg(&list_file)
        .args(["-c", "copy", "-movflags", "+faststart"])
        .arg(&tmp)
        .stdout(Stdio::null())
        .status();
    let _ = std::fs::remove_file(&list_file);
    match status {
        Ok(s) if s.success() => std::fs::rename(&tmp, out).with_context(|| out.display().to_string()),
        other => {
            let _ = std::fs::remove_file(&tmp);
            bail!("{}: ffmpeg could not join the parts' videos ({other:?})", out.display())
        }
    }
}

/// Runs `sylva farm merge`.
pub fn merge(a: &MergeArgs) -> Result<()> {
    let plan = Plan::read(&a.dir)?;
    let done = done_frames(&a.dir, plan.frames)?;
    let missing = missing_runs(0..plan.frames, &done);
    if !missing.is_empty() {
        let n: usize = missing.iter().map(|r| r.len()).sum();
        bail!(
            "{}: {n} of {} frames missing: {} (re-run the shards: sbatch {})",
            a.dir.display(),
            plan.frames,
            describe(&missing),
            a.dir.join(SHARDS_SCRIPT).display()
        );
    }
    let chosen: Vec<&DoneFrame> = (0..plan.frames).filter_map(|i| done.get(&i)).collect();
    let mut files: Vec<String> = Vec::new();
    let mut csv_header = String::new();
    let mut csv = String::new();
    let mut csvs: std::collections::HashMap<PathBuf, std::collections::HashMap<usize, String>> = Default::default();
    let mut rows = Vec::with_capacity(plan.frames);
    let bar = indicatif::ProgressBar::new(plan.frames as u64);
    for (i, d) in chosen.iter().enumerate() {
        let name = format!("frames/{i:04}.png");
        let src = d.part.join(&name);
        let bytes = std::fs::read(&src).with_context(|| src.display().to_string())?;
        write_bytes(&bytes, &a.dir.join(&name))?;
        if !csvs.contains_key(&d.part) {
            let (h, r) = part_csv(&d.part)?;
            csv_header = h;
            csvs.insert(d.part.clone(), r);
        }
        let line = csvs.get(&d.part).and_then(|r| r.get(&i)).cloned().unwrap_or_else(|| i.to_string());
        let shard = plan.shard_of(i);
        csv += &format!("{line},{shard},{}\n", d.host);
        let mut row = d.row.clone();
        if let serde_json::Value::Object(m) = &mut row {
            m.insert("shard".into(), shard.into());
            m.insert("host".into(), d.host.clone().into());
            m.insert(
                "part".into(),
                d.part.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default().into(),
            );
        }
        rows.push(row);
        bar.inc(1);
    }
    bar.finish_and_clear();
    write_bytes(format!("{csv_header},shard,host\n{csv}").as_bytes(), &a.dir.join("frame_times.csv"))?;
    files.push("frame_times.csv".into());
    let mut hosts: Vec<&str> = chosen.iter().map(|d| d.host.as_str()).collect();
    hosts.sort_unstable();
    hosts.dedup();
    let report = serde_json::json!({
        "adapter": chosen.first().map(|d| d.adapter.clone()),
        "command": "farm merge",
        "walk_frames": plan.frames,
        "frames_done": rows.len(),
        "shards": plan.shards,
        "warmup": plan.warmup,
        "hosts": hosts,
        "frames": rows,
    });
    write_bytes(serde_json::to_string_pretty(&report)?.as_bytes(), &a.dir.join("report.json"))?;
    files.push("report.json".into());
    if plan.video {
        let out = a.dir.join("video.mp4");
        let how = match concat_list(&chosen, plan.frames) {
            Some(list) => {
                concat_videos(&list, &out)?;
                format!("joined from {} parts' videos without re-encoding", list.len())
            }
            None => {
                encode(&a.dir, plan.frames, plan.fps, &out)?;
                "encoded from the merged frames (the parts' videos do not cover the walk in order)".to_string()
            }
        };
        crate::outln!("wrote {}: {how}", out.display())?;
        files.push("video.mp4".into());
    }
    files.push("run.json".into());
    let run = serde_json::json!({
        "command": "farm merge",
        "files": files,
        "frames": plan.frames,
        "frame_files": "frames/0000.png … in order",
    });
    write_bytes(serde_json::to_string_pretty(&run)?.as_bytes(), &a.dir.join("run.json"))?;
    crate::outln!("merged {} frames of {} shards into {}", plan.frames, plan.shards, a.dir.display())
}

/// Encodes the merged frames as the fly's video would be.
fn encode(dir: &Path, frames: usize, fps: u32, out: &Path) -> Result<()> {
    let first = image::open(dir.join("frames/0000.png")).context("frames/0000.png")?.to_rgba8();
    let mut v = crate::fly::video::Video::start(out, first.width(), first.height(), fps)?;
    for i in 0..frames {
        let p = dir.join(format!("frames/{i:04}.png"));
        v.push(&image::open(&p).with_context(|| p.display().to_string())?.to_rgba8())?;
    }
    v.finish().map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_frames_are_named_compactly() {
        assert_eq!(describe(&[3..6, 9..10]), "3..6, 9");
        let many: Vec<_> = (0..20).map(|i| i * 2..i * 2 + 1).collect();
        assert!(describe(&many).ends_with("and 8 more runs"));
    }
}
