//! `sylva scene export --tiles DIR`: a planted landscape as a 3D Tiles 1.1 tileset. Tiles
//! form a quadtree over the terrain whose leaves are squares of `--tile-size` metres (the LOD
//! cell grid's): a leaf shows its plants with full polygons, each species' mesh instanced
//! (`EXT_mesh_gpu_instancing`) from one buffer and set of textures written once beside the
//! tiles; a coarser tile shows them as points (Deu02: each plant's randomly ordered point set
//! cut to a prefix, the same share for every plant of the tile, so a tile's points are a
//! prefix of each of its children's), and each tile its own patch of terrain. A viewer
//! refines (`REPLACE`) by the tiles' geometric errors, which are the sizes at which Sylva's LOD
//! would leave points for polygons, scaled to the customary 16-pixel screen-space error.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, Result};
use glam::{Vec2, Vec3};
use serde_json::json;
use sylva_plants::gltf_io::{Instances, MeshSource, PointCloud, SceneMesh, SharedMesh, scene_glb};
use sylva_plants::{PartKind, PlantModel};
use sylva_population::{SpeciesId, Transform};
use sylva_scene::Scene;

use super::parts::{Parts, species_parts};
use super::tile_tree::{Square, Tile, VIEWER_SSE_PX, position_key};
pub use super::tile_tree::{TileOptions, TilesReport};
use crate::output::{write_bytes, write_png};

/// A plant as the tiler sees it.
struct Row {
    t: Transform,
    species: u16,
    /// Fair random number in [0, 1) from the plant's position: which plants a tile that
    /// thins below one point a plant keeps.
    key: f32,
    /// World bounding box.
    lo: Vec3,
    hi: Vec3,
}

struct Tiler<'a> {
    scene: &'a Scene,
    rows: Vec<Row>,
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
    instance_bytes: AtomicU64,
    total_bytes: AtomicU64,
}

impl<'a> Tiler<'a> {
    fn new(scene: &'a Scene, dir: &Path, options: TileOptions) -> Result<Self> {
        anyhow::ensure!(
            options.leaf.is_finite() && (4.0..=4096.0).contains(&options.leaf),
            "--tile-size {}: 4..4096 m",
            options.leaf
        );
        anyhow::ensure!((1..=256).contains(&options.terrain_cells), "--tile-terrain-cells: 1..256");
        anyhow::ensure!((64..=4_000_000).contains(&options.points_per_tile), "--tile-points: 64..4000000");
        let half = scene.terrain.half_extent();
        let terrain = (scene.terrain.center - half, scene.terrain.center + half);
        let mut levels = 1;
        let mut side = options.leaf;
        while side < 2.0 * half.max_element() && levels < 16 {
            side *= 2.0;
            levels += 1;
        }
        let corner = scene.terrain.center - Vec2::splat(side * 0.5);
        let mut rows = Vec::with_capacity(scene.population.len());
        for (t, s) in scene.population.world.query::<(&Transform, &SpeciesId)>().iter() {
            let Some(info) = scene.population.species.get(s.0 as usize) else { continue };
            let w = info.world_sphere(t);
            let r = Vec3::splat(w.radius);
            rows.push(Row {
                t: *t,
                species: s.0,
                key: position_key(t.position),
                lo: (w.center - r).min(t.position),
                hi: w.center + r,
            });
        }
        let parts = species_parts(scene);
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
        let bar = indicatif::ProgressBar::new(rows.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{spinner} tiling [{bar:40}] {pos}/{len} plants, eta {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        Ok(Self {
            scene,
            rows,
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

    /// Writes the square's tile and those below it; `plants` index the rows standing in it.
    fn build(&self, s: Square, plants: Vec<u32>) -> Result<Option<Tile>> {
        let Some((lo, hi)) = self.rect(s) else { return Ok(None) };
        let leaf = s.level + 1 == self.levels;
        let mut children = Vec::new();
        if !leaf {
            let side = self.side / (1u32 << (s.level + 1)) as f32;
            let mut quarters: [Vec<u32>; 4] = Default::default();
            for &i in &plants {
                let p = self.rows[i as usize].t.position;
                let cx = ((p.x - self.corner.x) / side).floor() as i64 - 2 * s.x as i64;
                let cz = ((p.z - self.corner.y) / side).floor() as i64 - 2 * s.z as i64;
                quarters[(cx.clamp(0, 1) + 2 * cz.clamp(0, 1)) as usize].push(i);
            }
            let [q0, q1, q2, q3] = quarters;
            let sub = |k: u32| Square { level: s.level + 1, x: 2 * s.x + (k & 1), z: 2 * s.z + (k >> 1) };
            let ((a, b), (c, d)) = rayon::join(
                || rayon::join(|| self.build(sub(0), q0), || self.build(sub(1), q1)),
                || rayon::join(|| self.build(sub(2), q2), || self.build(sub(3), q3)),
            );
            children = [a?, b?, c?, d?].into_iter().flatten().collect();
        }
        let (tile, error) = self.content(s, lo, hi, &plants, leaf)?;
        if leaf {
            self.bar.inc(plants.len() as u64);
        }
        let mut tile = tile;
        for c in &children {
            tile.lo = tile.lo.min(c.lo);
            tile.hi = tile.hi.max(c.hi);
        }
        // A tile's error is never below its children's (viewers refine top-down).
        tile.error = children.iter().map(|c| c.error * 1.001).fold(error, f32::max);
        tile.children = children;
        Ok(Some(tile))
    }

    /// Writes one tile's GLB: its terrain patch and its plants (instanced in a leaf, points
    /// above); gives the tile without children and its own geometric error.
    fn content(&self, s: Square, lo: Vec2, hi: Vec2, plants: &[u32], leaf: bool) -> Result<(Tile, f32)> {
        let centre = (lo + hi) * 0.5;
        let origin = Vec3::new(centre.x, 0.0, centre.y);
        let (patch, ground_error, (ylo, yhi)) = self.patch(lo, hi);
        let mut bounds = (Vec3::new(lo.x, ylo, lo.y), Vec3::new(hi.x, yhi, hi.y));
        for &i in plants {
            let r = &self.rows[i as usize];
            bounds = (bounds.0.min(r.lo), bounds.1.max(r.hi));
        }
        let name = format!("t{}_{}_{}.glb", s.level, s.x, s.z);
        let mut meshes = vec![SceneMesh {
            name: "terrain",
            mesh: MeshSource::ModelTexturesBeside(&patch, "ground"),
            translation: origin.to_array(),
            instances: None,
            role: Some("ground"),
        }];
        let (instances, points, error);
        if leaf {
            instances = self.instances(plants, origin);
            for (k, rows) in instances.iter().enumerate() {
                for (part, i) in rows.iter().enumerate() {
                    if i.is_empty() {
                        continue;
                    }
                    let (uri, mesh) = &self.shared[k][part];
                    meshes.push(SceneMesh {
                        name: &self.names[k][part],
                        mesh: MeshSource::Shared(mesh, uri),
                        translation: origin.to_array(),
                        instances: Some(i),
                        role: (part > 0).then_some("crown"),
                    });
                    self.instance_bytes.fetch_add(i.len() as u64 * 40, Ordering::Relaxed);
                }
            }
            error = 0.0;
        } else {
            let (p, size) = self.points(plants, origin);
            points = p;
            if !points.is_empty() {
                meshes.push(SceneMesh {
                    name: "plants",
                    mesh: MeshSource::Points(&points),
                    translation: origin.to_array(),
                    instances: None,
                    role: None,
                });
            }
            error = (size * self.error_per_metre).max(ground_error);
        }
        let extras = json!({ "tile": [s.level, s.x, s.z], "plants": plants.len() });
        let glb = scene_glb(&meshes, extras, &name)?;
        self.write(&name, &glb)?;
        self.tiles.fetch_add(1, Ordering::Relaxed);
        Ok((Tile { lo: bounds.0, hi: bounds.1, error, uri: Some(name), children: Vec::new() }, error))
    }

    /// Each species' instances among `plants` (a set per part), relative to `origin`.
    fn instances(&self, plants: &[u32], origin: Vec3) -> Vec<Vec<Instances>> {
        let mut out: Vec<Vec<Instances>> = self.parts.iter().map(|p| vec![Instances::default(); p.count()]).collect();
        for &i in plants {
            let r = &self.rows[i as usize];
            self.parts[r.species as usize].push(&r.t, origin, &mut out[r.species as usize]);
        }
        out
    }

    /// The plants as points: every plant the same share of its species' randomly ordered
    /// set (at most the tile's budget in all), a plant whose share is a fraction of a point
    /// kept by its key; gives the points and the largest point's side (metres).
    fn points(&self, plants: &[u32], origin: Vec3) -> (PointCloud, f32) {
        let set = |k: u16| {
            let s = &self.scene.lod_sets[k as usize];
            if s.organ_points.is_empty() {
                (&s.stem_points, s.stem_point_size)
            } else {
                (&s.organ_points, s.organ_point_size)
            }
        };
        let total: f64 = plants.iter().map(|&i| set(self.rows[i as usize].species).0.len() as f64).sum();
        let budget = self.options.points_per_tile;
        let mut share = (budget as f64 / total.max(1.0)).min(1.0) as f32;
        // Plants kept for a fraction of a point can overshoot the budget: cut the share (a
        // smaller share still gives a prefix of what the children show) until it holds.
        let counts = loop {
            let counts: Vec<usize> = plants
                .iter()
                .map(|&i| {
                    let r = &self.rows[i as usize];
                    let len = set(r.species).0.len();
                    let want = share * len as f32;
                    (want.floor() as usize + usize::from(r.key < want.fract())).min(len)
                })
                .collect();
            let n: usize = counts.iter().sum();
            if n <= budget {
                break counts;
            }
            share *= budget as f32 / n as f32 * 0.999;
        };
        let mut cloud = PointCloud::default();
        let mut largest = 0.0f32;
        for (&i, &n) in plants.iter().zip(&counts) {
            if n == 0 {
                continue;
            }
            let r = &self.rows[i as usize];
            let (points, size) = set(r.species);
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
pub fn write_tileset(scene: &Scene, dir: &Path, options: TileOptions) -> Result<TilesReport> {
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    let tiler = Tiler::new(scene, dir, options)?;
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
    let all: Vec<u32> = (0..tiler.rows.len() as u32).collect();
    let root = tiler.build(Square { level: 0, x: 0, z: 0 }, all)?.context("the terrain has no extent to tile")?;
    tiler.bar.finish_and_clear();
    let mut root_json = root.json();
    root_json["refine"] = json!("REPLACE");
    let mut asset_extras = json!({
        "crs": scene.frame.crs,
        "origin": [scene.frame.origin.0, scene.frame.origin.1],
        "plants": tiler.rows.len(),
        "heights": "the scene's heights taken as ellipsoidal (no geoid model is applied)",
        "species": scene.species.iter().map(|s| s.name.clone()).collect::<Vec<_>>(),
    });
    match scene.frame.placement() {
        Ok(p) => {
            root_json["transform"] = json!(p.to_ecef.to_vec());
            asset_extras["lon_lat"] = json!([p.lon_lat.0, p.lon_lat.1]);
            asset_extras["convergence_deg"] = json!(p.convergence_deg);
            asset_extras["scale_factor"] = json!(p.scale_factor);
        }
        Err(e) => {
            eprintln!("note: {e:#}; the tileset stays in local metres (no root transform)");
        }
    }
    let tileset = json!({
        "asset": { "version": "1.1", "generator": "sylva", "extras": asset_extras },
        "geometricError": (root.error * 2.0).max(tiler.side),
        "root": root_json,
    });
    tiler.write("tileset.json", &serde_json::to_vec_pretty(&tileset)?)?;
    Ok(TilesReport {
        tiles: tiler.tiles.load(Ordering::Relaxed),
        levels: tiler.levels,
        instances: tiler.rows.len() as u64,
        instance_bytes: tiler.instance_bytes.load(Ordering::Relaxed),
        shared_bytes,
        total_bytes: tiler.total_bytes.load(Ordering::Relaxed),
    })
}
