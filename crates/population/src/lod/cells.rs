//! The LOD's square terrain cells: which plants stand in each, and each cell's bounding
//! sphere (for culling and the far cells' merged point sets).

use glam::{Vec2, Vec3, Vec4};

use crate::cull::PlantIndex;

/// Square terrain cells with their plants.
pub struct Cells {
    size: f32,
    origin: Vec2,
    nx: u32,
    nz: u32,
    /// Cell → slots of its plants.
    members: Vec<Vec<u32>>,
    /// Cell → bounding sphere of its plants.
    spheres: Vec<Vec4>,
    /// Cell → box (lowest, highest corner) of its plants' spheres.
    boxes: Vec<(Vec3, Vec3)>,
    /// Cell → Σ r² of its plants (for projected area).
    pub(super) sum_r2: Vec<f32>,
    /// Slot → cell.
    pub(super) slot_cell: Vec<u32>,
}

impl Cells {
    /// Splits the bounds of the indexed plants into cells of `size` metres.
    pub fn build(index: &PlantIndex, slots: u32, size: f32) -> Self {
        let size = size.max(1.0);
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for s in 0..slots {
            let c = index.sphere(s);
            if c.w.is_finite() {
                lo = lo.min(Vec2::new(c.x, c.z));
                hi = hi.max(Vec2::new(c.x, c.z));
            }
        }
        if lo.x > hi.x {
            lo = Vec2::ZERO;
            hi = Vec2::ZERO;
        }
        let mut cells = Cells::over(lo, hi, size);
        cells.slot_cell = vec![u32::MAX; slots as usize];
        for s in 0..slots {
            if index.sphere(s).w.is_finite() {
                cells.insert(index, s);
            }
        }
        cells.refresh_spheres(index);
        cells
    }

    /// Empty cells of `size` metres over the rectangle `lo..hi` (world x, z), for plants
    /// that arrive later (streamed): the grid does not depend on which plants came first.
    pub fn over(lo: Vec2, hi: Vec2, size: f32) -> Self {
        let size = size.max(1.0);
        // In f64 and clamped before the cast: extents of 1e12 m must not overflow the grid.
        let cells = |extent: f32| ((extent.max(0.0) as f64 / size as f64).floor() + 1.0).clamp(1.0, 4096.0) as u32;
        let (nx, nz) = (cells(hi.x - lo.x), cells(hi.y - lo.y));
        let n = (nx * nz) as usize;
        Cells {
            size,
            origin: lo,
            nx,
            nz,
            members: vec![Vec::new(); n],
            spheres: vec![Vec4::ZERO; n],
            boxes: vec![(Vec3::ZERO, Vec3::ZERO); n],
            sum_r2: vec![0.0; n],
            slot_cell: Vec::new(),
        }
    }

    fn cell_of(&self, p: Vec3) -> u32 {
        let index = |v: f32, o: f32, n: u32| ((((v - o) / self.size).floor() as f64).clamp(0.0, (n - 1) as f64)) as u32;
        let (x, z) = (index(p.x, self.origin.x, self.nx), index(p.z, self.origin.y, self.nz));
        z * self.nx + x
    }

    /// Adds a planted slot.
    pub fn insert(&mut self, index: &PlantIndex, slot: u32) {
        let s = index.sphere(slot);
        let c = self.cell_of(s.truncate());
        if self.slot_cell.len() <= slot as usize {
            self.slot_cell.resize(slot as usize + 1, u32::MAX);
        }
        self.slot_cell[slot as usize] = c;
        let was_empty = self.members[c as usize].is_empty();
        self.members[c as usize].push(slot);
        self.sum_r2[c as usize] += s.w * s.w;
        let (lo, hi) = (s.truncate() - s.w, s.truncate() + s.w);
        let b = &mut self.boxes[c as usize];
        *b = if was_empty { (lo, hi) } else { (b.0.min(lo), b.1.max(hi)) };
        let cs = self.spheres[c as usize];
        self.spheres[c as usize] = if was_empty {
            // The first plant of a cell is its sphere.
            s
        } else {
            // Grow the cell's sphere to hold the new plant.
            let d = cs.truncate().distance(s.truncate()) + s.w;
            cs.truncate().extend(cs.w.max(d))
        };
    }

    /// Removes a felled slot (call before its sphere is freed, or with its old sphere).
    pub fn remove(&mut self, slot: u32, radius: f32) {
        let Some(&c) = self.slot_cell.get(slot as usize) else { return };
        if c == u32::MAX {
            return;
        }
        let m = &mut self.members[c as usize];
        if let Some(i) = m.iter().position(|&x| x == slot) {
            m.swap_remove(i);
            self.sum_r2[c as usize] -= radius * radius;
        }
        self.slot_cell[slot as usize] = u32::MAX;
    }

    /// Recomputes every cell's bounding sphere.
    pub fn refresh_spheres(&mut self, index: &PlantIndex) {
        for (c, m) in self.members.iter().enumerate() {
            if m.is_empty() {
                self.spheres[c] = Vec4::ZERO;
                self.boxes[c] = (Vec3::ZERO, Vec3::ZERO);
                continue;
            }
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for &s in m {
                let p = index.sphere(s);
                lo = lo.min(p.truncate() - p.w);
                hi = hi.max(p.truncate() + p.w);
            }
            self.boxes[c] = (lo, hi);
            let center = (lo + hi) * 0.5;
            let r = m.iter().map(|&s| index.sphere(s)).map(|p| p.truncate().distance(center) + p.w).fold(0.0, f32::max);
            self.spheres[c] = center.extend(r);
        }
    }

    /// Cells whose square lies within `reach` of `p` horizontally (row-major order).
    pub fn window(&self, p: Vec3, reach: f32) -> Vec<u32> {
        // Plants overhang their cell by their radius; one cell of slack covers that.
        let lo = ((Vec2::new(p.x, p.z) - reach - self.origin) / self.size).floor() - 1.0;
        let hi = ((Vec2::new(p.x, p.z) + reach - self.origin) / self.size).floor() + 1.0;
        let (x0, z0) = (lo.x.max(0.0) as u32, lo.y.max(0.0) as u32);
        let (x1, z1) = ((hi.x.max(0.0) as u32).min(self.nx - 1), (hi.y.max(0.0) as u32).min(self.nz - 1));
        let mut out = Vec::new();
        if lo.x > (self.nx - 1) as f32 || lo.y > (self.nz - 1) as f32 || hi.x < 0.0 || hi.y < 0.0 {
            return out;
        }
        for z in z0..=z1 {
            for x in x0..=x1 {
                out.push(z * self.nx + x);
            }
        }
        out
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Whether there are no cells.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// The slots of a cell's plants.
    pub fn members(&self, cell: u32) -> &[u32] {
        &self.members[cell as usize]
    }

    /// A cell's bounding sphere.
    pub fn sphere(&self, cell: u32) -> Vec4 {
        self.spheres[cell as usize]
    }

    /// A cell's box (lowest, highest corner) holding its plants' spheres (a felled plant's
    /// stays until the spheres are refreshed).
    pub fn bounds(&self, cell: u32) -> (Vec3, Vec3) {
        self.boxes[cell as usize]
    }

    /// The cell of a slot (`u32::MAX` if none).
    pub fn cell_of_slot(&self, slot: u32) -> u32 {
        self.slot_cell.get(slot as usize).copied().unwrap_or(u32::MAX)
    }

    /// Side length in metres.
    pub fn size(&self) -> f32 {
        self.size
    }
}
