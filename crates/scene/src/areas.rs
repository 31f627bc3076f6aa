//! Vegetation areas: (Multi)Polygons of GeoJSON, GeoPackage or Shapefile with a density (plants per hectare), a species
//! mix and optionally a minimum spacing and a height range, filled from a tileable blue-noise
//! pattern (Poisson-disk) inside the polygon, holes respected, deterministic per seed and
//! the same whichever rectangle of it is filled first.

use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use geo::{Area, BoundingRect, Coord, LineString, MultiPolygon, Polygon};

use crate::crs::SceneFrame;
use crate::geojson_io::read_geojson;
use crate::vector::{LayerOptions, Placed, VectorLayer, find_field};

/// One vegetation area, in scene coordinates.
#[derive(Debug, Clone)]
pub struct Stand {
    /// The `name` property, or `feature N`.
    pub name: String,
    /// The area's outline(s), holes included.
    pub shape: MultiPolygon<f64>,
    /// Plants per hectare.
    pub density: f64,
    /// Species names and their shares (normalised to 1).
    pub mix: Vec<(String, f64)>,
    /// Smallest distance between two plants, metres.
    pub min_spacing: Option<f64>,
    /// Height range, metres (`None`: the species' scale range).
    pub height: Option<(f64, f64)>,
    /// The `cover` property: the ground cover growing in it (`None`: the area's or the
    /// scene's).
    pub cover: Option<String>,
}

impl Stand {
    /// Area, m².
    pub fn area(&self) -> f64 {
        self.shape.unsigned_area()
    }

    /// Plants asked for: density × area.
    pub fn target(&self) -> usize {
        (self.density * self.area() / 10_000.0).round() as usize
    }
}

fn ring(frame: &SceneFrame, file: &crate::geojson_io::GeoFile, r: &[geojson::Position]) -> Result<LineString<f64>> {
    ensure!(r.len() >= 4, "a ring of {} positions (4 or more close a polygon)", r.len());
    let pts: Result<Vec<Coord<f64>>> = r.iter().map(|p| file.place(frame, p).map(|(x, y)| Coord { x, y })).collect();
    Ok(LineString::new(pts?))
}

/// Properties a stand reads (from GeoJSON properties, or a layer's fields of these names).
const STAND_PROPERTIES: [&str; 6] = ["name", "density", "species", "min_spacing", "height", "cover"];

/// Reads the stands of a GeoJSON file, or of a GeoPackage or Shapefile polygon layer (the
/// layer `layer` names, or the file's only one).
pub fn read_areas(path: &Path, layer: &LayerOptions, frame: &SceneFrame) -> Result<Vec<Stand>> {
    if crate::vector::is_vector_file(path) {
        return read_layer_areas(path, layer, frame);
    }
    let file = read_geojson(path, frame)?;
    let mut stands = Vec::new();
    for (i, f) in file.collection.features.iter().enumerate() {
        let parse = || -> Result<Stand> {
            let polys: Vec<&Vec<Vec<geojson::Position>>> = match f.geometry.as_ref().map(|g| &g.value) {
                Some(geojson::GeometryValue::Polygon { coordinates }) => vec![coordinates],
                Some(geojson::GeometryValue::MultiPolygon { coordinates }) => coordinates.iter().collect(),
                _ => bail!("not a Polygon or MultiPolygon"),
            };
            let mut shape = Vec::new();
            for rings in polys {
                let (outer, holes) = rings.split_first().context("a polygon without rings")?;
                let holes: Result<Vec<_>> = holes.iter().map(|h| ring(frame, &file, h)).collect();
                shape.push(Polygon::new(ring(frame, &file, outer)?, holes?));
            }
            let props = f.properties.as_ref().context("no properties")?;
            stand_of(MultiPolygon::new(shape), props, || format!("feature {i}"))
        };
        stands.push(parse().with_context(|| format!("feature {i}"))?);
    }
    Ok(stands)
}

/// The stands of a GIS polygon layer: its fields named as GeoJSON's properties are (JSON text
/// fields, as OGR writes a species mix, read as JSON).
fn read_layer_areas(path: &Path, options: &LayerOptions, frame: &SceneFrame) -> Result<Vec<Stand>> {
    let mut layer = VectorLayer::open(path, options, frame)?;
    let fields = layer.fields().to_vec();
    let found: Vec<(&str, usize)> =
        STAND_PROPERTIES.iter().filter_map(|p| find_field(&fields, p).map(|k| (*p, k))).collect();
    let wanted: Vec<usize> = found.iter().map(|f| f.1).collect();
    let label = layer.id_label();
    let mut stands = Vec::new();
    layer.features(&wanted, &mut |id, placed, values| {
        let at = format!("{label} {id}");
        let shape = match placed.map_err(|e| e.context(at.clone()))? {
            Placed::Polygons(m) => m,
            Placed::Point(..) => bail!("{at}: a point, not a polygon (points belong in an [[inventory]])"),
            Placed::Other(kind) => bail!("{at}: {kind}, not a polygon"),
        };
        let props: serde_json::Map<String, serde_json::Value> =
            found.iter().zip(values).map(|((name, _), v)| (name.to_string(), v.json())).collect();
        stands.push(stand_of(shape, &props, || at.clone()).with_context(|| at.clone())?);
        Ok(())
    })?;
    Ok(stands)
}

/// A stand from its outline and properties; `unnamed` names it when it has no `name`.
fn stand_of(
    shape: MultiPolygon<f64>,
    props: &serde_json::Map<String, serde_json::Value>,
    unnamed: impl Fn() -> String,
) -> Result<Stand> {
    crate::polygons::check_valid(&shape)?;
    let density = match props.get("density") {
        None | Some(serde_json::Value::Null) => bail!("property `density` (plants per hectare) is missing"),
        Some(v) => v
            .as_f64()
            .with_context(|| format!("property `density`: {} must be a number (plants per hectare)", clip_json(v)))?,
    };
    ensure!(
        density.is_finite() && density > 0.0 && density <= 1e6,
        "density {density}: must lie in 0..1,000,000 per hectare"
    );
    let mix = props
        .get("species")
        .and_then(|v| v.as_object())
        .context("property `species` must be a mix like {\"oak\": 0.7, \"hazel\": 0.3}")?;
    let mut shares = Vec::new();
    for (name, w) in mix {
        let w = w
            .as_f64()
            .filter(|w| w.is_finite() && *w >= 0.0)
            .with_context(|| format!("species share of `{name}` must be a number ≥ 0"))?;
        shares.push((name.clone(), w));
    }
    let total: f64 = shares.iter().map(|s| s.1).sum();
    ensure!(total > 0.0, "the species shares add up to 0");
    for s in &mut shares {
        s.1 /= total;
    }
    let min_spacing = match props.get("min_spacing") {
        None | Some(serde_json::Value::Null) => None,
        Some(v) => {
            let s = v
                .as_f64()
                .filter(|s| s.is_finite() && *s > 0.01 && *s < 1000.0)
                .context("min_spacing must lie in 0.01..1000 m")?;
            Some(s)
        }
    };
    let height = match props.get("height") {
        None | Some(serde_json::Value::Null) => None,
        Some(v) => {
            let a = v.as_array().filter(|a| a.len() == 2).context("height must be a range [low, high] in metres")?;
            let (lo, hi) = (a[0].as_f64().unwrap_or(f64::NAN), a[1].as_f64().unwrap_or(f64::NAN));
            ensure!(
                lo > 0.0 && hi >= lo && hi.is_finite(),
                "height [{lo}, {hi}]: not an increasing range of positive metres"
            );
            Some((lo, hi))
        }
    };
    let name = props.get("name").and_then(|v| v.as_str()).map_or_else(unnamed, |s| s.to_string());
    let cover = match props.get("cover") {
        None | Some(serde_json::Value::Null) => None,
        Some(v) => Some(v.as_str().context("cover must be a cover type's name (a string)")?.to_string()),
    };
    Ok(Stand { name, shape, density, mix: shares, min_spacing, height, cover })
}

/// A JSON value as messages show it, cut to 40 characters.
fn clip_json(v: &serde_json::Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 40 { format!("{}…", s.chars().take(40).collect::<String>()) } else { s }
}

/// One plant position of a stand's fill, with the key its species, size and turn are drawn
/// from (so a plant is the same whichever rectangle made it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FillPoint {
    /// Easting, scene CRS.
    pub east: f64,
    /// Northing, scene CRS.
    pub north: f64,
    /// The pattern point's key under the stand's seed.
    pub key: u64,
}

/// A stand ready to be filled rectangle by rectangle: the blue-noise pattern
/// ([`crate::blue_noise`]) scaled to the stand's spacing, each point kept by its key with the
/// share that gives the stand's density. Points are anchored to the scene CRS's origin, not
/// to the stand, so rectangles filled alone, in any order, add up to the whole stand's fill,
/// with the spacing held across their borders.
pub struct StandFill {
    inside: crate::polygons::Inside,
    bounds: Option<geo::Rect<f64>>,
    parts: Vec<Option<geo::Rect<f64>>>,
    spacing: f64,
    keep: f64,
    seed: u64,
}

impl StandFill {
    /// Prepares `stand` under `seed`: spacing `min_spacing` (by default 0.6/√density, at
    /// which the pattern holds about twice the plants asked for), and the share kept.
    pub fn new(stand: &Stand, seed: u64) -> StandFill {
        let per_m2 = stand.density / 10_000.0;
        let spacing = stand.min_spacing.unwrap_or(0.6 / per_m2.sqrt());
        let available = crate::blue_noise::pattern_density() / (spacing * spacing);
        StandFill {
            inside: crate::polygons::Inside::new(&stand.shape),
            bounds: stand.shape.bounding_rect(),
            parts: stand.shape.0.iter().map(BoundingRect::bounding_rect).collect(),
            spacing,
            keep: (per_m2 / available).min(1.0),
            seed,
        }
    }

    /// The stand's bounding rectangle (`None`: empty).
    pub fn bounds(&self) -> Option<geo::Rect<f64>> {
        self.bounds
    }

    /// Appends the stand's points in the half-open rectangle [min, max) (scene CRS), at most
    /// `limit` in all in `out`.
    pub fn fill_rect(&self, rect: geo::Rect<f64>, out: &mut Vec<FillPoint>, limit: usize) -> Result<()> {
        let Some(b) = self.bounds else { return Ok(()) };
        let (x0, y0) = (rect.min().x.max(b.min().x), rect.min().y.max(b.min().y));
        let (x1, y1) = (rect.max().x.min(b.max().x + 1e-9), rect.max().y.min(b.max().y + 1e-9));
        if x0 >= x1 || y0 >= y1 {
            return Ok(());
        }
        let side = crate::blue_noise::TILE * self.spacing;
        let tiles = |lo: f64, hi: f64| ((lo / side).floor() as i64, (hi / side).floor() as i64);
        let ((tx0, tx1), (ty0, ty1)) = (tiles(x0, x1), tiles(y0, y1));
        ensure!(
            ((tx1 - tx0 + 1) as u128) * ((ty1 - ty0 + 1) as u128) <= 1 << 24,
            "{} × {} pattern tiles (the spacing is too small for the area)",
            tx1 - tx0 + 1,
            ty1 - ty0 + 1
        );
        let pattern = crate::blue_noise::pattern();
        for ty in ty0..=ty1 {
            for tx in tx0..=tx1 {
                let (ox, oy) = (tx as f64 * side, ty as f64 * side);
                for (k, q) in pattern.iter().enumerate() {
                    let (e, n) = (ox + q.0 * self.spacing, oy + q.1 * self.spacing);
                    if e < x0 || e >= x1 || n < y0 || n >= y1 {
                        continue;
                    }
                    let key = crate::blue_noise::point_key(self.seed, (tx, ty), k);
                    if crate::blue_noise::unit(key) >= self.keep {
                        continue;
                    }
                    let inside = self.parts.iter().enumerate().any(|(part, r)| {
                        r.is_some_and(|r| e >= r.min().x && e <= r.max().x && n >= r.min().y && n <= r.max().y)
                            && self.inside.part_contains(part, e, n)
                    });
                    if inside {
                        ensure!(out.len() < limit, "more than {limit} plants");
                        out.push(FillPoint { east: e, north: n, key });
                    }
                }
            }
        }
        Ok(())
    }
}

/// Every plant position of a stand (see [`StandFill`]): about `target()` of them, fewer only
/// where the spacing cannot hold that many. At most `limit`.
pub fn fill(stand: &Stand, seed: u64, limit: usize) -> Result<Vec<FillPoint>> {
    let target = stand.target();
    ensure!(target <= limit, "{}: {target} plants over the limit of {limit}", stand.name);
    let f = StandFill::new(stand, seed);
    let mut out = Vec::new();
    if let Some(b) = f.bounds() {
        // Half-open: widen the far edges so points on them count.
        let far =
            geo::Coord { x: b.max().x + 1e-6 * (1.0 + b.max().x.abs()), y: b.max().y + 1e-6 * (1.0 + b.max().y.abs()) };
        f.fill_rect(geo::Rect::new(b.min(), far), &mut out, limit).with_context(|| stand.name.clone())?;
    }
    Ok(out)
}
