//! The scene file's sections as serde reads them: raw values, checked and typed by the
//! section modules (`terrain.rs`, `species.rs`, `camera.rs`, `sources.rs`).

use std::collections::HashMap;
use std::path::PathBuf;

use serde::Deserialize;
use sylva_plants::Falloff;

use crate::inventory::{Columns, Nodata};

/// The whole file.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct SceneFile {
    pub(super) crs: Option<String>,
    pub(super) seed: Option<u64>,
    pub(super) plants: Option<usize>,
    pub(super) terrain: TerrainSpec,
    #[serde(default)]
    pub(super) cells: Option<CellSpec>,
    pub(super) sun: Option<SunSpec>,
    #[serde(default)]
    pub(super) species: Vec<SpeciesSpec>,
    pub(super) camera: Option<CameraSpec>,
    #[serde(default)]
    pub(super) inventory: Vec<InventorySpec>,
    #[serde(default)]
    pub(super) area: Vec<AreaSpec>,
    /// `[ground]`: the cover over the whole terrain.
    pub(super) ground: Option<GroundToml>,
    /// `[[cover]]`: cover types of this scene (besides the built-in ones).
    #[serde(default)]
    pub(super) cover: Vec<CoverSpec>,
    /// `[shadows]`: the sun's shadow cascades.
    pub(super) shadows: Option<ShadowsSpec>,
    /// `[stream]`: when and by which cells the sources stream.
    pub(super) stream: Option<StreamSpec>,
    /// `[atmosphere]`: the air of the physical sky.
    pub(super) atmosphere: Option<super::air::AirSpec>,
    pub(super) time: Option<TimeSpec>,
    pub(super) season: Option<SeasonSpec>,
    /// `[wind]`: the wind the plants and the meadow move in.
    pub(super) wind: Option<WindSpec>,
}

/// `[wind]`: mean speed (m/s), where it blows from (degrees from north), gustiness (0..1).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct WindSpec {
    pub(super) speed: f32,
    pub(super) direction: Option<f32>,
    pub(super) gustiness: Option<f32>,
}

/// `[stream]`: source plants past which the scene streams, and the cells' side.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct StreamSpec {
    pub(super) budget: Option<u64>,
    pub(super) cell: Option<f64>,
    pub(super) reach: Option<f64>,
    pub(super) far: Option<f64>,
}

/// `[shadows]`: how the sun's shadow maps cover the view.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct ShadowsSpec {
    pub(super) cascades: Option<u32>,
    pub(super) first_far: Option<f32>,
    pub(super) max_distance: Option<f32>,
    pub(super) overlap: Option<f32>,
    pub(super) map_size: Option<u32>,
}

/// `[ground]`: which cover grows where nothing else says.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct GroundToml {
    pub(super) cover: Option<String>,
    /// A GeoTIFF of land-cover class codes, relative to the scene file.
    pub(super) landcover: Option<PathBuf>,
    /// Class code → cover name.
    pub(super) classes: Option<HashMap<String, String>>,
}

/// `[[cover]]`: a cover type, starting from a built-in one (`base`, default `meadow`).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct CoverSpec {
    pub(super) name: String,
    pub(super) base: Option<String>,
    pub(super) density: Option<f32>,
    pub(super) height: Option<Vec<f32>>,
    pub(super) width: Option<f32>,
    pub(super) bend: Option<f32>,
    /// sRGB, 0–255.
    pub(super) base_color: Option<Vec<f32>>,
    pub(super) tip_color: Option<Vec<f32>>,
    pub(super) color_variation: Option<f32>,
    pub(super) clumping: Option<f32>,
    pub(super) row_spacing: Option<f32>,
}

/// `[terrain]`: hills of a size and relief, or a heightmap.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct TerrainSpec {
    pub(super) size: Option<f32>,
    pub(super) relief: Option<f32>,
    /// A GeoTIFF or greyscale PNG, relative to the scene file.
    pub(super) heightmap: Option<PathBuf>,
    pub(super) origin: Option<Vec<f64>>,
    pub(super) pixel_size: Option<f64>,
    pub(super) height_scale: Option<f64>,
    pub(super) height_offset: Option<f64>,
}

/// `[cells]`: the LOD cells' side.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct CellSpec {
    pub(super) size: f32,
}

/// `[sun]`: azimuth and elevation in degrees.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct SunSpec {
    pub(super) azimuth: Option<f32>,
    pub(super) elevation: Option<f32>,
    /// A date (`YYYY-MM-DD` or `YYYY-MM-DDTHH:MM[:SS][±HH:MM]`) instead of the two angles.
    pub(super) date: Option<String>,
    /// The zone of dates without an offset (IANA name, UTC or ±HH:MM).
    pub(super) timezone: Option<String>,
    /// The place of a scene without a CRS, degrees.
    pub(super) latitude: Option<f64>,
    pub(super) longitude: Option<f64>,
}

/// `[[species]]`: a built-in species or a glTF model, with its share, scale and optics.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct SpeciesSpec {
    /// The name inventories and areas use (default: the builtin name or the model's stem).
    pub(super) name: Option<String>,
    /// A built-in species name…
    pub(super) builtin: Option<String>,
    /// …or a glTF file, relative to the scene file.
    pub(super) model: Option<PathBuf>,
    pub(super) density: Option<f32>,
    pub(super) scale: Option<Vec<f32>>,
    pub(super) falloff: Option<Falloff>,
    pub(super) translucency: Option<f32>,
    /// Materials given a part by name (`"Blatt" = "leaf"`), for models whose names say nothing.
    #[serde(default)]
    pub(super) parts: HashMap<String, String>,
    /// Translucency per part (`leaf = 0.4`), overriding `translucency` for that part.
    #[serde(default)]
    pub(super) part_translucency: HashMap<String, f32>,
    /// Where the model is planted from: `origin` (its own origin, the default) or `base`
    /// (the centre of its bounding box's lowest face).
    pub(super) anchor: Option<String>,
    /// Its leaves' year: a built-in species' name (`"beech"`), `"evergreen"`, or the days.
    pub(super) phenology: Option<PhenologySpec>,
    /// The growth curves of a built-in species (`"beech"`) for a model file's trees.
    pub(super) growth: Option<String>,
}

/// `phenology` of a `[[species]]` entry.
#[derive(Deserialize, Debug)]
#[serde(untagged)]
pub(super) enum PhenologySpec {
    /// A built-in species' phenology, or `evergreen`.
    Named(String),
    /// Deciduous, with its days of the year and autumn colours.
    Days(LeafDaysSpec),
}

/// A deciduous species' days of the year and its autumn colour range (sRGB).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct LeafDaysSpec {
    pub(super) leaf_out: Option<f32>,
    pub(super) full_leaf: Option<f32>,
    /// Growing degree days (`[season] temperatures`) at which leaf-out begins, instead of a day.
    pub(super) leaf_out_gdd: Option<f64>,
    /// …and at which the crown is in full leaf.
    pub(super) full_leaf_gdd: Option<f64>,
    pub(super) colouring: f32,
    pub(super) coloured: f32,
    pub(super) leaf_fall: f32,
    pub(super) autumn: Option<[[u8; 3]; 2]>,
    pub(super) spread_days: Option<f32>,
}

/// `[camera]`: the walk and the eye height.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct CameraSpec {
    pub(super) eye_height: Option<f32>,
    /// Ground keys (east, north) in scene coordinates…
    pub(super) keys: Option<Vec<Vec<f64>>>,
    /// …or a GeoJSON LineString.
    pub(super) path: Option<PathBuf>,
    pub(super) closed: Option<bool>,
    /// Metres either side of the walk kept free of scattered and area plants (0: none).
    pub(super) clearance: Option<f32>,
    /// A strip of this cover along the walk (a mown path).
    pub(super) path_cover: Option<String>,
    /// The strip's width, metres (default 2).
    pub(super) path_cover_width: Option<f32>,
}

/// `[[inventory]]`: a CSV, GeoJSON, GeoPackage, Shapefile or glTF file of plants.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct InventorySpec {
    pub(super) file: PathBuf,
    pub(super) delimiter: Option<String>,
    #[serde(default)]
    pub(super) columns: Columns,
    pub(super) unknown_species: Option<String>,
    pub(super) outside: Option<String>,
    /// Cells meaning "not given": a value, a list, or per column role.
    pub(super) nodata: Option<Nodata>,
    /// Rows whose required column is empty or nodata: `error` or `skip`.
    pub(super) missing: Option<String>,
    /// Decimal separator of the CSV's numbers: `.` or `,`.
    pub(super) decimal: Option<String>,
    /// Unit of the `dbh` column: `cm` (default) or `m`.
    pub(super) dbh_unit: Option<String>,
    /// The layer of a GeoPackage (default: its only feature layer).
    pub(super) layer: Option<String>,
    /// `EPSG:nnnn` of the file's coordinates, where the file does not say (or says wrong).
    pub(super) crs: Option<String>,
    /// The year its trees were measured (their heights, crowns and DBH).
    pub(super) surveyed: Option<f64>,
}

/// `[season]`: a year of daily mean temperatures for species' degree-day thresholds.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct SeasonSpec {
    /// CSV with columns `date` and `temperature` (°C), relative to the scene file.
    pub(super) temperatures: PathBuf,
    /// Base temperature of the degree days, °C (default 5).
    pub(super) base: Option<f64>,
}

/// `[time]`: the year the landscape is drawn in.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct TimeSpec {
    pub(super) year: Option<f64>,
}

/// `[[area]]`: a GeoJSON, GeoPackage or Shapefile file of vegetation polygons.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct AreaSpec {
    pub(super) file: PathBuf,
    /// The layer of a GeoPackage (default: its only feature layer).
    pub(super) layer: Option<String>,
    /// `EPSG:nnnn` of the file's coordinates, where the file does not say.
    pub(super) crs: Option<String>,
    pub(super) seed: Option<u64>,
    /// The cover of its stands that have no `cover` property.
    pub(super) cover: Option<String>,
}
