//! `sylva fly` under faults: SIGTERM and SIGINT stop after the
//! current frame with exit 143 / 130 and a complete report of the frames done; SIGKILL
//! leaves the CSV rows written so far and a report at most a few frames old, and never a
//! truncated trace; a failed run does not touch an earlier run's folder; a shorter rerun
//! removes the earlier run's extra frames.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn out(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sylva-fault-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A small, quick fly: what these tests judge is what it leaves on disk, not its pixels (no
/// TAA's still frames, no grass to choose).
fn fly(dir: &Path, frames: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sylva"));
    c.args(["fly", "--plants", "300", "--width", "64", "--height", "36", "--aa", "none", "--ground", "off"]);
    c.args(["--frames", frames, "--out"]).arg(dir);
    c
}

fn csv_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("frame_times.csv"))
        .map_or(0, |t| t.lines().filter(|l| l.starts_with(char::is_numeric)).count())
}

/// Waits until the run has written `n` CSV rows.
fn wait_rows(child: &mut Child, dir: &Path, n: usize) {
    let start = Instant::now();
    while csv_rows(dir) < n {
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        assert!(start.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn signal(child: &Child, sig: &str) {
    assert!(Command::new("kill").args([sig, &child.id().to_string()]).status().unwrap().success());
}

#[test]
fn sigterm_and_sigint_stop_with_a_report() {
    for (sig, code, name) in [("-TERM", 143, "SIGTERM"), ("-INT", 130, "SIGINT")] {
        let dir = out(name);
        let mut child = fly(&dir, "400").stderr(Stdio::piped()).spawn().unwrap();
        wait_rows(&mut child, &dir, 3);
        signal(&child, sig);
        let output = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(code), "{err}");
        assert!(err.contains(&format!("interrupted by {name}")), "{err}");
        let report = json(&dir.join("report.json"));
        let done = report["frames_done"].as_u64().unwrap() as usize;
        assert!((3..400).contains(&done), "{done}");
        assert_eq!(csv_rows(&dir), done);
        json(&dir.join("trace.json"));
        let run = json(&dir.join("run.json"));
        assert_eq!(run["interrupted"], name);
        assert_eq!(std::fs::read_dir(dir.join("frames")).unwrap().count(), done);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn sigkill_keeps_the_rows_and_a_recent_report_beside_nothing_of_an_earlier_run() {
    let dir = out("kill");
    // A complete earlier run into the same folder: after the kill, none of its files may
    // stand beside the new run's (they are in previous/).
    assert!(fly(&dir, "6").status().unwrap().success());
    let mut child = fly(&dir, "400").stderr(Stdio::null()).spawn().unwrap();
    wait_rows(&mut child, &dir, 11);
    signal(&child, "-KILL");
    child.wait().unwrap();
    let rows = csv_rows(&dir);
    assert!(rows >= 11);
    let report = json(&dir.join("report.json"));
    let done = report["frames_done"].as_u64().unwrap() as usize;
    assert!(done >= 8 && rows - done <= 8, "report of {done} frames, {rows} rows");
    assert!(!dir.join("trace.json").exists(), "a trace of an unfinished run");
    assert!(!dir.join("run.json").exists() && !dir.join("frame_times.png").exists(), "files of the earlier run");
    let frames = std::fs::read_dir(dir.join("frames")).unwrap().count();
    assert!(frames >= rows && frames <= rows + 1, "{frames} frames for {rows} rows");
    assert_eq!(json(&dir.join("previous/run.json"))["frames"], 6);
    assert_eq!(std::fs::read_dir(dir.join("previous/frames")).unwrap().count(), 6);
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.len() <= 1, "{leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_run_leaves_the_earlier_one_and_a_new_one_moves_it_into_previous() {
    let dir = out("rerun");
    assert!(fly(&dir, "6").status().unwrap().success());
    let trace = std::fs::read(dir.join("trace.json")).unwrap();
    let report = std::fs::read(dir.join("report.json")).unwrap();
    // Fails on the frame size: nothing in the folder changes.
    let bad = Command::new(env!("CARGO_BIN_EXE_sylva"))
        .args(["fly", "--plants", "300", "--width", "0", "--frames", "3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert_eq!(std::fs::read(dir.join("trace.json")).unwrap(), trace);
    assert_eq!(std::fs::read(dir.join("report.json")).unwrap(), report);
    // A shorter run: its 3 frames, not the earlier run's 6.
    assert!(fly(&dir, "3").status().unwrap().success());
    let mut frames: Vec<String> = std::fs::read_dir(dir.join("frames"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    frames.sort();
    assert_eq!(frames, ["0000.png", "0001.png", "0002.png"]);
    let run = json(&dir.join("run.json"));
    // The earlier run's 6 frames and its 5 files, beside nothing of this run's.
    assert_eq!(run["previous_run"]["files_moved"], 11);
    assert_eq!(std::fs::read(dir.join("previous/trace.json")).unwrap(), trace);
    assert_eq!(std::fs::read_dir(dir.join("previous/frames")).unwrap().count(), 6);
    assert!(run["files"].as_array().unwrap().iter().any(|f| f == "trace.json"));
    // --no-frames keeps no frames of the earlier run.
    assert!(fly(&dir, "2").arg("--no-frames").status().unwrap().success());
    assert_eq!(std::fs::read_dir(dir.join("frames")).map_or(0, |d| d.count()), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every file under `dir`, recursively.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() { out.extend(files(&p)) } else { out.push(p) }
    }
    out
}

/// A full disk, made with a file-size limit (`ulimit -f`, SIGXFSZ ignored: writes fail with
/// EFBIG on the same paths ENOSPC takes), at several sizes so that different files hit it:
/// the run exits 2 with one line naming the file; no temporary or partial file is left;
/// every JSON file there parses and every PNG decodes.
#[test]
fn a_full_disk_fails_clearly_and_leaves_no_partial_files() {
    let mut failures = 0;
    for blocks in [4, 24, 60, 100, 400] {
        let dir = out(&format!("full-{blocks}"));
        let cmd = fly(&dir, "30");
        let args: Vec<String> = cmd.get_args().map(|a| format!("'{}'", a.to_string_lossy())).collect();
        let script =
            format!("ulimit -f {blocks}; trap '' XFSZ; exec '{}' {}", env!("CARGO_BIN_EXE_sylva"), args.join(" "));
        let o = Command::new("sh").args(["-c", &script]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        if !o.status.success() {
            failures += 1;
            assert_eq!(o.status.code(), Some(2), "{blocks} blocks: {err}");
            let last = err.lines().last().unwrap_or("");
            assert!(
                last.contains(&dir.display().to_string()) && last.contains("too large"),
                "{blocks} blocks: `{last}`"
            );
        }
        for f in files(&dir) {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            let known = ["frame_times.csv", "frame_times.png", "report.json", "run.json", "trace.json"]
                .contains(&name.as_str())
                || (f.parent().is_some_and(|p| p.ends_with("frames")) && name.len() == 8 && name.ends_with(".png"));
            assert!(known, "{blocks} blocks: left {}", f.display());
            match f.extension().and_then(|e| e.to_str()) {
                Some("json") => {
                    json(&f);
                }
                Some("png") => {
                    image::open(&f).unwrap_or_else(|e| panic!("{blocks} blocks: {}: {e}", f.display()));
                }
                _ => {}
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(failures >= 3, "only {failures} of 5 limits were hit");
}
