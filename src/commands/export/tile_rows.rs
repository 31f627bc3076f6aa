//! Where a tileset's leaf tiles get their plants: the scene's resident plants, bucketed by
//! leaf square once and handed out as each leaf is written, and the plants of streamed
//! sources, loaded cell by cell as each leaf is written (`StreamSources`: GeoPackage R-tree
//! boxes, stands filled per cell), so that the tiler holds a leaf's plants at a time, not the
//! scene's. Leaves are aligned with the stream cells, so each cell is loaded once.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result};
use glam::{Vec2, Vec3};
use sylva_population::{SpeciesId, Transform};
use sylva_scene::{CellLoader, Scene, SceneFrame, StreamSources};

use super::tile_tree::position_key;

/// A plant as the tiler sees it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Row {
    pub(super) t: Transform,
    pub(super) species: u16,
    /// Fair random number in [0, 1) from the plant's position: which plants a tile that
    /// thins below one point a plant keeps.
    pub(super) key: f32,
    /// World bounding box.
    pub(super) lo: Vec3,
    pub(super) hi: Vec3,
}

impl Row {
    /// The row of a plant (`None`: its species is not the scene's).
    fn new(scene: &Scene, t: &Transform, s: SpeciesId) -> Option<Row> {
        let info = scene.population.species.get(s.0 as usize)?;
        let w = info.world_sphere(t);
        let r = Vec3::splat(w.radius);
        Some(Row {
            t: *t,
            species: s.0,
            key: position_key(t.position),
            lo: (w.center - r).min(t.position),
            hi: w.center + r,
        })
    }
}

/// The leaf grid: its lowest corner (world x, z), a leaf's side and how many a side.
#[derive(Debug, Clone, Copy)]
pub(super) struct LeafGrid {
    pub(super) corner: Vec2,
    pub(super) leaf: f32,
    pub(super) count: u32,
}

impl LeafGrid {
    /// The leaf holding world (x, z), clamped into the grid.
    fn leaf_of(&self, x: f32, z: f32) -> (u32, u32) {
        let at = |v: f32, c: f32| (((v - c) / self.leaf).floor() as i64).clamp(0, self.count as i64 - 1) as u32;
        (at(x, self.corner.x), at(z, self.corner.y))
    }
}

/// How the leaf grid meets the stream cells.
#[derive(Debug, Clone, Copy)]
pub(super) struct CellAlignment {
    /// Cells a leaf's side.
    per_leaf: i64,
    /// The cell at the grid's corner: its column, and the row of the cell above it (the
    /// grid's z grows southward, the cells' rows northward).
    first: (i64, i64),
}

/// Streamed cells of a leaf.
struct Streamed {
    sources: Arc<StreamSources>,
    /// Idle loaders (each its own connections to the sources), one taken per leaf written.
    loaders: Mutex<Vec<CellLoader>>,
    cells: CellAlignment,
}

/// The plants of each leaf, handed out once.
pub(super) struct LeafRows {
    resident: Mutex<HashMap<(u32, u32), Vec<Row>>>,
    streamed: Option<Streamed>,
    /// The scene's resident plants.
    resident_count: u64,
}

/// The leaf grid over a terrain of extent (`lo`, `hi`) (world x, z) with leaves of `leaf`
/// metres, aligned with the stream cells when `stream` (a leaf then a whole number of cells).
pub(super) fn leaf_grid(
    (lo, hi): (Vec2, Vec2),
    leaf: f32,
    stream: Option<(&StreamSources, &SceneFrame)>,
) -> (LeafGrid, Option<CellAlignment>) {
    let centre = (lo + hi) * 0.5;
    let half = ((hi - lo) * 0.5).max_element();
    let Some((sources, frame)) = stream else {
        let mut count = 1u32;
        while (count as f32) * leaf < 2.0 * half && count < 1 << 15 {
            count *= 2;
        }
        let side = count as f32 * leaf;
        return (LeafGrid { corner: centre - Vec2::splat(side * 0.5), leaf, count }, None);
    };
    let cell = sources.cell_size();
    let per_leaf = ((leaf as f64 / cell).round() as i64).max(1);
    let leaf = (per_leaf as f64 * cell) as f32;
    // The cell holding the terrain's north-west corner starts the grid; one leaf more covers
    // the alignment's shift.
    let (east, north) = frame.to_scene(lo.x, lo.y);
    let (i0, j0) = sources.cell_of(east, north);
    let mut count = 1u32;
    while (count as f32) * leaf < 2.0 * half + leaf && count < 1 << 15 {
        count *= 2;
    }
    let corner = frame.to_world(i0 as f64 * cell, (j0 + 1) as f64 * cell);
    (LeafGrid { corner, leaf, count }, Some(CellAlignment { per_leaf, first: (i0, j0 + 1) }))
}

impl LeafRows {
    /// The scene's resident plants bucketed on `grid`, and its streamed sources (with the
    /// cell alignment [`leaf_grid`] gave).
    pub(super) fn new(
        scene: &Scene,
        grid: &LeafGrid,
        stream: Option<(&Arc<StreamSources>, CellAlignment)>,
    ) -> LeafRows {
        let mut resident: HashMap<(u32, u32), Vec<Row>> = HashMap::new();
        let mut resident_count = 0;
        for (t, s) in scene.population.world.query::<(&Transform, &SpeciesId)>().iter() {
            let Some(row) = Row::new(scene, t, *s) else { continue };
            resident.entry(grid.leaf_of(t.position.x, t.position.z)).or_default().push(row);
            resident_count += 1;
        }
        let streamed = stream.map(|(sources, cells)| Streamed {
            sources: sources.clone(),
            loaders: Mutex::new(Vec::new()),
            cells,
        });
        LeafRows { resident: Mutex::new(resident), streamed, resident_count }
    }

    /// Plants the sources hold, as far as known before they are read.
    pub(super) fn estimate(&self) -> u64 {
        self.resident_count + self.streamed.as_ref().map_or(0, |s| s.sources.estimate)
    }

    /// The plants of leaf (`x`, `z`): its resident ones and its cells' streamed ones.
    pub(super) fn take(&self, scene: &Scene, x: u32, z: u32) -> Result<Vec<Row>> {
        let mut rows = self.resident.lock().map_or_else(|_| None, |mut m| m.remove(&(x, z))).unwrap_or_default();
        let Some(st) = &self.streamed else { return Ok(rows) };
        let taken = st.loaders.lock().ok().and_then(|mut v| v.pop());
        let mut loader = match taken {
            Some(l) => l,
            None => st.sources.loader().context("opening the streamed sources")?,
        };
        let mut plants = Vec::new();
        let CellAlignment { per_leaf, first } = st.cells;
        let (i0, j1) = (first.0 + x as i64 * per_leaf, first.1 - z as i64 * per_leaf);
        for j in (j1 - per_leaf)..j1 {
            for i in i0..i0 + per_leaf {
                loader.load((i, j), &mut plants)?;
            }
        }
        rows.extend(plants.iter().filter_map(|(t, s)| Row::new(scene, t, *s)));
        if let Ok(mut v) = st.loaders.lock() {
            v.push(loader);
        }
        Ok(rows)
    }
}
