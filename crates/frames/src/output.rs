//! Output files. Every file the CLI writes goes through [`write_bytes`]:
//! - `-` is standard output;
//! - a symlink is followed and its target written;
//! - a character device or FIFO (`/dev/null`, `/dev/stdout`, a pipe) is written straight
//!   through, never replaced;
//! - a regular file, or a path that does not exist yet, is replaced atomically: the bytes go
//!   to a temporary file beside it, which is synced and renamed over it, so an interrupted or
//!   failed write (a full disk) leaves the old content and no temporary file;
//! - anything else (a directory, a socket) is an error naming the path.
//!
//! Lines for the terminal go through [`stdout_line`] (the `outln!` macro): a closed pipe
//! ends the command quietly, a full device is an error, never a panic.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// Standard output went away (the reader of a pipe closed it, as `| head` does): the
/// command stops quietly with exit code 141, the shell's code for a SIGPIPE death.
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("standard output was closed")]
pub struct StdoutClosed;

/// `s` with its control characters (ESC, BEL, NUL, newlines, …) written as escapes
/// (`\u{1b}`), so that a name from a file cannot drive the terminal or split a line.
pub fn escape_controls(s: &str) -> String {
    if !s.chars().any(char::is_control) {
        return s.to_string();
    }
    s.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}

/// Writes one line to standard output, the only way the commands print: a closed pipe is
/// [`StdoutClosed`]; any other failure (a full device) is an error naming standard output.
pub fn stdout_line(args: std::fmt::Arguments) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_fmt(args).and_then(|_| out.write_all(b"\n")).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(StdoutClosed.into()),
        Err(e) => Err(anyhow::anyhow!("standard output: {e}")),
    }
}

/// Encodes a PNG in memory and writes it with [`write_bytes`].
pub fn write_png(img: &image::RgbaImage, path: &Path) -> Result<()> {
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .with_context(|| format!("{}: encoding the PNG", path.display()))?;
    write_bytes(&bytes, path)
}

/// Writes bytes to `path` by the rules of this module.
pub fn write_bytes(bytes: &[u8], path: &Path) -> Result<()> {
    let name = path.display().to_string();
    if path.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        return out.write_all(bytes).and_then(|_| out.flush()).with_context(|| "standard output".to_string());
    }
    // The metadata of what the path leads to (symlinks followed).
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => replace(bytes, &std::fs::canonicalize(path).with_context(|| name.clone())?),
        Ok(m) if is_stream(&m) => {
            // Opened by its own name: `/dev/stdout` leads to a pipe that has no path.
            let mut f = std::fs::OpenOptions::new().write(true).open(path).with_context(|| name.clone())?;
            f.write_all(bytes).and_then(|_| f.flush()).with_context(|| name.clone())
        }
        Ok(m) if m.is_dir() => bail!("{name}: is a directory"),
        Ok(_) => bail!("{name}: not a regular file, device or FIFO; not replaced"),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // A new file, or the missing target of a dangling symlink.
            let target = resolve(path).with_context(|| name.clone())?;
            if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
            }
            replace(bytes, &target)
        }
        Err(e) => Err(e).with_context(|| name.clone()),
    }
}

/// The path a chain of symlinks leads to (the path itself when it is not a symlink).
fn resolve(path: &Path) -> std::io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&p)?;
                p = match p.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

#[cfg(unix)]
fn is_stream(m: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::FileTypeExt;
    let t = m.file_type();
    t.is_char_device() || t.is_fifo()
}

#[cfg(not(unix))]
fn is_stream(_: &std::fs::Metadata) -> bool {
    false
}

/// Writes a temporary file beside `target`, syncs it and renames it over `target`; the
/// temporary file is removed on every error.
/// The error of replacing `target`: a refused permission names the folder, which is what
/// refused (the temporary file and the rename need write access to it, even where the file
/// itself is writable).
fn write_error(target: &Path, e: std::io::Error) -> anyhow::Error {
    let name = target.display().to_string();
    if e.kind() == std::io::ErrorKind::PermissionDenied {
        let folder = target.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        return anyhow::anyhow!(
            "{name}: the folder {} is not writable (files are replaced through a temporary file beside them): {e}",
            folder.display()
        );
    }
    anyhow::Error::new(e).context(name)
}

fn replace(bytes: &[u8], target: &Path) -> Result<()> {
    let name = target.display().to_string();
    let file_name = target.file_name().with_context(|| format!("{name}: no file name"))?;
    let tmp = target.with_file_name(format!(".{}.{}.tmp", file_name.to_string_lossy(), std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, target)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        // The file itself may be writable: what refused is its folder, where the temporary
        // file and the rename need write access.
        return Err(write_error(target, e));
    }
    Ok(())
}

/// A large regular file written in pieces and then put in place as [`write_bytes`] puts a
/// regular file: into a temporary file beside the target, synced and renamed over it by
/// [`ReplacingFile::commit`]; dropped without a commit (an error, a signal's unwinding) the
/// temporary file is removed and the target left as it was.
pub struct ReplacingFile {
    file: Option<std::fs::File>,
    tmp: PathBuf,
    target: PathBuf,
}

impl ReplacingFile {
    /// Starts replacing `path` (a regular file or a new one; its folder is made).
    pub fn create(path: &Path) -> Result<ReplacingFile> {
        let name = path.display().to_string();
        let target = match std::fs::metadata(path) {
            Ok(m) if m.is_file() => std::fs::canonicalize(path).with_context(|| name.clone())?,
            Ok(_) => bail!("{name}: not a regular file; not replaced"),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => resolve(path).with_context(|| name.clone())?,
            Err(e) => return Err(e).with_context(|| name.clone()),
        };
        if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
        }
        let file_name = target.file_name().with_context(|| format!("{name}: no file name"))?;
        let prefix = format!(".{}.", file_name.to_string_lossy());
        remove_orphans(&target, &prefix);
        let tmp = target.with_file_name(format!("{prefix}{}.tmp", std::process::id()));
        let file = std::fs::File::create(&tmp).map_err(|e| write_error(&target, e))?;
        Ok(ReplacingFile { file: Some(file), tmp, target })
    }

    /// The temporary file, to write and seek in.
    pub fn file(&mut self) -> &mut std::fs::File {
        self.file.as_mut().expect("a replacing file is open until committed")
    }

    /// Syncs the temporary file and renames it over the target.
    pub fn commit(mut self) -> Result<()> {
        let file = self.file.take().expect("a replacing file is open until committed");
        let result = file.sync_all().and_then(|()| std::fs::rename(&self.tmp, &self.target));
        if result.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        result.map_err(|e| write_error(&self.target, e))
    }
}

/// Removes the temporary files a killed process left beside `target` (`PREFIX<pid>.tmp` of a
/// process no longer running): a large file written in pieces is not lost to a kill, but
/// its half must not stay.
fn remove_orphans(target: &Path, prefix: &str) {
    let Some(dir) = target.parent() else { return };
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let pid = name.strip_prefix(prefix).and_then(|r| r.strip_suffix(".tmp")).and_then(|p| p.parse::<u32>().ok());
        if let Some(pid) = pid
            && pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

impl Write for ReplacingFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file().write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file().flush()
    }
}

impl Drop for ReplacingFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file written in pieces appears whole on commit, not at all when dropped, and the
    /// half-written file of a process that was killed is removed by the next writer.
    #[test]
    fn a_replacing_file_appears_whole_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("sylva-replacing-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("cache.bin");
        std::fs::write(&target, b"old").unwrap();
        let orphan = dir.join(".cache.bin.4294967.tmp");
        std::fs::write(&orphan, b"half").unwrap();
        let mut f = ReplacingFile::create(&target).unwrap();
        assert!(!orphan.exists(), "a dead process's temporary file stays");
        f.write_all(b"new ").unwrap();
        drop(f);
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        let mut f = ReplacingFile::create(&target).unwrap();
        f.write_all(b"new").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "a temporary file is left");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A refused write names the folder (as root the case cannot be made on disk).
    #[test]
    fn a_refused_write_names_the_folder() {
        let e = write_error(Path::new("/srv/ro/report.json"), std::io::ErrorKind::PermissionDenied.into());
        let msg = format!("{e:#}");
        assert!(msg.contains("/srv/ro/report.json: the folder /srv/ro is not writable"), "{msg}");
        let e = write_error(Path::new("out.json"), std::io::ErrorKind::StorageFull.into());
        assert!(format!("{e:#}").starts_with("out.json: "), "{e:#}");
        assert_eq!(escape_controls("a\u{1b}[31mb\u{7}"), "a\\u{1b}[31mb\\u{7}");
        assert_eq!(escape_controls("plain"), "plain");
    }
}
