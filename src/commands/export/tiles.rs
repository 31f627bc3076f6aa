//! `sylva scene export --tiles DIR`: a planted landscape as a 3D Tiles 1.1 tileset. Tiles
//! form a quadtree over the terrain whose leaves are squares of `--tile-size` metres (the LOD
//! cell grid's): a leaf shows its plants with full polygons, each species' mesh instanced
//! (`EXT_mesh_gpu_instancing`) from one buffer and set of textures written once beside the
//! tiles; a coarser tile shows them as points (Deu02: each plant's randomly ordered point set
//! cut to a prefix, the same share for every plant of the tile, so a tile's points are a
//! prefix of each of its children's), and each tile its own patch of terrain. A viewer
//! refines (`REPLACE`) by the tiles' geometric errors, which are the sizes at which Sylva's LOD
//! would leave points for polygons, scaled to the customary 16-pixel screen-space error.
//! Tiles are written leaves first: a leaf takes its plants from [`LeafRows`] (resident, or
//! loaded from the streamed sources cell by cell), and a coarser tile's points come from the
//! plants its children kept (a plant with no point at a child's share has none at the
//! parent's), so the tiler holds a few tiles' plants, never the scene's.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, Result};
use glam::{Vec2, Vec3};
use serde_json::json;
use sylva_plants::gltf_io::{Instances, MeshSource, PointCloud, SceneMesh, SharedMesh, instance_bytes, scene_glb};
use sylva_plants::{PartKind, PlantModel};
use sylva_scene::{Scene, StreamSources};

use super::parts::{Parts, shaped_species, species_parts};
use super::tile_rows::{LeafRows, Row, leaf_grid};
use super::tile_tree::{Square, Tile, VIEWER_SSE_PX, write_tileset_json};
pub use super::tile_tree::{TileOptions, TilesReport};
use crate::output::{write_bytes, write_png};

struct Tiler<'a> {
    scene: &'a Scene,
    leaves: LeafRows,
    dir: PathBuf,
    options: TileOptions,
    /// Root square's lowest corner (world x, z) and side.
    corner: Vec2,
    side: f32,
    levels: u32,
    /// The terrain's extent (world x, z).
    terrain: (Vec2, Vec2),
    ground: Arc<image::RgbaImage>,
    /// Per species: its parts, and each part's shared buffer file and mesh.
    parts: Vec<Parts>,
    shared: Vec<Vec<(String, SharedMesh)>>,
    /// Node names per species and part.
    names: Vec<Vec<String>>,
    /// Geometric error of a point `size` metres across.
    error_per_metre: f32,
    bar: indicatif::ProgressBar,
    tiles: AtomicU64,
    instances: AtomicU64,
    instance_bytes: AtomicU64,
    total_bytes: AtomicU64,
}

/// A written tile and what its parent needs of the plants below it.
struct Built {
    tile: Tile,
    /// The plants with a point at `share` (every plant in a leaf): the only ones that can
    /// have one in the parent's tile.
    kept: Vec<Row>,
    /// Share of each plant's point set the tile shows (1 in a leaf).
    share: f32,
    /// Points of every plant below the tile at share 1, and the plants.
    total_points: f64,
    plants: u64,
}

impl<'a> Tiler<'a> {
    fn new(scene: &'a Scene, dir: &Path, options: TileOptions, stream: Option<&Arc<StreamSources>>) -> Result<Self> {
        anyhow::ensure!(
            options.leaf.is_finite() && (4.0..=4096.0).contains(&options.leaf),
            "--tile-size {}: 4..4096 m",
            options.leaf
        );
        anyhow::ensure!((1..=256).contains(&options.terrain_cells), "--tile-terrain-cells: 1..256");
        anyhow::ensure!((64..=4_000_000).contains(&options.points_per_tile), "--tile-points: 64..4000000");
        let half = scene.terrain.half_extent();
        let terrain = (scene.terrain.center - half, scene.terrain.center + half);
        let (grid, aligned) = leaf_grid(terrain, options.leaf, stream.map(|s| (&**s, &scene.frame)));
        let levels = grid.count.trailing_zeros() + 1;
        let (corner, side) = (grid.corner, grid.count as f32 * grid.leaf);
        // (A grid exactly the terrain's side may end a rounding short of it.)
        let (far_x, far_z) = (corner.x + side + 1e-3 * grid.leaf, corner.y + side + 1e-3 * grid.leaf);
        anyhow::ensure!(
            far_x >= terrain.1.x && far_z >= terrain.1.y,
            "--tile-size {}: over {} leaves a side would be needed for the terrain; choose larger tiles",
            options.leaf,
            grid.count
        );
        if (grid.leaf - options.leaf).abs() > 1e-3 {
            eprintln!(
                "note: leaf tiles of {} m, a whole number of the scene's {} m stream cells (--tile-size {})",
                grid.leaf,
                stream.map_or(0.0, |s| s.cell_size()),
                options.leaf
            );
        }
        let leaves = LeafRows::new(scene, &grid, stream.zip(aligned));
        // Streamed plants are not known before they are read: a species that may be shaped
        // gets its parts besides its whole mesh.
        let shaped = stream.is_none().then(|| shaped_species(scene));
        let parts = species_parts(scene, shaped.as_deref());
        let (mut shared, mut names) = (Vec::new(), Vec::new());
        for (k, (s, p)) in scene.species.iter().zip(&parts).enumerate() {
            let models: Vec<(&PlantModel, String, String)> = p
                .models(&s.model)
                .into_iter()
                .enumerate()
                .map(|(i, (m, suffix))| {
                    let file = if p.count() == 1 { format!("species_{k}") } else { format!("species_{k}_{i}") };
                    (m, file, format!("{}{suffix}", s.name))
                })
                .collect();
            let mut meshes = Vec::new();
            for (m, stem, _) in &models {
                meshes.push((format!("{stem}.bin"), SharedMesh::new(m, stem)?));
            }
            shared.push(meshes);
            names.push(models.into_iter().map(|m| m.2).collect());
        }
        let polygon_px = scene.lod_species().first().map_or(1.8, |s| s.polygon_px);
        let bar = indicatif::ProgressBar::new(leaves.estimate());
        bar.set_style(
            indicatif::ProgressStyle::with_template("{spinner} tiling [{bar:40}] {pos}/{len} plants, eta {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        Ok(Self {
            scene,
            leaves,
            dir: dir.to_path_buf(),
            options,
            corner,
            side,
            levels,
            terrain,
            ground: Arc::new(scene.ground.clone()),
            parts,
            shared,
            names,
            error_per_metre: VIEWER_SSE_PX / polygon_px,
            bar,
            tiles: AtomicU64::new(0),
            instances: AtomicU64::new(0),
            instance_bytes: AtomicU64::new(0),
            total_bytes: AtomicU64::new(0),
        })
    }

    fn write(&self, name: &str, bytes: &[u8]) -> Result<()> {
        write_bytes(bytes, &self.dir.join(name))?;
        self.total_bytes.fetch_add(bytes.len() as u64, Ordering::Relaxed);
        Ok(())
    }

    /// A square's world rectangle, cut to the terrain (`None`: off it).
    fn rect(&self, s: Square) -> Option<(Vec2, Vec2)> {
        let side = self.side / (1u32 << s.level) as f32;
        let lo = self.corner + Vec2::new(s.x as f32, s.z as f32) * side;
        let (lo, hi) = (lo.max(self.terrain.0), (lo + Vec2::splat(side)).min(self.terrain.1));
        (hi.x > lo.x && hi.y > lo.y).then_some((lo, hi))
    }

    /// Writes the square's tile and those below it, leaves first.
    fn build(&self, s: Square) -> Result<Option<Built>> {
        let Some((lo, hi)) = self.rect(s) else { return Ok(None) };
        if s.level + 1 == self.levels {
            let rows = self.leaves.take(self.scene, s.x, s.z)?;
            let tile = self.content(s, lo, hi, &rows, Vec::new())?;
            self.bar.inc(rows.len() as u64);
            self.instances.fetch_add(rows.len() as u64, Ordering::Relaxed);
            let total_points = rows.iter().map(|r| self.set(r.species).0.len() as f64).sum();
            let plants = rows.len() as u64;
            return Ok(Some(Built { tile, kept: rows, share: 1.0, total_points, plants }));
        }
        let sub = |k: u32| Square { level: s.level + 1, x: 2 * s.x + (k & 1), z: 2 * s.z + (k >> 1) };
        let ((a, b), (c, d)) = rayon::join(
            || rayon::join(|| self.build(sub(0)), || self.build(sub(1))),
            || rayon::join(|| self.build(sub(2)), || self.build(sub(3))),
        );
        let children: Vec<Built> = [a?, b?, c?, d?].into_iter().flatten().collect();
        let total_points = children.iter().map(|c| c.total_points).sum::<f64>();
        let plants = children.iter().map(|c| c.plants).sum::<u64>();
        // No finer than any child's share, so that every plant with a point here kept one there.
        let most = children.iter().map(|c| c.share).fold(1.0f32, f32::min);
        let share = ((self.options.points_per_tile as f64 / total_points.max(1.0)) as f32).min(most);
        let mut rows = Vec::with_capacity(children.iter().map(|c| c.kept.len()).sum());
        let mut tiles = Vec::new();
        for c in children {
            rows.extend(c.kept);
            tiles.push(c.tile);
        }
        let (counts, share) = self.counts(&rows, share);
        let tile = self.content_points(s, (lo, hi), (&rows, &counts, share), plants, tiles)?;
        // A vector of its own: collected in place, the kept rows would hold on to the
        // children's whole allocation until the parent is built.
        let mut kept = Vec::with_capacity(counts.iter().filter(|n| **n > 0).count());
        kept.extend(rows.iter().zip(&counts).filter(|(_, n)| **n > 0).map(|(r, _)| *r));
        Ok(Some(Built { tile, kept, share, total_points, plants }))
    }

    /// A species' randomly ordered point set and its points' side.
    fn set(&self, k: u16) -> (&[sylva_plants::lod_sets::LodPoint], f32) {
        let s = &self.scene.lod_sets[k as usize];
        if s.organ_points.is_empty() {
            (&s.stem_points, s.stem_point_size)
        } else {
            (&s.organ_points, s.organ_point_size)
        }
    }

    /// Each plant's points at `share` of its species' set (a plant whose share is a fraction
    /// of a point kept by its key), the share cut until they fit the tile's budget (a smaller
    /// share still gives a prefix of what the children show), and that share.
    fn counts(&self, rows: &[Row], mut share: f32) -> (Vec<usize>, f32) {
        let budget = self.options.points_per_tile;
        loop {
            let counts: Vec<usize> = rows
                .iter()
                .map(|r| {
                    let len = self.set(r.species).0.len();
                    let want = share * len as f32;
                    (want.floor() as usize + usize::from(r.key < want.fract())).min(len)
                })
                .collect();
            let n: usize = counts.iter().sum();
            if n <= budget {
                return (counts, share);
            }
            share *= budget as f32 / n as f32 * 0.999;
        }
    }

    /// Writes a leaf's GLB: its terrain patch and its plants instanced.
    fn content(&self, s: Square, lo: Vec2, hi: Vec2, rows: &[Row], children: Vec<Tile>) -> Result<Tile> {
        let (origin, patch, _, bounds) = self.tile_base(lo, hi, rows.iter());
        let mut meshes = vec![self.terrain_mesh(&patch, origin)];
        let instances = self.instances(rows, origin);
        let sets: Vec<&Instances> = instances.iter().flatten().filter(|i| !i.is_empty()).collect();
        self.instance_bytes.fetch_add(instance_bytes(&sets), Ordering::Relaxed);
        for (k, sets) in instances.iter().enumerate() {
            for (part, i) in sets.iter().enumerate() {
                if i.is_empty() {
                    continue;
                }
                let (uri, mesh) = &self.shared[k][part];
                meshes.push(SceneMesh {
                    name: &self.names[k][part],
                    mesh: MeshSource::Shared(mesh, uri),
                    translation: origin.to_array(),
                    instances: Some(i),
                    role: Parts::role(part),
                });
            }
        }
        self.write_tile(s, &meshes, rows.len() as u64, (bounds, 0.0), children)
    }

    /// Writes a coarser tile's GLB: its terrain patch and the points of `rows` (`counts` of
    /// each at `share`); its error is never below its children's (viewers refine top-down).
    fn content_points(
        &self,
        s: Square,
        (lo, hi): (Vec2, Vec2),
        (rows, counts, share): (&[Row], &[usize], f32),
        plants: u64,
        children: Vec<Tile>,
    ) -> Result<Tile> {
        let shown = rows.iter().zip(counts).filter(|(_, n)| **n > 0).map(|(r, _)| r);
        let (origin, patch, ground_error, bounds) = self.tile_base(lo, hi, shown);
        let mut meshes = vec![self.terrain_mesh(&patch, origin)];
        let (points, size) = self.points(rows, counts, share, origin);
        if !points.is_empty() {
            meshes.push(SceneMesh {
                name: "plants",
                mesh: MeshSource::Points(&points),
                translation: origin.to_array(),
                instances: None,
                role: None,
            });
        }
        let own = (size * self.error_per_metre).max(ground_error);
        let error = children.iter().map(|c| c.error * 1.001).fold(own, f32::max);
        self.write_tile(s, &meshes, plants, (bounds, error), children)
    }

    /// What a tile's GLB starts from: its origin (the rectangle's centre on the ground), its
    /// terrain patch, the patch's height error, and a box holding the patch and the `shown`
    /// plants.
    fn tile_base<'r>(
        &self,
        lo: Vec2,
        hi: Vec2,
        shown: impl Iterator<Item = &'r Row>,
    ) -> (Vec3, PlantModel, f32, (Vec3, Vec3)) {
        let centre = (lo + hi) * 0.5;
        let (patch, ground_error, (ylo, yhi)) = self.patch(lo, hi);
        let mut bounds = (Vec3::new(lo.x, ylo, lo.y), Vec3::new(hi.x, yhi, hi.y));
        for r in shown {
            bounds = (bounds.0.min(r.lo), bounds.1.max(r.hi));
        }
        (Vec3::new(centre.x, 0.0, centre.y), patch, ground_error, bounds)
    }

    /// Writes a tile's GLB, named after its square; gives the tile, its box grown to hold
    /// its children's.
    fn write_tile(
        &self,
        s: Square,
        meshes: &[SceneMesh],
        plants: u64,
        ((lo, hi), error): ((Vec3, Vec3), f32),
        children: Vec<Tile>,
    ) -> Result<Tile> {
        let name = format!("t{}_{}_{}.glb", s.level, s.x, s.z);
        let extras = json!({ "tile": [s.level, s.x, s.z], "plants": plants });
        self.write(&name, &scene_glb(meshes, extras, &name)?)?;
        self.tiles.fetch_add(1, Ordering::Relaxed);
        let (lo, hi) = children.iter().fold((lo, hi), |(a, b), c| (a.min(c.lo), b.max(c.hi)));
        Ok(Tile { lo, hi, error, uri: Some(name), children })
    }

    fn terrain_mesh<'m>(&self, patch: &'m PlantModel, origin: Vec3) -> SceneMesh<'m> {
        SceneMesh {
            name: "terrain",
            mesh: MeshSource::ModelTexturesBeside(patch, "ground"),
            translation: origin.to_array(),
            instances: None,
            role: Some("ground"),
        }
    }

    /// Each species' instances among `rows` (a set per part), relative to `origin`.
    fn instances(&self, rows: &[Row], origin: Vec3) -> Vec<Vec<Instances>> {
        let mut out: Vec<Vec<Instances>> = self.parts.iter().map(|p| vec![Instances::default(); p.count()]).collect();
        for r in rows {
            self.parts[r.species as usize].push(&r.t, origin, &mut out[r.species as usize]);
        }
        out
    }

    /// The first `counts` of each plant's point set; gives the points and the largest
    /// point's side (metres): a set cut to `share` stands for the whole with larger points.
    fn points(&self, rows: &[Row], counts: &[usize], share: f32, origin: Vec3) -> (PointCloud, f32) {
        let mut cloud = PointCloud::default();
        let mut largest = 0.0f32;
        for (r, &n) in rows.iter().zip(counts) {
            if n == 0 {
                continue;
            }
            let (points, size) = self.set(r.species);
            let side = size * r.t.mean_scale() / share.sqrt();
            largest = largest.max(side);
            let knee = self.scene.population.species[r.species as usize].form.knee;
            for p in &points[..n] {
                let at = r.t.place(origin, knee, Vec3::from(p.position), Vec3::ZERO, p.part != PartKind::Stem);
                cloud.push_srgb(at.to_array(), p.color, side);
            }
        }
        (cloud, largest)
    }

    /// The terrain over a rectangle as a model (local to its centre), the largest height
    /// error of its grid at the quads' centres, and its height range.
    fn patch(&self, lo: Vec2, hi: Vec2) -> (PlantModel, f32, (f32, f32)) {
        let terrain = &self.scene.terrain;
        let n = self.options.terrain_cells;
        let mesh = terrain.patch(lo, hi, n);
        let (mut ylo, mut yhi) = (f32::INFINITY, f32::NEG_INFINITY);
        for p in &mesh.positions {
            (ylo, yhi) = (ylo.min(p[1]), yhi.max(p[1]));
        }
        let step = (hi - lo) / n as f32;
        let v = |i: u32, j: u32| mesh.positions[(j * (n + 1) + i) as usize][1];
        let mut error = 0.0f32;
        for j in 0..n {
            for i in 0..n {
                let mid = lo + (Vec2::new(i as f32, j as f32) + 0.5) * step;
                let truth = terrain.height(mid.x, mid.y);
                let grid = (v(i, j) + v(i + 1, j) + v(i, j + 1) + v(i + 1, j + 1)) * 0.25;
                error = error.max((truth - grid).abs());
                (ylo, yhi) = (ylo.min(truth), yhi.max(truth));
            }
        }
        (super::ground_model(mesh, self.ground.clone()), error, (ylo, yhi))
    }
}

/// Writes the scene as a 3D Tiles 1.1 tileset into `dir`: `tileset.json`, a GLB per tile,
/// each species' mesh buffer and textures, and the ground texture.
/// With `stream`, the streamed sources' plants are loaded leaf by leaf besides the scene's
/// resident ones.
pub fn write_tileset(
    scene: &Scene,
    stream: Option<&Arc<StreamSources>>,
    dir: &Path,
    options: TileOptions,
) -> Result<TilesReport> {
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    let tiler = Tiler::new(scene, dir, options, stream)?;
    write_png(&scene.ground, &dir.join("ground_0.png"))?;
    let mut shared_bytes = 0;
    for (uri, mesh) in tiler.shared.iter().flatten() {
        tiler.write(uri, &mesh.bin)?;
        shared_bytes += mesh.bin.len() as u64;
        for (file, png) in &mesh.files {
            tiler.write(file, png)?;
            shared_bytes += png.len() as u64;
        }
    }
    let root = tiler.build(Square { level: 0, x: 0, z: 0 })?.context("the terrain has no extent to tile")?;
    let plants = root.plants;
    let root = root.tile;
    tiler.bar.finish_and_clear();
    let json_bytes = write_tileset_json(scene, dir, &root, tiler.side, plants)?;
    tiler.total_bytes.fetch_add(json_bytes, Ordering::Relaxed);
    Ok(TilesReport {
        tiles: tiler.tiles.load(Ordering::Relaxed),
        levels: tiler.levels,
        instances: tiler.instances.load(Ordering::Relaxed),
        instance_bytes: tiler.instance_bytes.load(Ordering::Relaxed),
        shared_bytes,
        total_bytes: tiler.total_bytes.load(Ordering::Relaxed),
    })
}
