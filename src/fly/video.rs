//! `fly --video`: frames piped raw to the system's `ffmpeg` as they are rendered (H.264,
//! yuv420p), into a temporary file renamed over the target when the video is complete.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use anyhow::{Context, Result, bail};
use image::RgbaImage;

/// What to install when `ffmpeg` is missing.
pub const FFMPEG_HELP: &str = "install ffmpeg (Debian/Ubuntu: apt-get install ffmpeg; macOS: brew install ffmpeg)";

/// Checks what a video needs before anything is rendered: even frame sizes (yuv420p), a
/// frame rate, a folder to write into, and `ffmpeg` on the PATH.
pub fn check(path: &Path, width: u32, height: u32, fps: u32) -> Result<()> {
    if !width.is_multiple_of(2) || !height.is_multiple_of(2) {
        bail!("--video: {width}×{height}: H.264 in yuv420p needs an even width and height");
    }
    if !(1..=240).contains(&fps) {
        bail!("--fps {fps}: must be in 1..=240");
    }
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        bail!("--video {}: the folder {} does not exist", path.display(), dir.display());
    }
    if path.is_dir() {
        bail!("--video {}: is a folder", path.display());
    }
    let found = Command::new("ffmpeg").arg("-version").stdout(Stdio::null()).stderr(Stdio::null()).status();
    match found {
        Ok(s) if s.success() => Ok(()),
        _ => bail!("--video: no ffmpeg on the PATH: {FFMPEG_HELP}"),
    }
}

/// A running encoder.
pub struct Video {
    child: Option<Child>,
    stdin: Option<ChildStdin>,
    tmp: PathBuf,
    path: PathBuf,
    size: (u32, u32),
    frames: u64,
}

impl Video {
    /// Starts `ffmpeg` for `width` × `height` frames at `fps`.
    pub fn start(path: &Path, width: u32, height: u32, fps: u32) -> Result<Self> {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "video".into());
        let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
        let mut child = Command::new("ffmpeg")
            .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgba"])
            .args(["-s", &format!("{width}x{height}"), "-r", &fps.to_string(), "-i", "-"])
            .args(["-c:v", "libx264", "-pix_fmt", "yuv420p", "-preset", "veryfast", "-crf", "20"])
            .args(["-movflags", "+faststart", "-f", "mp4"])
            .arg(&tmp)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .with_context(|| format!("--video: starting ffmpeg: {FFMPEG_HELP}"))?;
        let stdin = child.stdin.take();
        Ok(Self { child: Some(child), stdin, tmp, path: path.to_path_buf(), size: (width, height), frames: 0 })
    }

    /// Encodes one frame.
    pub fn push(&mut self, img: &RgbaImage) -> Result<()> {
        if img.dimensions() != self.size {
            bail!("video frame {}×{} where {}×{} was started", img.width(), img.height(), self.size.0, self.size.1);
        }
        let Some(stdin) = self.stdin.as_mut() else { bail!("the video was finished") };
        if let Err(e) = stdin.write_all(img.as_raw()) {
            return Err(self.failure(&format!("writing frame {}: {e}", self.frames)));
        }
        self.frames += 1;
        Ok(())
    }

    /// Frames encoded so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    fn failure(&mut self, what: &str) -> anyhow::Error {
        self.stdin = None;
        let out = self.child.take().map(Child::wait_with_output);
        let _ = std::fs::remove_file(&self.tmp);
        let detail = match out {
            Some(Ok(o)) => String::from_utf8_lossy(&o.stderr).trim().to_string(),
            _ => String::new(),
        };
        anyhow::anyhow!(
            "{}: ffmpeg failed {what}: {}",
            self.path.display(),
            detail.lines().last().unwrap_or("no message")
        )
    }

    /// Closes the stream, waits for ffmpeg and puts the video in place.
    pub fn finish(mut self) -> Result<PathBuf> {
        self.stdin = None;
        let child = self.child.take().context("the video was finished")?;
        let out = child.wait_with_output().context("waiting for ffmpeg")?;
        if !out.status.success() {
            let _ = std::fs::remove_file(&self.tmp);
            let msg = String::from_utf8_lossy(&out.stderr);
            bail!("{}: ffmpeg failed: {}", self.path.display(), msg.trim().lines().last().unwrap_or("no message"));
        }
        std::fs::rename(&self.tmp, &self.path).with_context(|| self.path.display().to_string())?;
        Ok(self.path.clone())
    }
}

impl Drop for Video {
    fn drop(&mut self) {
        // Abandoned (an error elsewhere): no half-written video is left behind.
        if let Some(mut child) = self.child.take() {
            self.stdin = None;
            let _ = child.kill();
            let _ = child.wait();
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
