//! `sylva farm` on a real Slurm: a one-node Slurm started from Debian's packages
//! (tests/slurm/one_node.sh) runs a 4-task array over a 12-frame walk of 1,000 plants at
//! 160×90 and the merge job after it; every merged frame is compared with a one-run fly of the same walk.
//! Then the farm's repairs: a lost frame is named by the merge and re-rendered alone by its
//! task. Where no Slurm can start the test says so, and fails under CI.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use sylva::report::image_metrics::flip_mean;

const FRAMES: usize = 12;
/// Frames each of the 4 shards renders.
const PER_SHARD: usize = FRAMES / 4;
/// Small enough that the one run and the array take seconds: the farm's work is the
/// splitting, warming up and merging, whatever the frame.
const SIZE: [&str; 6] = ["--plants", "1000", "--width", "160", "--height", "90"];

fn sylva() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sylva"))
}

fn run(c: &mut Command) -> String {
    let out = c.output().unwrap_or_else(|e| panic!("{c:?}: {e}"));
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{c:?} failed: {text}");
    text
}

/// A one-node Slurm for the test's lifetime.
struct Slurm {
    dir: PathBuf,
    conf: String,
}

impl Slurm {
    fn start(dir: &Path) -> Result<Slurm, String> {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/one_node.sh");
        let out = Command::new("bash").arg(&script).arg("start").arg(dir).output().map_err(|e| e.to_string())?;
        if !out.status.success() {
            return Err(String::from_utf8_lossy(&out.stderr).trim().to_string());
        }
        let conf = String::from_utf8_lossy(&out.stdout).trim().to_string();
        Ok(Slurm { dir: dir.to_path_buf(), conf })
    }

    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// Waits for a job to leave the queue; returns its final state.
    fn wait(&self, job: &str) -> String {
        let start = Instant::now();
        loop {
            let out = self.command("scontrol").args(["show", "job", job]).output().expect("scontrol");
            let text = String::from_utf8_lossy(&out.stdout).to_string();
            let state = text.split_whitespace().find_map(|w| w.strip_prefix("JobState=")).unwrap_or("").to_string();
            if ["COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY"].contains(&state.as_str()) {
                return state;
            }
            assert!(start.elapsed() < Duration::from_secs(1200), "job {job} still {state} after 20 minutes");
            std::thread::sleep(Duration::from_millis(500));
        }
    }
}

impl Drop for Slurm {
    fn drop(&mut self) {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/one_node.sh");
        let _ = Command::new("bash").arg(script).arg("stop").arg(&self.dir).status();
    }
}

fn png(dir: &Path, i: usize) -> image::RgbaImage {
    let p = dir.join(format!("frames/{i:04}.png"));
    image::open(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).to_rgba8()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

#[test]
fn a_slurm_array_renders_the_walk_a_one_run_fly_renders() {
    let root = std::env::temp_dir().join(format!("sylva-farm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let slurm = match Slurm::start(&root.join("slurm")) {
        Ok(s) => s,
        Err(why) => {
            assert!(std::env::var_os("CI").is_none(), "CI must run a Slurm (see .ci/run): {why}");
            eprintln!("no Slurm could start here, farm test skipped: {why}");
            return;
        }
    };
    let one = root.join("one_run");
    // The farm's shards fly with every cascade drawn every frame (a cached map's schedule
    // depends on every earlier frame); so does the one run they are compared with.
    run(sylva()
        .args(["fly", "--frames", &FRAMES.to_string(), "--shadow-cache", "off"])
        .args(SIZE)
        .arg("--out")
        .arg(&one));

    let farm = root.join("farm");
    let submitted = run(slurm
        .command(env!("CARGO_BIN_EXE_sylva"))
        .args(["farm", "slurm", "--frames", &FRAMES.to_string(), "--shards", "4", "--fly-args"])
        .arg(SIZE.join(" "))
        .arg("--out")
        .arg(&farm)
        .arg("--submit"));
    let ids: Vec<&str> = submitted.split_whitespace().filter(|w| w.bytes().all(|b| b.is_ascii_digit())).collect();
    assert!(ids.len() >= 2, "job ids in: {submitted}");
    let (array, merge) = (ids[0], ids[ids.len() - 1]);
    let state = slurm.wait(merge);
    let logs = std::fs::read_dir(farm.join("logs"))
        .map(|d| d.filter_map(|e| e.ok()).map(|e| std::fs::read_to_string(e.path()).unwrap_or_default()).collect())
        .unwrap_or_else(|_| Vec::<String>::new());
    assert_eq!(state, "COMPLETED", "merge job {merge} after array {array}: {state}; logs: {logs:?}");

    // Every frame once, with its shard and host; each shard frame as the one run's.
    let report = json(&farm.join("report.json"));
    let rows = report["frames"].as_array().unwrap();
    let frames: Vec<u64> = rows.iter().map(|r| r["frame"].as_u64().unwrap()).collect();
    assert_eq!(frames, (0..FRAMES as u64).collect::<Vec<_>>());
    let shards: Vec<u64> = rows.iter().map(|r| r["shard"].as_u64().unwrap()).collect();
    assert_eq!(shards, (0..FRAMES as u64).map(|i| i / PER_SHARD as u64).collect::<Vec<_>>());
    assert!(rows.iter().all(|r| !r["host"].as_str().unwrap_or("").is_empty()));
    let flips: Vec<f64> = (0..FRAMES).map(|i| flip_mean(&png(&farm, i), &png(&one, i))).collect();
    let mean = flips.iter().sum::<f64>() / flips.len() as f64;
    assert!(mean <= 0.002 && flips.iter().all(|&f| f <= 0.01), "FLIP against the one run: {flips:?}");
    let csv = std::fs::read_to_string(farm.join("frame_times.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + FRAMES);
    assert!(csv.lines().next().unwrap().ends_with(",shard,host"));
    let run_json = json(&farm.join("run.json"));
    for f in ["report.json", "frame_times.csv", "run.json"] {
        assert!(run_json["files"].as_array().unwrap().iter().any(|x| x == f), "run.json names {f}");
    }

    // A frame lost from its part: the merge names it, its task renders it alone.
    let part = farm.join("parts/000003-000006");
    std::fs::write(part.join("frames/0004.png"), b"not a png").unwrap();
    let out = slurm.command(env!("CARGO_BIN_EXE_sylva")).args(["farm", "merge"]).arg(&farm).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("1 of 12 frames missing: 4 "), "{err}");
    let again = run(sylva().args(["farm", "shard"]).arg(&farm).args(["--task", "1"]));
    assert!(again.contains("rendering frames 4..5"), "{again}");
    assert!(run(sylva().args(["farm", "shard"]).arg(&farm).args(["--task", "1"])).contains("all done"));
    run(sylva().args(["farm", "merge"]).arg(&farm));
    let f4 = flip_mean(&png(&farm, 4), &png(&one, 4));
    assert!(f4 <= 0.01, "re-rendered frame 4: FLIP {f4}");
    drop(slurm);
    std::fs::remove_dir_all(&root).ok();
}
