//! A tileable blue-noise pattern: Poisson-disk points of unit spacing in a square that wraps
//! around (distances measured on the torus), so copies laid edge to edge keep the spacing
//! across every seam. Stands are filled from it scaled to their spacing and anchored at the
//! scene CRS's origin: any rectangle's points can be made alone, in any order, and are the
//! same points the whole stand has there (what streaming by cells needs).

use std::sync::OnceLock;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// Side of the pattern's square in units of the spacing. Large enough that the repeat
/// (about 86 m at 500 trees/ha) never lines up in a view: each copy keeps other plants by
/// its own hash and draws its own species, sizes and turns.
pub const TILE: f64 = 32.0;

/// Seed of the one pattern every scene shares (changing it moves every area plant).
const PATTERN_SEED: u64 = 0x5EED_B10E_0015_E000;

/// Candidates tried around each active point (Bridson's k).
const CANDIDATES: u32 = 30;

/// The pattern: points in [0, TILE)², pairwise at least 1 apart on the torus.
pub fn pattern() -> &'static [(f64, f64)] {
    static PATTERN: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    PATTERN.get_or_init(|| make_pattern(TILE, PATTERN_SEED))
}

/// Points per unit area of [`pattern`] (about 0.7: a maximal Poisson-disk packing).
pub fn pattern_density() -> f64 {
    pattern().len() as f64 / (TILE * TILE)
}

/// Distance on the torus of side `t`, per axis.
fn wrap(d: f64, t: f64) -> f64 {
    let d = d.abs() % t;
    d.min(t - d)
}

/// Bridson's sampling on a torus of side `t` (an integer multiple of nothing in
/// particular: the grid is sized to divide `t` exactly so it wraps as the points do).
fn make_pattern(t: f64, seed: u64) -> Vec<(f64, f64)> {
    let n = (t * std::f64::consts::SQRT_2).ceil() as usize;
    let cell = t / n as f64;
    let mut grid = vec![u32::MAX; n * n];
    let mut pts: Vec<(f64, f64)> = Vec::new();
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let at = |p: (f64, f64)| (((p.0 / cell) as usize).min(n - 1), ((p.1 / cell) as usize).min(n - 1));
    let far_enough = |pts: &[(f64, f64)], grid: &[u32], p: (f64, f64)| {
        let (i, j) = at(p);
        for dj in -2i64..=2 {
            for di in -2i64..=2 {
                let ii = (i as i64 + di).rem_euclid(n as i64) as usize;
                let jj = (j as i64 + dj).rem_euclid(n as i64) as usize;
                let k = grid[jj * n + ii];
                if k != u32::MAX {
                    let q = pts[k as usize];
                    if wrap(q.0 - p.0, t).powi(2) + wrap(q.1 - p.1, t).powi(2) < 1.0 {
                        return false;
                    }
                }
            }
        }
        true
    };
    let first = (rng.random_range(0.0..t), rng.random_range(0.0..t));
    let (i, j) = at(first);
    grid[j * n + i] = 0;
    pts.push(first);
    let mut active = vec![0usize];
    while let Some(&a) = active.last() {
        let base = pts[a];
        let mut placed = false;
        for _ in 0..CANDIDATES {
            let ang = rng.random_range(0.0..std::f64::consts::TAU);
            let d = (1.0 + rng.random::<f64>() * 3.0).sqrt();
            let p = ((base.0 + d * ang.cos()).rem_euclid(t), (base.1 + d * ang.sin()).rem_euclid(t));
            // rem_euclid can round up to t itself.
            let p = (if p.0 >= t { 0.0 } else { p.0 }, if p.1 >= t { 0.0 } else { p.1 });
            if far_enough(&pts, &grid, p) {
                let (i, j) = at(p);
                grid[j * n + i] = pts.len() as u32;
                active.push(pts.len());
                pts.push(p);
                placed = true;
                break;
            }
        }
        if !placed {
            active.pop();
        }
    }
    pts
}

/// SplitMix64's finaliser: a well-mixed 64-bit hash step.
pub fn mix(mut h: u64) -> u64 {
    h ^= h >> 30;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^ (h >> 31)
}

/// The key of one pattern point in one copy of the pattern under one seed: what decides
/// whether the point is kept and what grows there.
pub fn point_key(seed: u64, tile: (i64, i64), k: usize) -> u64 {
    let h = mix(seed ^ 0x9E37_79B9_7F4A_7C15);
    let h = mix(h ^ (tile.0 as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93));
    let h = mix(h ^ (tile.1 as u64).wrapping_mul(0xA076_1D64_78BD_642F));
    mix(h ^ k as u64)
}

/// A key as a number in [0, 1).
pub fn unit(key: u64) -> f64 {
    (key >> 11) as f64 / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pattern_keeps_its_spacing_across_its_own_seams() {
        let p = pattern();
        assert!((0.6..0.8).contains(&pattern_density()), "density {}", pattern_density());
        for (a, &pa) in p.iter().enumerate() {
            assert!((0.0..TILE).contains(&pa.0) && (0.0..TILE).contains(&pa.1), "{pa:?}");
            for &pb in &p[a + 1..] {
                let d = (wrap(pa.0 - pb.0, TILE).powi(2) + wrap(pa.1 - pb.1, TILE).powi(2)).sqrt();
                assert!(d >= 1.0 - 1e-9, "{pa:?} and {pb:?} {d} apart on the torus");
            }
        }
        // Maximal: no disc of radius 2 is empty (Bridson leaves none), checked on a lattice.
        for i in 0..64 {
            for j in 0..64 {
                let q = (i as f64 * TILE / 64.0, j as f64 * TILE / 64.0);
                let nearest = p
                    .iter()
                    .map(|&a| (wrap(a.0 - q.0, TILE).powi(2) + wrap(a.1 - q.1, TILE).powi(2)).sqrt())
                    .fold(f64::INFINITY, f64::min);
                assert!(nearest < 2.0, "a gap of radius {nearest} at {q:?}");
            }
        }
    }

    #[test]
    fn keys_differ_by_seed_tile_and_point() {
        let a = point_key(1, (0, 0), 0);
        assert_ne!(a, point_key(2, (0, 0), 0));
        assert_ne!(a, point_key(1, (1, 0), 0));
        assert_ne!(a, point_key(1, (0, 1), 0));
        assert_ne!(a, point_key(1, (0, 0), 1));
        assert_eq!(a, point_key(1, (0, 0), 0));
        let mean: f64 = (0..10_000).map(|k| unit(point_key(7, (3, -4), k))).sum::<f64>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
    }
}
