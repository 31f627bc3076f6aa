//! Level of detail after Deussen et al. 2002: per visible plant a representation and prefix
//! counts from its projected size, and far terrain cells drawn whole from merged point sets,
//! so that the CPU cost of distant regions is per cell, not per plant.

use glam::Vec3;

use crate::camera::Camera;
use crate::cull::PlantIndex;
use crate::draws::{CellDraw, Foliage, FrameDraws, Instance, PrefixCounts, Representation};
use crate::world::{Population, SpeciesId, Transform, WorldSphere};

mod casters;
mod cells;
mod chunks;
mod coverage;
mod far_field;
pub use casters::{CasterLight, occlusion_bins_for_map};
pub use cells::Cells;
pub use chunks::{CHUNK_HIDDEN_BELOW, CHUNK_SLABS, PointChunk, all_chunks, chunk_boxes, chunk_points};
pub use coverage::{
    COVERAGE_BINS, CROWN_OPACITY, CoverageGrid, HIDDEN_BELOW, NdcRect, Projector, TRUNK_OPACITY, crown_core, plant_box,
    trunk_core,
};
pub use far_field::{
    FAR_NODE, FAR_SIDE_PER_DISTANCE, FarField, FarFieldError, FarNode, FarPoint, is_far_node, merge_points,
};

/// What LOD selection needs to know of a species.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LodSpecies {
    /// Points on leaves and petals.
    pub organ_points: u32,
    /// Points on stems.
    pub stem_points: u32,
    /// Branch lines.
    pub lines: u32,
    /// World size of one organ point when the whole set is drawn (metres, unit scale).
    pub point_size: f32,
    /// Representations switch by the size of one such point on screen, in pixels: above
    /// this the plant is drawn with full polygons (points would show as discs)…
    pub polygon_px: f32,
    /// …above this with stem polygons and organ points…
    pub mixed_px: f32,
    /// …above this with lines and points; below, points only.
    pub lines_px: f32,
}

impl LodSpecies {
    /// Default thresholds for a species with these set sizes and organ point size.
    pub fn new(organ_points: u32, stem_points: u32, lines: u32, point_size: f32) -> Self {
        Self { organ_points, stem_points, lines, point_size, polygon_px: 1.8, mixed_px: 1.1, lines_px: 0.7 }
    }
}

/// Frame-independent LOD settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LodSettings {
    /// Multiplies every threshold and the point density: 1 default, higher is finer.
    pub quality: f32,
    /// Viewport height in pixels.
    pub viewport_height: f32,
    /// Points drawn per pixel² of projected area (before quality).
    pub points_per_px2: f32,
    /// Cells whose nearest point is farther than this (metres, before quality) are drawn
    /// whole from their merged point sets.
    pub cell_distance: f32,
    /// Relative width of the band in which a plant keeps its previous representation.
    pub hysteresis: f32,
    /// Set to false to draw every visible plant with full polygons (the reference).
    pub enabled: bool,
    /// Plants and far cells hidden behind the crowns and trunks in front of them (front to
    /// back, by the coverage of a coarse grid: [`CoverageGrid`]) are not drawn, in the view
    /// and in the shadow maps, and a plant draws only the chunks of its leaf points inside
    /// the frame and not hidden ([`Lod::chunks`]; a species without chunks: the points of
    /// its crown's part inside). Off by default (every plant in the frustum, its whole count).
    pub occlusion: bool,
    /// With `occlusion`, whether the shadow maps' casters are left out when hidden too (on
    /// by default); off, every caster in a map's volume is drawn: the truth caster occlusion
    /// is measured against.
    pub caster_occlusion: bool,
}

impl Default for LodSettings {
    fn default() -> Self {
        Self {
            quality: 1.0,
            viewport_height: 540.0,
            points_per_px2: 0.6,
            cell_distance: 220.0,
            hysteresis: 0.12,
            enabled: true,
            occlusion: false,
            caster_occlusion: true,
        }
    }
}

/// How [`Lod::select_with`] finds the visible plants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CullMode {
    /// BVH traversal, far regions per cell.
    Bvh,
    /// Every sphere tested on all cores, every visible plant handled one by one.
    BruteParallel,
}

/// LOD state carried between frames (previous representation per slot, for hysteresis).
pub struct Lod {
    /// Per species.
    pub species: Vec<LodSpecies>,
    /// Settings.
    pub settings: LodSettings,
    /// Terrain cells.
    pub cells: Cells,
    /// Merged points per plant in a cell's set (the app builds the sets with this many).
    pub cell_points_per_plant: u32,
    /// A streamed scene's plants beyond its reach, drawn from merged point sets (`None`:
    /// nothing is drawn past the loaded plants).
    pub far: Option<FarField>,
    /// Per species, the chunks of its leaf points ([`chunk_points`]; empty: not chunked).
    /// With occlusion on, a plant draws only the chunks inside the frame and not hidden.
    pub chunks: Vec<Vec<PointChunk>>,
    /// How far (m) a plant may be moved from its sphere by the wind this frame: the view's
    /// frustum is widened by it, so a crown leaning into the frame is drawn (0: calm).
    pub sway_margin: f32,
    prev: Vec<u8>,
    far_cells: Vec<bool>,
    visible: Vec<u32>,
    /// The visible slots with their depth, front to back when occlusion is on.
    order: Vec<(f32, u32)>,
    coverage: CoverageGrid,
}

/// The least share of its points a plant of a species without chunks keeps when partly
/// outside the frame (with occlusion).
const MIN_SHARE: f32 = 0.5;

/// Screen radius in pixels of a sphere at a distance.
#[inline]
fn screen_radius(radius: f32, dist: f32, px_per_rad: f32) -> f32 {
    radius / dist.max(1e-3) * px_per_rad
}

impl Lod {
    /// LOD over an index, with cells of `cell_size` metres.
    pub fn new(
        species: Vec<LodSpecies>,
        settings: LodSettings,
        index: &PlantIndex,
        slots: u32,
        cell_size: f32,
    ) -> Self {
        Self {
            species,
            settings,
            cells: Cells::build(index, slots, cell_size),
            cell_points_per_plant: 16,
            far: None,
            chunks: Vec::new(),
            prev: Vec::new(),
            far_cells: Vec::new(),
            visible: Vec::new(),
            order: Vec::new(),
            coverage: CoverageGrid::default(),
            sway_margin: 0.0,
        }
    }

    fn pick(&self, s: &LodSpecies, px: f32, prev: Option<Representation>) -> Representation {
        let q = self.settings.quality.max(1e-3);
        // Higher quality lowers the size at which a plant leaves full polygons.
        let bounds = [s.polygon_px / q, s.mixed_px / q, s.lines_px / q];
        let raw = bounds.iter().position(|&b| px >= b).unwrap_or(3);
        let raw = Representation::ALL[raw];
        // Keep the previous representation while within the hysteresis band of a bound.
        match prev {
            Some(p) if p != raw => {
                let (lo, hi) = (p.min(raw) as usize, p.max(raw) as usize);
                let h = self.settings.hysteresis;
                let near_band = (lo..hi).all(|b| (px - bounds[b]).abs() <= bounds[b] * h);
                if near_band { p } else { raw }
            }
            _ => raw,
        }
    }

    /// Prefix counts and point scale for a plant of screen radius `px`.
    fn counts(&self, s: &LodSpecies, px: f32, rep: Representation) -> (PrefixCounts, f32) {
        let area = std::f32::consts::PI * px * px;
        let want = (area * self.settings.points_per_px2 * self.settings.quality).max(4.0);
        let organ = (want.min(s.organ_points as f32)).ceil() as u32;
        // A plant without leaves or petals (a bare tree, a cactus) thins its stem points instead.
        let leafless = s.organ_points == 0;
        let frac = if leafless {
            want.min(s.stem_points as f32).ceil() / s.stem_points.max(1) as f32
        } else {
            organ as f32 / s.organ_points.max(1) as f32
        };
        let stem = match rep {
            Representation::Points => ((s.stem_points as f32 * frac).ceil() as u32).min(s.stem_points),
            _ => 0,
        };
        let lines = match rep {
            // Lines thin out with the plant's size, the long ones first is not needed: the
            // order is random, so any prefix keeps the crown's outline.
            Representation::LinesPoints => {
                ((s.lines as f32 * (px * self.settings.quality / s.mixed_px).min(1.0)).ceil() as u32).min(s.lines)
            }
            _ => 0,
        };
        let scale = if leafless {
            (s.stem_points.max(1) as f32 / stem.max(1) as f32).sqrt()
        } else {
            (s.organ_points.max(1) as f32 / organ.max(1) as f32).sqrt()
        };
        (PrefixCounts { organ_points: organ, stem_points: stem, lines }, scale)
    }

    /// Forgets every plant's previous representation (the hysteresis state), as after a
    /// jump: the next selection is made from the sizes alone.
    pub fn reset_history(&mut self) {
        self.prev.clear();
    }

    /// Selects what to draw for a camera: culls cells and plants, picks representations and
    /// prefix counts, and fills `out`. `viewport_height` comes from the settings.
    pub fn select(&mut self, pop: &Population, index: &PlantIndex, camera: &Camera, out: &mut FrameDraws) {
        self.select_with(pop, index, camera, out, CullMode::Bvh);
    }

    /// [`Lod::select`] with a choice of culling: [`CullMode::BruteParallel`] is what general
    /// engines do (every sphere tested on all cores, per-plant LOD, no cells), for comparison.
    pub fn select_with(
        &mut self,
        pop: &Population,
        index: &PlantIndex,
        camera: &Camera,
        out: &mut FrameDraws,
        mode: CullMode,
    ) {
        out.clear(pop.species.len());
        let px_per_rad = self.settings.viewport_height * 0.5 / (camera.fov_y_deg.to_radians() * 0.5).tan();
        let eye = camera.eye;
        let frustum = camera.frustum().widened(self.sway_margin);
        if !self.settings.enabled {
            index.cull(&frustum, &mut self.visible);
            let mut q = pop.world.query::<(&Transform, &SpeciesId, &WorldSphere)>();
            let view = q.view();
            for &slot in &self.visible {
                if let Some((t, s, w)) = view.get(index.entity(slot))
                    && let Some(d) = out.species.get_mut(s.0 as usize)
                {
                    d.polygons.push(Instance::full(*t, *w));
                }
            }
            return;
        }
        let brute = mode == CullMode::BruteParallel;
        // Far cells: one draw each.
        let cell_far = if brute { f32::INFINITY } else { self.settings.cell_distance * self.settings.quality };
        self.far_cells.clear();
        self.far_cells.resize(self.cells.len(), false);
        let mut max_near = 0.0f32;
        // Only cells within the far plane can be seen: walk that window of the grid, so the
        // cost does not grow with the terrain.
        let ty = (camera.fov_y_deg.to_radians() * 0.5).tan();
        let tx = ty * camera.aspect;
        // The frustum's far corners lie farther than the far plane.
        let reach = camera.far * (1.0 + tx * tx + ty * ty).sqrt();
        let window = if brute { Vec::new() } else { self.cells.window(eye, reach) };
        for c in window {
            let s = self.cells.sphere(c);
            if self.cells.members(c).is_empty() {
                continue;
            }
            let dist = s.truncate().distance(eye) - s.w;
            if dist > cell_far {
                self.far_cells[c as usize] = true;
                if frustum.intersects_sphere(s.truncate(), s.w) {
                    let n = self.cells.members(c).len() as u32 * self.cell_points_per_plant;
                    let d = s.truncate().distance(eye).max(1.0);
                    let px2 = self.cells.sum_r2[c as usize] / (d * d) * px_per_rad * px_per_rad * std::f32::consts::PI;
                    let count =
                        ((px2 * self.settings.points_per_px2 * self.settings.quality).ceil() as u32).clamp(1, n);
                    out.cells.push(CellDraw {
                        cell: c,
                        count,
                        point_scale: (n as f32 / count as f32).sqrt(),
                        foliage: Foliage::FULL,
                    });
                }
            } else {
                max_near = max_near.max(s.truncate().distance(eye) + s.w);
            }
        }
        let proj = Projector { clip: camera.projection() * camera.view_rotation(), origin: eye, ortho: false };
        if let Some(far) = &self.far
            && !brute
        {
            let density = self.settings.points_per_px2 * self.settings.quality;
            let viewport =
                glam::Vec2::new(self.settings.viewport_height * camera.aspect, self.settings.viewport_height);
            far.select(eye, (&frustum, &proj), camera.far, (px_per_rad, viewport), density, &mut out.cells);
        }
        // Near plants: BVH cull within the near cells' reach, skipping plants of far cells.
        if brute {
            index.cull_brute_parallel(&frustum, &mut self.visible);
        } else {
            let near_cam = Camera { far: camera.far.min(max_near.max(camera.near * 2.0)), ..*camera };
            index.cull(&near_cam.frustum().widened(self.sway_margin), &mut self.visible);
        }
        if self.prev.len() < self.cells.slot_cell.len() {
            self.prev.resize(self.cells.slot_cell.len(), u8::MAX);
        }
        let occlusion = self.settings.occlusion && !brute;
        self.order.clear();
        for &slot in &self.visible {
            let cell = self.cells.slot_cell.get(slot as usize).copied().unwrap_or(u32::MAX);
            if cell != u32::MAX && self.far_cells[cell as usize] {
                continue;
            }
            let depth = if occlusion { index.sphere(slot).truncate().distance(eye) } else { 0.0 };
            self.order.push((depth, slot));
        }
        if occlusion {
            // Nearest first: each plant is tested against the crowns in front of it.
            self.order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
            self.coverage.reset(camera.aspect);
        }
        let mut q = pop.world.query::<(&Transform, &SpeciesId, &WorldSphere)>();
        let view = q.view();
        for k in 0..self.order.len() {
            let slot = self.order[k].1;
            let Some((t, sid, w)) = view.get(index.entity(slot)) else { continue };
            // The plant's box, once: tested against the cover, then its crown's share inside.
            let bounds = occlusion.then(|| self.plant_bounds(pop, *sid, t, w));
            if let Some(b) = &bounds
                && self.hidden(b, &proj)
            {
                out.hidden += 1;
                continue;
            }
            let Some(spec) = self.species.get(sid.0 as usize).copied() else { continue };
            let dist = w.center.distance(eye);
            let px = screen_radius(w.radius, dist, px_per_rad);
            let prev = self.prev.get(slot as usize).and_then(|&p| Representation::ALL.get(p as usize).copied());
            let rep = self.pick(&spec, screen_radius(spec.point_size * t.mean_scale(), dist, px_per_rad), prev);
            if let Some(p) = self.prev.get_mut(slot as usize) {
                *p = rep as u8;
            }
            // With occlusion, a species with chunked leaf points draws the chunks inside the
            // frame and not hidden, at the whole plant's density (`chunks`); one without
            // gets the points of its part inside, larger, but never fewer than half its
            // count: points more than √2 as large show as blobs on a near crown at the edge.
            let list = self.chunks.get(sid.0 as usize).filter(|c| c.len() > 1 && occlusion);
            let (counts, point_scale, mask) = match list {
                Some(list) if rep != Representation::Polygons => {
                    let (mut counts, scale) = self.counts(&spec, px, rep);
                    let knee = pop.species.get(sid.0 as usize).map_or(0.0, |i| i.form.knee);
                    let margin = 0.5 * spec.point_size * scale * t.mean_scale();
                    let mask = self.chunks_shown(list, (knee, t, margin), &frustum, &proj);
                    if mask == 0 {
                        counts.organ_points = 0;
                    }
                    (counts, scale, if mask == all_chunks(list) { 0 } else { mask })
                }
                _ => {
                    let share = bounds.map_or(1.0, |b| self.crown_share(pop, *sid, t, b, &proj).max(MIN_SHARE));
                    let (counts, scale) = self.counts(&spec, px * share.sqrt(), rep);
                    (counts, scale, 0)
                }
            };
            let inst =
                Instance { transform: *t, sphere: *w, counts, point_scale, chunks: mask, foliage: Foliage::FULL };
            out.species[sid.0 as usize].list_mut(rep).push(inst);
            if occlusion {
                self.occlude(pop, *sid, t, &proj);
            }
        }
        if occlusion {
            // Far cells lie behind the near plants; each is tested against them.
            let (cells, far, coverage) = (&self.cells, &self.far, &self.coverage);
            let before = out.cells.len();
            out.cells.retain(|c| {
                let (lo, hi) = match far.as_ref().and_then(|f| f.node(c.cell)) {
                    Some(n) => n.bounds,
                    None => cells.bounds(c.cell),
                };
                !proj.aabb(lo, hi).is_some_and(|r| coverage.hidden(&r))
            });
            out.hidden_cells += before - out.cells.len();
        }
    }

    /// A plant's box (lowest, highest corner) from its species' form.
    fn plant_bounds(&self, pop: &Population, sid: SpeciesId, t: &Transform, w: &WorldSphere) -> (Vec3, Vec3) {
        let sphere = w.center.extend(w.radius);
        match pop.species.get(sid.0 as usize) {
            Some(info) => plant_box(&info.form, t, sphere),
            None => (sphere.truncate() - sphere.w, sphere.truncate() + sphere.w),
        }
    }

    /// Whether a plant's box is hidden by the crowns and trunks drawn so far.
    fn hidden(&self, &(lo, hi): &(Vec3, Vec3), proj: &Projector) -> bool {
        proj.aabb(lo, hi).is_some_and(|r| self.coverage.hidden(&r))
    }

    /// The share of a plant's crown (its box above the crown base, where its organ points
    /// lie) inside the frame.
    fn crown_share(
        &self,
        pop: &Population,
        sid: SpeciesId,
        t: &Transform,
        (mut lo, hi): (Vec3, Vec3),
        proj: &Projector,
    ) -> f32 {
        if let Some(info) = pop.species.get(sid.0 as usize)
            && info.form.hi.y > info.form.lo.y
        {
            lo.y = lo.y.max(t.position.y + t.shape.height_of(info.form.knee, info.form.knee) * t.scale);
        }
        proj.share_inside(lo, hi)
    }

    /// Adds a drawn plant's crown and trunk to the coverage grid.
    fn occlude(&mut self, pop: &Population, sid: SpeciesId, t: &Transform, proj: &Projector) {
        let Some(info) = pop.species.get(sid.0 as usize) else { return };
        if let Some((bottom, top, half)) = crown_core(&info.form, t)
            && let Some(r) = proj.core(bottom, top, half)
        {
            self.coverage.cover(&r, CROWN_OPACITY);
        }
        if let Some((bottom, top, half)) = trunk_core(&info.form, t)
            && let Some(r) = proj.core(bottom, top, half)
        {
            self.coverage.cover(&r, TRUNK_OPACITY);
        }
    }
}
