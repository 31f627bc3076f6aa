//! The atmosphere's CPU tables kept on disk between processes. Iterating the scattering
//! orders of an air takes seconds (3 s on 2 cores, optimised) and every process that draws
//! a sky needs them, so a program may name a folder ([`set_cache_dir`]; the `sylva` CLI
//! does) where the tables of each air are kept, one file per air.
//!
//! A file is trusted only as far as it proves itself: its length must be the one the
//! renderer's grid gives (nothing is allocated from what the file says), its header must
//! name the same air, grid and source (a hash of the atmosphere's own code, so that any
//! change to how the tables are made leaves the old files unread), its checksum must match
//! and every value must be finite. Anything else is a miss: the tables are made again and
//! the file rewritten (written beside and renamed, so a reader never sees half of one).

use std::path::{Path, PathBuf};
use std::sync::RwLock;

use glam::DVec3;

use super::Coefficients;
use super::multiple::{Grid, Multiple};
use super::reference::{Table, Tables};
use super::size::TRANSMITTANCE;

const MAGIC: &[u8; 8] = b"SYLVAATM";

/// The code that makes the tables: a file made by other code is not read.
const SOURCES: [&str; 4] =
    [include_str!("mod.rs"), include_str!("multiple.rs"), include_str!("orders.rs"), include_str!("reference.rs")];

static DIR: RwLock<Option<PathBuf>> = RwLock::new(None);

/// Keeps the tables of each air under `dir` (made when first written); `None` keeps them
/// in memory only, for the process (the default).
pub fn set_cache_dir(dir: Option<PathBuf>) {
    *DIR.write().unwrap_or_else(|e| e.into_inner()) = dir;
}

/// The folder set by [`set_cache_dir`].
pub fn cache_dir() -> Option<PathBuf> {
    DIR.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// FNV-1a, 64 bits: stable across builds and platforms (the std hasher is not).
fn fnv(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

const FNV_START: u64 = 0xcbf2_9ce4_8422_2325;

fn source_key() -> u64 {
    SOURCES.iter().fold(FNV_START, |h, s| fnv(s.as_bytes(), h))
}

fn coefficient_values(c: &Coefficients) -> [f64; 14] {
    let v = |d: DVec3| [d.x, d.y, d.z];
    let [a, b, e, o] = [v(c.rayleigh), v(c.mie_scattering), v(c.mie_extinction), v(c.ozone)];
    [a[0], a[1], a[2], b[0], b[1], b[2], e[0], e[1], e[2], o[0], o[1], o[2], c.mie_g, c.ground_albedo]
}

/// The header every file of air `c` on `grid` starts with.
fn header(c: &Coefficients, grid: &Grid) -> Vec<u8> {
    let mut h = MAGIC.to_vec();
    h.extend(source_key().to_le_bytes());
    for x in coefficient_values(c) {
        h.extend(x.to_le_bytes());
    }
    for d in grid.dims {
        h.extend((d as u64).to_le_bytes());
    }
    h.extend((grid.orders as u64).to_le_bytes());
    h.extend(u64::from(grid.steps).to_le_bytes());
    h.extend(u64::from(TRANSMITTANCE[0]).to_le_bytes());
    h.extend(u64::from(TRANSMITTANCE[1]).to_le_bytes());
    h
}

/// Texels of each part: transmittance, Rayleigh, Mie, the ground's sky.
fn part_lengths(grid: &Grid) -> [usize; 4] {
    let t = (TRANSMITTANCE[0] * TRANSMITTANCE[1]) as usize;
    [t, grid.count(), grid.count(), grid.dims[1]]
}

fn file_length(c: &Coefficients, grid: &Grid) -> usize {
    header(c, grid).len() + part_lengths(grid).iter().sum::<usize>() * 24 + 8
}

/// The file of air `c` on `grid` under `dir`.
pub fn file_of(dir: &Path, c: &Coefficients, grid: &Grid) -> PathBuf {
    let key = fnv(&header(c, grid), FNV_START);
    dir.join(format!("atmosphere-{key:016x}.bin"))
}

/// The tables of `t` as the file's bytes.
fn encode(t: &Tables, grid: &Grid) -> Option<Vec<u8>> {
    let m = t.multiple.as_ref().filter(|m| m.grid == *grid)?;
    let mut out = header(&t.coefficients, grid);
    out.reserve(file_length(&t.coefficients, grid) - out.len());
    for part in [&t.transmittance.texels, &m.rayleigh, &m.mie, &m.ground_sky] {
        for v in part.iter() {
            for x in [v.x, v.y, v.z] {
                out.extend(x.to_le_bytes());
            }
        }
    }
    let sum = fnv(&out, FNV_START);
    out.extend(sum.to_le_bytes());
    Some(out)
}

/// The tables in `bytes` if they are whole and of air `c` on `grid`.
fn decode(bytes: &[u8], c: &Coefficients, grid: &Grid) -> Option<Tables> {
    let head = header(c, grid);
    if bytes.len() != file_length(c, grid) || !bytes.starts_with(&head) {
        return None;
    }
    let (body, sum) = bytes.split_at(bytes.len() - 8);
    if fnv(body, FNV_START).to_le_bytes() != sum {
        return None;
    }
    let mut values = body[head.len()..].chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap_or([0; 8])));
    let mut part = |n: usize| -> Option<Vec<DVec3>> {
        (0..n)
            .map(|_| {
                let v = DVec3::new(values.next()?, values.next()?, values.next()?);
                v.is_finite().then_some(v)
            })
            .collect()
    };
    let [nt, nr, nm, ng] = part_lengths(grid);
    let transmittance = Table { dims: [TRANSMITTANCE[0], TRANSMITTANCE[1], 1], texels: part(nt)? };
    let multiple = Multiple { grid: *grid, rayleigh: part(nr)?, mie: part(nm)?, ground_sky: part(ng)? };
    Some(Tables { coefficients: *c, transmittance, multiple: Some(multiple) })
}

/// The tables of air `c` on `grid` kept under `dir`, if a whole file of them is there.
pub fn load(dir: &Path, c: &Coefficients, grid: &Grid) -> Option<Tables> {
    let path = file_of(dir, c, grid);
    // Only a file of the one length these tables take is read.
    let len = std::fs::metadata(&path).ok()?.len();
    if len != file_length(c, grid) as u64 {
        return None;
    }
    decode(&std::fs::read(&path).ok()?, c, grid)
}

/// Keeps `t` under `dir`: written beside its name and renamed onto it, so that a process
/// reading it at the same time sees the old file, the new one or none.
pub fn store(dir: &Path, t: &Tables, grid: &Grid) -> std::io::Result<()> {
    let Some(bytes) = encode(t, grid) else { return Ok(()) };
    std::fs::create_dir_all(dir)?;
    let path = file_of(dir, &t.coefficients, grid);
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, &bytes)?;
    std::fs::rename(&tmp, &path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// The tables of air `c`: from the folder set by [`set_cache_dir`] if they are kept there,
/// else made (and kept there).
pub fn load_or_make(c: Coefficients) -> Tables {
    let grid = Grid::TABLE;
    let Some(dir) = cache_dir() else { return Tables::new(c) };
    if let Some(t) = load(&dir, &c, &grid) {
        return t;
    }
    let t = Tables::new(c);
    if let Err(e) = store(&dir, &t, &grid) {
        tracing::warn!("the atmosphere's tables could not be kept in {}: {e}", dir.display());
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atmosphere::Atmosphere;

    /// A small grid: the cache's logic does not depend on the table's size.
    const SMALL: Grid = Grid { dims: [3, 4, 4, 3], orders: 2, steps: 4 };

    fn tables() -> Tables {
        Tables::transmittance_only(Atmosphere::default().coefficients()).with_multiple_on(SMALL)
    }

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sylva-atm-cache-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn kept_tables_come_back_bit_for_bit() {
        let (d, t) = (dir("round"), tables());
        store(&d, &t, &SMALL).unwrap();
        let back = load(&d, &t.coefficients, &SMALL).expect("the kept tables");
        assert_eq!(back.transmittance.texels, t.transmittance.texels);
        let (a, b) = (back.multiple.unwrap(), t.multiple.unwrap());
        assert_eq!((a.rayleigh, a.mie, a.ground_sky), (b.rayleigh, b.mie, b.ground_sky));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn another_air_or_grid_is_a_miss() {
        let (d, t) = (dir("other"), tables());
        store(&d, &t, &SMALL).unwrap();
        let hazy = Atmosphere::from_visibility_km(10.0, 0.2).coefficients();
        assert!(load(&d, &hazy, &SMALL).is_none());
        let finer = Grid { steps: 5, ..SMALL };
        assert!(load(&d, &t.coefficients, &finer).is_none());
        // A file of another air renamed onto this one's name: its header is not this air's.
        std::fs::copy(file_of(&d, &t.coefficients, &SMALL), file_of(&d, &hazy, &SMALL)).unwrap();
        assert!(load(&d, &hazy, &SMALL).is_none());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_damaged_file_is_a_miss() {
        let (d, t) = (dir("damaged"), tables());
        store(&d, &t, &SMALL).unwrap();
        let path = file_of(&d, &t.coefficients, &SMALL);
        let good = std::fs::read(&path).unwrap();
        // One bit flipped in the values: the checksum fails.
        let mut flipped = good.clone();
        let k = flipped.len() / 2;
        flipped[k] ^= 1;
        std::fs::write(&path, &flipped).unwrap();
        assert!(load(&d, &t.coefficients, &SMALL).is_none());
        // Cut short, or grown: not read at all.
        std::fs::write(&path, &good[..good.len() - 1]).unwrap();
        assert!(load(&d, &t.coefficients, &SMALL).is_none());
        std::fs::write(&path, [good.as_slice(), &[0]].concat()).unwrap();
        assert!(load(&d, &t.coefficients, &SMALL).is_none());
        // A NaN with a checksum made to match: still refused.
        let mut nan = good.clone();
        let at = header(&t.coefficients, &SMALL).len();
        nan[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
        let body = nan.len() - 8;
        let sum = fnv(&nan[..body], FNV_START);
        nan[body..].copy_from_slice(&sum.to_le_bytes());
        std::fs::write(&path, &nan).unwrap();
        assert!(load(&d, &t.coefficients, &SMALL).is_none());
        // The good file again: read.
        std::fs::write(&path, &good).unwrap();
        assert!(load(&d, &t.coefficients, &SMALL).is_some());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn the_key_covers_the_code_that_makes_the_tables() {
        assert_ne!(source_key(), FNV_START);
        // Each source file is in: a change to any one of them changes the key.
        let without_last = SOURCES[..3].iter().fold(FNV_START, |h, s| fnv(s.as_bytes(), h));
        assert_ne!(without_last, source_key());
    }
}
