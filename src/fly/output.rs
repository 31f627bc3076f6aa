//! What `sylva fly` leaves on disk, and how it survives faults: the CSV is appended and
//! flushed every frame and the JSON report rewritten atomically every few frames, so a
//! killed run loses at most the last few frames; SIGINT and SIGTERM stop after the current
//! frame and the run exits 130 or 143 saying so; the Chrome trace is kept in memory and
//! written whole at the end (complete or absent); `run.json` names every file the run wrote.
//! Before the first frame, what an earlier run wrote into the folder is moved into
//! `previous/`, so that after any kill every file beside it belongs to this run.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result};

use crate::output::write_bytes;

/// SIGINT and SIGTERM, caught as flags checked between frames.
pub struct Signals {
    int: Arc<AtomicBool>,
    term: Arc<AtomicBool>,
}

impl Signals {
    /// Installs the flags (a second installation in the same process is fine).
    pub fn install() -> Result<Signals> {
        let (int, term) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicBool::new(false)));
        signal_hook::flag::register(signal_hook::consts::SIGINT, int.clone()).context("catching SIGINT")?;
        signal_hook::flag::register(signal_hook::consts::SIGTERM, term.clone()).context("catching SIGTERM")?;
        Ok(Signals { int, term })
    }

    /// The signal caught so far, if any.
    pub fn caught(&self) -> Option<Interrupted> {
        if self.term.load(Ordering::SeqCst) {
            Some(Interrupted { signal: "SIGTERM", code: 143, done: 0, requested: 0 })
        } else if self.int.load(Ordering::SeqCst) {
            Some(Interrupted { signal: "SIGINT", code: 130, done: 0, requested: 0 })
        } else {
            None
        }
    }
}

/// A run stopped by a signal; its files cover the frames done. `main` exits with `code`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Interrupted {
    /// The signal's name.
    pub signal: &'static str,
    /// Exit code (128 + the signal's number).
    pub code: u8,
    /// Frames done.
    pub done: usize,
    /// Frames requested.
    pub requested: usize,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "interrupted by {} after {} of {} frames; the report covers the frames done",
            self.signal, self.done, self.requested
        )
    }
}

impl std::error::Error for Interrupted {}

/// A `Write` into shared memory (the trace writer's thread writes, the run reads at the end).
#[derive(Clone, Default)]
pub struct SharedBuf(Arc<Mutex<Vec<u8>>>);

impl SharedBuf {
    /// Everything written so far.
    pub fn take(&self) -> Vec<u8> {
        self.0.lock().map(|mut b| std::mem::take(&mut *b)).unwrap_or_default()
    }
}

impl Write for SharedBuf {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().map_err(|_| std::io::Error::other("trace buffer poisoned"))?.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The output folder of one run.
pub struct FlyFiles {
    dir: PathBuf,
    csv: std::fs::File,
    written: Vec<String>,
    frames_written: usize,
    /// Files of an earlier run moved into `previous/`.
    previous: usize,
}

/// The files a run writes into its folder, besides `frames/`.
pub const RUN_FILES: [&str; 5] = ["run.json", "report.json", "frame_times.csv", "frame_times.png", "trace.json"];

/// Moves an earlier run's files ([`RUN_FILES`] and `frames/`) from `dir` into
/// `dir/previous/`, replacing what an even earlier run left there; other files are left
/// alone. Returns how many were moved.
fn set_aside(dir: &Path) -> Result<usize> {
    let frames = dir.join("frames");
    let present: Vec<&str> = RUN_FILES.iter().copied().filter(|f| dir.join(f).symlink_metadata().is_ok()).collect();
    let has_frames = frames.is_dir();
    if present.is_empty() && !has_frames {
        return Ok(0);
    }
    let previous = dir.join("previous");
    let shown = previous.display().to_string();
    if previous.symlink_metadata().is_ok_and(|m| m.is_dir()) {
        std::fs::remove_dir_all(&previous).with_context(|| format!("{shown}: removing an earlier run's files"))?;
    }
    std::fs::create_dir(&previous).with_context(|| shown.clone())?;
    for f in &present {
        std::fs::rename(dir.join(f), previous.join(f))
            .with_context(|| format!("{}: moving into {shown}", dir.join(f).display()))?;
    }
    let mut moved = present.len();
    if has_frames {
        moved += std::fs::read_dir(&frames).map_or(0, |d| d.count());
        std::fs::rename(&frames, previous.join("frames"))
            .with_context(|| format!("{}: moving into {shown}", frames.display()))?;
    }
    Ok(moved)
}

impl FlyFiles {
    /// Creates the folder, moves what an earlier run wrote there into `previous/` (so that
    /// after any kill every file beside `previous/` belongs to this run), creates `frames/`
    /// unless no frames are written, and starts the CSV.
    pub fn create(dir: &Path, header: &str, frames: bool) -> Result<FlyFiles> {
        let name = dir.display().to_string();
        if dir.metadata().is_ok_and(|m| !m.is_dir()) {
            anyhow::bail!("--out {name}: is a file, not a folder");
        }
        std::fs::create_dir_all(dir).with_context(|| name.clone())?;
        let previous = set_aside(dir)?;
        if frames {
            std::fs::create_dir_all(dir.join("frames")).with_context(|| format!("{name}/frames"))?;
        }
        let path = dir.join("frame_times.csv");
        let mut csv = std::fs::File::create(&path).with_context(|| path.display().to_string())?;
        csv.write_all(header.as_bytes()).with_context(|| path.display().to_string())?;
        Ok(FlyFiles {
            dir: dir.to_path_buf(),
            csv,
            written: vec!["frame_times.csv".into()],
            frames_written: 0,
            previous,
        })
    }

    /// A path inside the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Appends CSV text and flushes it to the file.
    pub fn append_csv(&mut self, text: &str) -> Result<()> {
        let path = self.dir.join("frame_times.csv");
        self.csv.write_all(text.as_bytes()).and_then(|_| self.csv.flush()).with_context(|| path.display().to_string())
    }

    /// Writes a file of the folder atomically and remembers it.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        write_bytes(bytes, &self.dir.join(name))?;
        if !self.written.iter().any(|w| w == name) {
            self.written.push(name.to_string());
        }
        Ok(())
    }

    /// Remembers a file written by other means.
    pub fn record(&mut self, name: &str) {
        if !self.written.iter().any(|w| w == name) {
            self.written.push(name.to_string());
        }
    }

    /// Counts a frame image written as `frames/NNNN.png`.
    pub fn frame_written(&mut self) {
        self.frames_written += 1;
    }

    /// Writes `run.json`: the files this run wrote, its frames, and where an earlier run's
    /// files went.
    pub fn finish(&mut self, interrupted: Option<Interrupted>) -> Result<()> {
        let run = serde_json::json!({
            "command": "fly",
            "files": self.written,
            "frames": self.frames_written,
            "frame_files": "frames/0000.png … in order",
            "previous_run": { "folder": "previous", "files_moved": self.previous },
            "interrupted": interrupted.map(|i| i.signal),
        });
        self.write("run.json", serde_json::to_string_pretty(&run)?.as_bytes())
    }
}
