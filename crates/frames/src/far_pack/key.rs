//! What a far-field cache is keyed by: the scene file's bytes, each file its streamed plants
//! come from (inventories, areas, the DEM they stand on) by content, and each species' point
//! set and form. A file's content hash is taken from the memo of the cache when its length
//! and modification time are the memo's, so a start reads a 10 GB source only when it changed.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use sylva_scene::LoadedScene;

use super::{NODE_POINTS, VERSION};

/// One input file as a cache last saw it.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Eq)]
pub struct FileMemo {
    /// The path (as the scene resolves it).
    pub path: String,
    /// Its length in bytes.
    pub len: u64,
    /// Its modification time, nanoseconds since the Unix epoch.
    pub mtime_ns: u128,
    /// BLAKE3 of its content, hex.
    pub blake3: String,
}

/// The files a streamed scene's plants come from: its streamed sources and the DEM.
fn inputs(scene_file: &Path, loaded: &LoadedScene) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = loaded.stream.as_ref().map(|s| s.inputs().to_vec()).unwrap_or_default();
    if let Some(dem) = &loaded.report.dem {
        let p = Path::new(&dem.file);
        files.push(if p.is_absolute() {
            p.to_path_buf()
        } else {
            scene_file.parent().unwrap_or(Path::new(".")).join(p)
        });
    }
    files
}

/// A file's memo: the old one when its length and time are unchanged, else hashed now.
fn memo_of(path: &Path, old: &[FileMemo]) -> Result<FileMemo> {
    let name = path.display().to_string();
    let meta = std::fs::metadata(path).with_context(|| name.clone())?;
    let mtime_ns =
        meta.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok()).map_or(0, |d| d.as_nanos());
    if let Some(m) = old.iter().find(|m| m.path == name && m.len == meta.len() && m.mtime_ns == mtime_ns) {
        return Ok(m.clone());
    }
    let blake3 = hash_file(path).with_context(|| format!("{name}: hashing it"))?;
    Ok(FileMemo { path: name, len: meta.len(), mtime_ns, blake3 })
}

/// A file's BLAKE3 (hex), read in pieces of 64 MiB hashed on every core: memory holds one
/// piece, not the file (a mapped 10 GB source would count in the resident set).
fn hash_file(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    const PIECE: usize = 64 << 20;
    let mut f = std::fs::File::open(path)?;
    let (mut h, mut buf) = (blake3::Hasher::new(), vec![0u8; PIECE]);
    loop {
        let mut n = 0;
        while n < PIECE {
            match f.read(&mut buf[n..])? {
                0 => break,
                k => n += k,
            }
        }
        h.update_rayon(&buf[..n]);
        if n < PIECE {
            return Ok(h.finalize().to_hex().to_string());
        }
    }
}

/// The key of a scene's far-field cache and the memo of its input files.
pub fn pack_key(scene_file: &Path, loaded: &LoadedScene, old: &[FileMemo]) -> Result<([u8; 32], Vec<FileMemo>)> {
    let mut h = blake3::Hasher::new();
    h.update(&VERSION.to_le_bytes());
    h.update(&(NODE_POINTS as u64).to_le_bytes());
    let text = std::fs::read(scene_file).with_context(|| scene_file.display().to_string())?;
    h.update(&(text.len() as u64).to_le_bytes());
    h.update(&text);
    let mut memo = Vec::new();
    for f in inputs(scene_file, loaded) {
        let m = memo_of(&f, old)?;
        h.update(m.blake3.as_bytes());
        memo.push(m);
    }
    // The species: what each plant's points are made of (sets, forms, spheres).
    for (info, sets) in loaded.scene.population.species.iter().zip(&loaded.scene.lod_sets) {
        h.update(format!("{info:?}").as_bytes());
        h.update(&sets.organ_point_size.to_le_bytes());
        for p in &sets.organ_points {
            for v in p.position.iter().chain(&p.normal) {
                h.update(&v.to_le_bytes());
            }
            h.update(&p.color);
        }
    }
    Ok((*h.finalize().as_bytes(), memo))
}
