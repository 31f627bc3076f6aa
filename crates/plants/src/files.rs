//! Reading untrusted input files: regular files only (a FIFO, a device or a directory is
//! refused before it is read), and never more than a limit, whatever the file's metadata says
//! (`/dev/zero` reports a length of 0 and never ends).

use std::io::Read;
use std::path::Path;

/// Opens a regular file, refusing anything else.
fn open_regular(path: &Path) -> std::io::Result<std::fs::File> {
    let not_regular = || std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file");
    // Checked before opening: opening a FIFO would block until a writer appears.
    if !std::fs::metadata(path)?.is_file() {
        return Err(not_regular());
    }
    let file = std::fs::File::open(path)?;
    // And again on what was opened, in case the path was swapped in between.
    if !file.metadata()?.is_file() {
        return Err(not_regular());
    }
    Ok(file)
}

/// Reads a regular file of at most `limit` bytes.
pub fn read_limited(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    use std::io::{Error, ErrorKind};
    let file = open_regular(path)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(Error::new(ErrorKind::FileTooLarge, format!("larger than the limit of {limit} bytes")));
    }
    Ok(bytes)
}

/// Opens a regular file for streaming reads that fail once more than `limit` bytes are read.
pub fn open_limited(path: &Path, limit: u64) -> std::io::Result<LimitedReader<std::fs::File>> {
    Ok(LimitedReader { inner: open_regular(path)?, left: limit })
}

/// A reader that fails with `FileTooLarge` past its limit (see [`open_limited`]).
pub struct LimitedReader<R> {
    inner: R,
    left: u64,
}

impl<R: Read> Read for LimitedReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.left == 0 {
            // One byte more tells a file that ends at the limit from one that goes on.
            let mut probe = [0u8; 1];
            return match self.inner.read(&mut probe)? {
                0 => Ok(0),
                _ => Err(std::io::Error::new(std::io::ErrorKind::FileTooLarge, "larger than the limit")),
            };
        }
        let n = buf.len().min(self.left.min(usize::MAX as u64) as usize);
        let got = self.inner.read(&mut buf[..n])?;
        self.left -= got as u64;
        Ok(got)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_fifos_and_directories_are_refused_and_reads_are_bounded() {
        for p in ["/dev/zero", "/dev/urandom", "/dev/null", "/tmp"] {
            if Path::new(p).exists() {
                let e = read_limited(Path::new(p), 1 << 20).unwrap_err();
                assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput, "{p}: {e}");
            }
        }
        let dir = std::env::temp_dir().join(format!("sylva-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("fifo");
        if std::process::Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()) {
            // Returns at once instead of waiting for a writer.
            let e = read_limited(&fifo, 1 << 20).unwrap_err();
            assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        }
        let big = dir.join("big");
        std::fs::write(&big, vec![7u8; 1000]).unwrap();
        assert_eq!(read_limited(&big, 1000).unwrap().len(), 1000);
        assert_eq!(read_limited(&big, 999).unwrap_err().kind(), std::io::ErrorKind::FileTooLarge);
        let mut out = Vec::new();
        assert_eq!(open_limited(&big, 1000).unwrap().read_to_end(&mut out).unwrap(), 1000);
        let e = open_limited(&big, 999).unwrap().read_to_end(&mut Vec::new()).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::FileTooLarge);
        assert!(open_limited(Path::new("/dev/zero"), 10).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
