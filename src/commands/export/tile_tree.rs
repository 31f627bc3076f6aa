//! The tileset's quadtree: its options, its squares, and tiles as 3D Tiles JSON.

use glam::Vec3;
use serde::ser::{Serialize, SerializeMap, SerializeSeq, Serializer};
use serde_json::{Value, json};

use crate::output::ReplacingFile;

/// How a tileset is cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TileOptions {
    /// Side of a leaf tile, metres.
    pub leaf: f32,
    /// Most points in a coarser tile.
    pub points_per_tile: usize,
    /// Quads of a tile's terrain patch a side.
    pub terrain_cells: u32,
}

impl Default for TileOptions {
    fn default() -> Self {
        Self { leaf: 64.0, points_per_tile: 32_768, terrain_cells: 16 }
    }
}

/// The screen-space error, in pixels, that 3D Tiles viewers refine at by default.
pub(super) const VIEWER_SSE_PX: f32 = 16.0;

/// What a tileset export wrote.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TilesReport {
    /// Tiles with content.
    pub tiles: u64,
    /// Levels of the quadtree (the root is one).
    pub levels: u32,
    /// Plants instanced in leaf tiles.
    pub instances: u64,
    /// Bytes of the instance accessors (translation, rotation, scale).
    pub instance_bytes: u64,
    /// Bytes of the shared meshes and textures.
    pub shared_bytes: u64,
    /// Bytes of every file written.
    pub total_bytes: u64,
}

/// A written tile: its bounding box (world), geometric error, content and children.
pub(super) struct Tile {
    pub(super) lo: Vec3,
    pub(super) hi: Vec3,
    pub(super) error: f32,
    pub(super) uri: Option<String>,
    pub(super) children: Vec<Tile>,
}

impl Tile {
    /// The tile's bounding box in the tileset frame (east, north, up): world (x, y, z) =
    /// (east, up, south), as glTF's y-up content is turned to 3D Tiles' z-up.
    fn bounding_box(&self) -> [f32; 12] {
        let c = (self.lo + self.hi) * 0.5;
        let h = ((self.hi - self.lo) * 0.5).max(Vec3::splat(0.01));
        [c.x, -c.z, c.y, h.x, 0.0, 0.0, 0.0, h.z, 0.0, 0.0, 0.0, h.y]
    }
}

/// A tile as 3D Tiles JSON, with `extra` members (the root's refinement and transform),
/// serialized as it is written: a tileset of 60,000 tiles as a JSON value tree would take
/// hundreds of megabytes.
pub(super) struct TileJson<'a> {
    pub(super) tile: &'a Tile,
    pub(super) extra: Vec<(&'static str, Value)>,
}

impl Serialize for TileJson<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let t = self.tile;
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("boundingVolume", &json!({ "box": t.bounding_box() }))?;
        m.serialize_entry("geometricError", &t.error)?;
        if let Some(u) = &t.uri {
            m.serialize_entry("content", &json!({ "uri": u }))?;
        }
        for (k, v) in &self.extra {
            m.serialize_entry(k, v)?;
        }
        if !t.children.is_empty() {
            m.serialize_entry("children", &Children(&t.children))?;
        }
        m.end()
    }
}

struct Children<'a>(&'a [Tile]);

impl Serialize for Children<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for tile in self.0 {
            seq.serialize_element(&TileJson { tile, extra: Vec::new() })?;
        }
        seq.end()
    }
}

/// `tileset.json`.
#[derive(serde::Serialize)]
pub(super) struct TilesetJson<'a> {
    pub(super) asset: Value,
    #[serde(rename = "geometricError")]
    pub(super) geometric_error: f32,
    pub(super) root: TileJson<'a>,
}

/// A square of the quadtree: level (0 the root), column and row.
#[derive(Debug, Clone, Copy)]
pub(super) struct Square {
    pub(super) level: u32,
    pub(super) x: u32,
    pub(super) z: u32,
}

/// A stable random number in [0, 1) from a plant's position bits.
pub(super) fn position_key(p: Vec3) -> f32 {
    let mut h = (p.x.to_bits() as u64) << 32 | p.z.to_bits() as u64;
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    h ^= h >> 33;
    (h >> 40) as f32 / (1u64 << 24) as f32
}

/// Writes `tileset.json` for the tree under `root` into `dir`: the root's refinement, the
/// scene's place on the Earth (its root transform, where the CRS allows one) and what it
/// holds. Returns the file's bytes.
pub(super) fn write_tileset_json(
    scene: &sylva_scene::Scene,
    dir: &std::path::Path,
    root: &Tile,
    side: f32,
    plants: u64,
) -> anyhow::Result<u64> {
    use anyhow::Context;

    let mut extra = vec![("refine", json!("REPLACE"))];
    let mut asset_extras = json!({
        "crs": scene.frame.crs,
        "origin": [scene.frame.origin.0, scene.frame.origin.1],
        "plants": plants,
        "heights": "the scene's heights taken as ellipsoidal (no geoid model is applied)",
        "species": scene.species.iter().map(|s| s.name.clone()).collect::<Vec<_>>(),
    });
    match scene.frame.placement() {
        Ok(p) => {
            extra.push(("transform", json!(p.to_ecef.to_vec())));
            asset_extras["lon_lat"] = json!([p.lon_lat.0, p.lon_lat.1]);
            asset_extras["convergence_deg"] = json!(p.convergence_deg);
            asset_extras["scale_factor"] = json!(p.scale_factor);
        }
        Err(e) => {
            eprintln!("note: {e:#}; the tileset stays in local metres (no root transform)");
        }
    }
    let tileset = TilesetJson {
        asset: json!({ "version": "1.1", "generator": "sylva", "extras": asset_extras }),
        geometric_error: (root.error * 2.0).max(side),
        root: TileJson { tile: root, extra },
    };
    // Compact and streamed to the file: a large tileset's JSON is tens of megabytes.
    let path = dir.join("tileset.json");
    let mut file = std::io::BufWriter::new(ReplacingFile::create(&path)?);
    serde_json::to_writer(&mut file, &tileset).with_context(|| path.display().to_string())?;
    let mut file = file.into_inner().map_err(|e| e.into_error()).with_context(|| path.display().to_string())?;
    let bytes = file.file().metadata().map_or(0, |m| m.len());
    file.commit()?;
    Ok(bytes)
}
