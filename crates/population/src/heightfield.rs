//! A regular grid of ground heights (a DEM), sampled bilinearly.

use glam::{Vec2, Vec3};

use crate::error::PopulationError;

/// Most samples a heightfield may hold (16,384² — 1 GiB of heights).
pub const MAX_SAMPLES: u64 = 1 << 28;

/// Heights on a regular grid: `cols` samples west to east, `rows` north to south, `spacing`
/// metres apart. Local coordinates put the grid's centre at the origin, x east and z south
/// (row 0 is the northern edge), so that world z = −northing as in the renderer's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Heightfield {
    cols: u32,
    rows: u32,
    spacing: Vec2,
    heights: Vec<f32>,
    range: (f32, f32),
}

impl Heightfield {
    /// A heightfield from row-major samples (row 0 north). Every height must be finite.
    pub fn new(cols: u32, rows: u32, spacing: Vec2, heights: Vec<f32>) -> Result<Self, PopulationError> {
        let bad = |m: String| Err(PopulationError::Invalid(m));
        if cols < 2 || rows < 2 {
            return bad(format!("heightfield {cols}×{rows}: at least 2×2 samples are needed"));
        }
        if cols as u64 * rows as u64 > MAX_SAMPLES {
            return bad(format!("heightfield {cols}×{rows}: more than {MAX_SAMPLES} samples"));
        }
        if heights.len() as u64 != cols as u64 * rows as u64 {
            return bad(format!("heightfield {cols}×{rows}: {} heights given", heights.len()));
        }
        if !(spacing.is_finite() && spacing.min_element() > 0.0) {
            return bad(format!("heightfield spacing {spacing}: must be positive"));
        }
        let mut range = (f32::INFINITY, f32::NEG_INFINITY);
        for &h in &heights {
            if !h.is_finite() {
                return bad("heightfield: a height is not finite".into());
            }
            range = (range.0.min(h), range.1.max(h));
        }
        Ok(Self { cols, rows, spacing, heights, range })
    }

    /// Samples west to east.
    pub fn cols(&self) -> u32 {
        self.cols
    }

    /// Samples north to south.
    pub fn rows(&self) -> u32 {
        self.rows
    }

    /// Metres between samples (x east, z south).
    pub fn spacing(&self) -> Vec2 {
        self.spacing
    }

    /// Lowest and highest sample.
    pub fn range(&self) -> (f32, f32) {
        self.range
    }

    /// Extent from the first to the last sample, metres (x, z).
    pub fn extent(&self) -> Vec2 {
        Vec2::new((self.cols - 1) as f32, (self.rows - 1) as f32) * self.spacing
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.heights.len() * 4
    }

    /// The sample at column `i`, row `j`, clamped to the grid.
    #[inline]
    pub fn sample(&self, i: i64, j: i64) -> f32 {
        let i = i.clamp(0, self.cols as i64 - 1) as usize;
        let j = j.clamp(0, self.rows as i64 - 1) as usize;
        self.heights[j * self.cols as usize + i]
    }

    /// Local (x, z) of sample (i, j).
    pub fn sample_position(&self, i: i64, j: i64) -> Vec2 {
        Vec2::new(i as f32, j as f32) * self.spacing - self.extent() * 0.5
    }

    /// Grid coordinates (fractional column, row) of local (x, z), in f64.
    fn grid(&self, x: f32, z: f32) -> (f64, f64) {
        let e = self.extent();
        let u = (x as f64 + e.x as f64 * 0.5) / self.spacing.x as f64;
        let v = (z as f64 + e.y as f64 * 0.5) / self.spacing.y as f64;
        (u.clamp(0.0, (self.cols - 1) as f64), v.clamp(0.0, (self.rows - 1) as f64))
    }

    /// Bilinear height at local (x, z); clamped to the edge outside the grid.
    pub fn height(&self, x: f32, z: f32) -> f32 {
        let (u, v) = self.grid(x, z);
        let (i, j) = (u.floor().min((self.cols - 2) as f64), v.floor().min((self.rows - 2) as f64));
        let (fu, fv) = (u - i, v - j);
        let (i, j) = (i as i64, j as i64);
        let h = |di, dj| self.sample(i + di, j + dj) as f64;
        let top = h(0, 0) * (1.0 - fu) + h(1, 0) * fu;
        let bottom = h(0, 1) * (1.0 - fu) + h(1, 1) * fu;
        (top * (1.0 - fv) + bottom * fv) as f32
    }

    /// Unit normal at local (x, z): central differences of the bilinear surface one sample
    /// apart.
    pub fn normal(&self, x: f32, z: f32) -> Vec3 {
        let (ex, ez) = (self.spacing.x, self.spacing.y);
        let dx = (self.height(x + ex, z) - self.height(x - ex, z)) / (2.0 * ex);
        let dz = (self.height(x, z + ez) - self.height(x, z - ez)) / (2.0 * ez);
        Vec3::new(-dx, 1.0, -dz).normalize()
    }

    /// Unit normal at sample (i, j) from its neighbours `step` samples away.
    pub fn sample_normal(&self, i: i64, j: i64, step: i64) -> Vec3 {
        let dx = (self.sample(i + step, j) - self.sample(i - step, j))
            / (((i + step).min(self.cols as i64 - 1) - (i - step).max(0)).max(1) as f32 * self.spacing.x);
        let dz = (self.sample(i, j + step) - self.sample(i, j - step))
            / (((j + step).min(self.rows as i64 - 1) - (j - step).max(0)).max(1) as f32 * self.spacing.y);
        Vec3::new(-dx, 1.0, -dz).normalize()
    }

    /// Lowest and highest sample of columns `i0..=i1`, rows `j0..=j1` (clamped to the grid).
    pub fn range_of(&self, (i0, i1): (u32, u32), (j0, j1): (u32, u32)) -> (f32, f32) {
        let (i1, j1) = (i1.min(self.cols - 1), j1.min(self.rows - 1));
        let mut r = (f32::INFINITY, f32::NEG_INFINITY);
        for j in j0.min(j1)..=j1 {
            let row = &self.heights[(j * self.cols) as usize..][..self.cols as usize];
            for &h in &row[i0.min(i1) as usize..=i1 as usize] {
                r = (r.0.min(h), r.1.max(h));
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane() -> Heightfield {
        // h = 100 + 0.5 x − 0.25 z on a 5 × 4 grid, 2 m × 3 m apart.
        let sp = Vec2::new(2.0, 3.0);
        let (cols, rows) = (5, 4);
        let mut h = Vec::new();
        for j in 0..rows {
            for i in 0..cols {
                let p = Vec2::new(i as f32, j as f32) * sp - Vec2::new(4.0, 4.5);
                h.push(100.0 + 0.5 * p.x - 0.25 * p.y);
            }
        }
        Heightfield::new(cols, rows, sp, h).unwrap()
    }

    #[test]
    fn bilinear_reproduces_a_plane_and_its_normal() {
        let hf = plane();
        assert_eq!(hf.extent(), Vec2::new(8.0, 9.0));
        for (x, z) in [(0.0, 0.0), (-4.0, -4.5), (3.9, 4.4), (1.3, -2.7)] {
            assert!((hf.height(x, z) - (100.0 + 0.5 * x - 0.25 * z)).abs() < 1e-4, "{x},{z}");
        }
        let n = hf.normal(0.5, 0.5);
        assert!((n - Vec3::new(-0.5, 1.0, 0.25).normalize()).length() < 1e-5, "{n}");
        assert_eq!(hf.range(), (100.0 - 2.0 - 1.125, 100.0 + 2.0 + 1.125));
    }

    #[test]
    fn rejects_bad_grids() {
        assert!(Heightfield::new(1, 5, Vec2::ONE, vec![0.0; 5]).is_err());
        assert!(Heightfield::new(2, 2, Vec2::ONE, vec![0.0; 3]).is_err());
        assert!(Heightfield::new(2, 2, Vec2::new(0.0, 1.0), vec![0.0; 4]).is_err());
        assert!(Heightfield::new(2, 2, Vec2::ONE, vec![0.0, f32::NAN, 0.0, 0.0]).is_err());
        assert!(Heightfield::new(1 << 15, 1 << 15, Vec2::ONE, Vec::new()).is_err());
    }
}
