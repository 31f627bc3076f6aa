//! Streaming plants by cells while the camera moves: background threads load the stream
//! cells within reach of the eye (nearest first) through `sylva_scene::CellLoader`, the
//! frame loop plants what has arrived into the population, the BVH and the LOD cells
//! (`Frames::plant`), and fells the cells left behind (`Frames::fell`).

use std::collections::{HashMap, HashSet};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;

use anyhow::{Context, Result, bail};
use glam::Vec2;
use sylva_population::{Cells, Population, SpeciesId, Transform};
use sylva_scene::{MAX_PLANTS, SceneFrame, StreamSources};

use crate::frames::Frames;

type Cell = (i64, i64);
type Loaded = (Cell, Result<Vec<(Transform, SpeciesId)>>);

/// Cells waiting for a thread, nearest first, and whether the threads should stop.
#[derive(Default)]
struct Queue {
    cells: Vec<Cell>,
    stop: bool,
}

/// Counts of what streaming has done.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamCounts {
    /// Cells loaded (planted) so far.
    pub cells_loaded: u64,
    /// Cells released (felled) so far.
    pub cells_released: u64,
    /// Plants resident now.
    pub resident: usize,
}

/// The stream of one scene's sources around a moving eye.
pub struct Streamer {
    sources: Arc<StreamSources>,
    frame: SceneFrame,
    /// Cells within this distance of the eye (metres, horizontally) are loaded…
    reach: f64,
    /// …and released beyond this one (a margin, so a walker's step back loads nothing).
    release: f64,
    loaded: HashMap<Cell, Vec<hecs::Entity>>,
    in_flight: HashSet<Cell>,
    queue: Arc<(Mutex<Queue>, Condvar)>,
    results: Receiver<Loaded>,
    workers: Vec<JoinHandle<()>>,
    counts: StreamCounts,
}

/// A streamed scene's camera: its view ends where its far field does (`far_field`), else at
/// the stream's reach (nothing is loaded past it); a resident scene's as it is.
pub fn stream_camera(
    loaded: &sylva_scene::LoadedScene,
    far_field: bool,
    mut cam: sylva_population::Camera,
) -> sylva_population::Camera {
    if let Some(s) = &loaded.stream {
        cam.far = if far_field { s.far() as f32 } else { cam.far.min(s.reach() as f32) };
    }
    cam
}

/// For a streamed scene: its LOD cells laid over the terrain, its far field (with `far`, where
/// the scene has one: the cache beside `scene_file` opened, or built when missing or stale)
/// and a [`Streamer`] started (nothing loaded yet); `None` for a resident scene.
pub fn start_stream(
    loaded: &sylva_scene::LoadedScene,
    frames: &mut Frames,
    scene_file: Option<&std::path::Path>,
    far: bool,
) -> Result<Option<Streamer>> {
    let Some(sources) = loaded.stream.clone() else { return Ok(None) };
    frames.lod.cells = stream_cells(&loaded.scene, loaded.cell_size);
    if far
        && let Some(file) = scene_file
        && let Some((pack, field)) = crate::far_pack::open_or_build(file, loaded)?
    {
        frames.lod.far = Some(field);
        frames.far_pack = Some(pack);
    }
    let reach = sources.reach();
    Ok(Some(Streamer::start(sources, loaded.scene.frame.clone(), reach, crate::stream_threads())?))
}

/// The LOD cells for a streamed scene: over the whole terrain, empty, so that the grid is
/// the same whatever loads first.
pub fn stream_cells(scene: &sylva_scene::Scene, size: f32) -> Cells {
    let (c, h) = (scene.terrain.center, scene.terrain.half_extent());
    Cells::over(c - h - Vec2::splat(size), c + h + Vec2::splat(size), size)
}

/// Puts a resident scene's plants on the stream's LOD grid ([`stream_cells`]), so that its
/// far cells merge the same plants a streamed walk's do (for comparing the two).
pub fn regrid(frames: &mut Frames, scene: &sylva_scene::Scene, size: f32) {
    let mut cells = stream_cells(scene, size);
    for slot in 0..frames.index.slots() {
        if frames.index.sphere(slot).w.is_finite() {
            cells.insert(&frames.index, slot);
        }
    }
    cells.refresh_spheres(&frames.index);
    frames.lod.cells = cells;
}

impl Streamer {
    /// Starts `threads` loaders (each with its own connections) for cells within `reach`
    /// metres of the eye.
    pub fn start(sources: Arc<StreamSources>, frame: SceneFrame, reach: f64, threads: usize) -> Result<Streamer> {
        if !(reach.is_finite() && reach > 0.0) {
            bail!("stream reach {reach} m must be positive");
        }
        let queue = Arc::new((Mutex::new(Queue::default()), Condvar::new()));
        let (tx, results) = channel();
        let mut workers = Vec::new();
        for k in 0..threads.max(1) {
            let loader = sources.loader().context("opening the streamed sources")?;
            let (queue, tx): (_, Sender<Loaded>) = (queue.clone(), tx.clone());
            let handle = std::thread::Builder::new()
                .name(format!("stream-{k}"))
                .spawn(move || work(loader, &queue, &tx))
                .context("starting a stream thread")?;
            workers.push(handle);
        }
        let release = reach + 1.5 * sources.cell_size();
        Ok(Streamer {
            sources,
            frame,
            reach,
            release,
            loaded: HashMap::new(),
            in_flight: HashSet::new(),
            queue,
            results,
            workers,
            counts: StreamCounts::default(),
        })
    }

    /// What streaming has done so far.
    pub fn counts(&self) -> StreamCounts {
        self.counts
    }

    /// Distance from scene point `p` to a cell's box, metres.
    fn distance(&self, p: (f64, f64), cell: Cell) -> f64 {
        let b = self.sources.cell_box(cell);
        let dx = (b.min.0 - p.0).max(0.0).max(p.0 - b.max.0);
        let dy = (b.min.1 - p.1).max(0.0).max(p.1 - b.max.1);
        dx.hypot(dy)
    }

    /// Asks for the cells within reach of the eye (world x, z) that are neither loaded nor
    /// loading, nearest first; plants what has arrived; fells the cells beyond the release
    /// distance. Never waits. Returns the cells within reach still missing.
    pub fn update(&mut self, frames: &mut Frames, pop: &mut Population, eye: Vec2) -> Result<usize> {
        let p = self.frame.to_scene(eye.x, eye.y);
        let (lock, cv) = &*self.queue;
        let mut q = lock.lock().map_err(|_| anyhow::anyhow!("a stream thread failed"))?;
        // Cells still waiting are asked for again below if still wanted, in the new order.
        for cell in q.cells.drain(..) {
            self.in_flight.remove(&cell);
        }
        let r = self.reach;
        let (lo, hi) = (self.sources.cell_of(p.0 - r, p.1 - r), self.sources.cell_of(p.0 + r, p.1 + r));
        let mut wanted: Vec<(f64, Cell)> = Vec::new();
        let mut missing = 0;
        for j in lo.1..=hi.1 {
            for i in lo.0..=hi.0 {
                let d = self.distance(p, (i, j));
                if d > r || self.loaded.contains_key(&(i, j)) {
                    continue;
                }
                missing += 1;
                if !self.in_flight.contains(&(i, j)) {
                    wanted.push((d, (i, j)));
                }
            }
        }
        wanted.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Threads pop from the end: the nearest last.
        q.cells = wanted.iter().rev().map(|w| w.1).collect();
        self.in_flight.extend(wanted.iter().map(|w| w.1));
        drop(q);
        cv.notify_all();
        let arrived: Vec<Loaded> = self.results.try_iter().collect();
        self.plant(frames, pop, arrived)?;
        let far: Vec<Cell> = self.loaded.keys().copied().filter(|&k| self.distance(p, k) > self.release).collect();
        for cell in far {
            for e in self.loaded.remove(&cell).unwrap_or_default() {
                frames.fell_streamed(pop, e);
            }
            self.counts.cells_released += 1;
            if let Some(f) = frames.lod.far.as_mut() {
                f.set_loaded(cell, false);
            }
        }
        self.counts.resident = frames.index.len();
        Ok(missing)
    }

    /// Plants loaded cells, all in one batch (the BVH is rebuilt once for many).
    fn plant(&mut self, frames: &mut Frames, pop: &mut Population, cells: Vec<Loaded>) -> Result<()> {
        let mut batch: Vec<(SpeciesId, Transform)> = Vec::new();
        let mut counts = Vec::with_capacity(cells.len());
        for (cell, plants) in cells {
            self.in_flight.remove(&cell);
            let plants = plants.with_context(|| {
                let b = self.sources.cell_box(cell);
                format!("stream cell at ({:.0}, {:.0})", b.min.0, b.min.1)
            })?;
            counts.push((cell, plants.len()));
            batch.extend(plants.into_iter().map(|(t, s)| (s, t)));
        }
        if batch.is_empty() && counts.is_empty() {
            return Ok(());
        }
        if frames.index.len() + batch.len() > MAX_PLANTS {
            bail!(
                "{} plants resident within the stream's reach of {:.0} m pass the limit of {MAX_PLANTS}: lower [stream] reach",
                frames.index.len() + batch.len(),
                self.reach
            );
        }
        let mut entities = frames.plant_streamed(pop, &batch)?.into_iter();
        for (cell, n) in counts {
            self.loaded.insert(cell, entities.by_ref().take(n).collect());
            self.counts.cells_loaded += 1;
            if let Some(f) = frames.lod.far.as_mut() {
                f.set_loaded(cell, true);
            }
        }
        Ok(())
    }

    /// [`Streamer::update`] until every cell within reach is planted (a start, a jump).
    pub fn fill(&mut self, frames: &mut Frames, pop: &mut Population, eye: Vec2) -> Result<()> {
        loop {
            let missing = self.update(frames, pop, eye)?;
            if missing == 0 {
                return Ok(());
            }
            // Everything asked for, planted in one batch once it has all arrived.
            let mut arrived = Vec::new();
            while arrived.len() < self.in_flight.len() {
                arrived.push(self.results.recv().map_err(|_| anyhow::anyhow!("the stream threads stopped"))?);
            }
            self.plant(frames, pop, arrived)?;
        }
    }
}

impl Drop for Streamer {
    fn drop(&mut self) {
        if let Ok(mut q) = self.queue.0.lock() {
            q.stop = true;
            q.cells.clear();
        }
        self.queue.1.notify_all();
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

/// A stream thread: takes the nearest waiting cell, loads it, sends it back.
fn work(mut loader: sylva_scene::CellLoader, queue: &(Mutex<Queue>, Condvar), tx: &Sender<Loaded>) {
    loop {
        let cell = {
            let Ok(mut q) = queue.0.lock() else { return };
            loop {
                if q.stop {
                    return;
                }
                if let Some(c) = q.cells.pop() {
                    break c;
                }
                q = match queue.1.wait(q) {
                    Ok(q) => q,
                    Err(_) => return,
                };
            }
        };
        let mut out = Vec::new();
        let r = loader.load(cell, &mut out).map(|()| out);
        if tx.send((cell, r)).is_err() {
            return;
        }
    }
}
