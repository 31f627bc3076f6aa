//! Tree inventories: one row per plant (position, species, height; optionally base elevation,
//! crown diameter and rotation), from CSV exports with their own column names and delimiters,
//! or GeoJSON points. Rows stream to a callback; nothing is kept per row.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::Deserialize;

use crate::crs::SceneFrame;
use crate::geojson_io::read_geojson;

/// Largest inventory read, bytes (a few tens of millions of rows).
const MAX_CSV_BYTES: u64 = 8 << 30;

/// Column (or property) names of an inventory; unset ones take the default names.
#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
pub struct Columns {
    /// Easting (default `x`).
    pub x: Option<String>,
    /// Northing (default `y`).
    pub y: Option<String>,
    /// Species name (default `species`).
    pub species: Option<String>,
    /// Height, metres (default `height`).
    pub height: Option<String>,
    /// Base elevation, metres (default `z`; optional: the DEM's height otherwise).
    pub z: Option<String>,
    /// Crown diameter, metres (default `crown`; optional).
    pub crown: Option<String>,
    /// Rotation about the vertical, degrees (default `rotation`; optional).
    pub rotation: Option<String>,
}

impl Columns {
    fn names(&self) -> [(&str, String); 7] {
        let n = |o: &Option<String>, d: &str| o.clone().unwrap_or_else(|| d.to_string());
        [
            ("x", n(&self.x, "x")),
            ("y", n(&self.y, "y")),
            ("species", n(&self.species, "species")),
            ("height", n(&self.height, "height")),
            ("z", n(&self.z, "z")),
            ("crown", n(&self.crown, "crown")),
            ("rotation", n(&self.rotation, "rotation")),
        ]
    }
}

/// One inventory row in scene coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Row<'a> {
    /// Easting, northing.
    pub position: (f64, f64),
    /// Species name as written.
    pub species: &'a str,
    /// Height, metres.
    pub height: f64,
    /// Base elevation, if given.
    pub z: Option<f64>,
    /// Crown diameter, if given.
    pub crown: Option<f64>,
    /// Rotation about the vertical, degrees, if given.
    pub rotation: Option<f64>,
}

/// Where a row came from, for error messages: `line` in a CSV file, `feature` index in GeoJSON.
#[derive(Debug, Clone, Copy)]
pub enum RowAt {
    /// 1-based line of a CSV file.
    Line(u64),
    /// 0-based feature of a GeoJSON file.
    Feature(usize),
}

impl std::fmt::Display for RowAt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RowAt::Line(l) => write!(f, "line {l}"),
            RowAt::Feature(i) => write!(f, "feature {i}"),
        }
    }
}

fn number(s: &str, what: &str) -> Result<f64> {
    let v: f64 = s.trim().parse().with_context(|| format!("column `{what}`: `{}` is not a number", clip(s)))?;
    if !v.is_finite() {
        bail!("column `{what}`: {v} is not finite");
    }
    Ok(v)
}

fn clip(s: &str) -> String {
    if s.chars().count() > 40 { format!("{}…", s.chars().take(40).collect::<String>()) } else { s.to_string() }
}

/// Reads an inventory (CSV, or GeoJSON by the `.geojson`/`.json` extension) and hands each row
/// to `each`. Errors name the line (or feature) and column.
pub fn read_inventory(
    path: &Path,
    delimiter: u8,
    columns: &Columns,
    frame: &SceneFrame,
    mut each: impl FnMut(Row, RowAt) -> Result<()>,
) -> Result<u64> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if ext == "geojson" || ext == "json" {
        return read_points(path, columns, frame, each);
    }
    let reader = sylva_plants::files::open_limited(path, MAX_CSV_BYTES)?;
    let mut csv = csv::ReaderBuilder::new().delimiter(delimiter).flexible(false).from_reader(reader);
    let header = csv.headers().context("header")?.clone();
    let find = |name: &str| header.iter().position(|h| h.trim().trim_start_matches('\u{feff}') == name);
    let names = columns.names();
    let mut idx = [None; 7];
    for (k, (role, name)) in names.iter().enumerate() {
        idx[k] = find(name);
        if k < 4 && idx[k].is_none() {
            let have: Vec<&str> = header.iter().take(12).collect();
            bail!(
                "no column `{name}` for {role} (columns: {}); map it with columns = {{ {role} = \"…\" }}{}",
                have.join(", "),
                if header.len() == 1 && delimiter == b',' { ", or set delimiter = \";\"" } else { "" }
            );
        }
    }
    let mut record = csv::StringRecord::new();
    let mut rows = 0;
    loop {
        let line = csv.position().line() + 1;
        match csv.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(anyhow::anyhow!("line {line}: {e}")),
        }
        let line = record.position().map_or(line, |p| p.line());
        let at = RowAt::Line(line);
        let get = |k: usize| idx[k].and_then(|i| record.get(i)).filter(|s| !s.trim().is_empty());
        let opt = |k: usize| get(k).map(|s| number(s, &names[k].1)).transpose();
        let parse = || -> Result<Row> {
            let req = |k: usize| get(k).with_context(|| format!("column `{}` is empty", names[k].1));
            Ok(Row {
                position: (number(req(0)?, &names[0].1)?, number(req(1)?, &names[1].1)?),
                species: req(2)?.trim(),
                height: number(req(3)?, &names[3].1)?,
                z: opt(4)?,
                crown: opt(5)?,
                rotation: opt(6)?,
            })
        };
        let row = parse().with_context(|| format!("{at}"))?;
        each(row, at).with_context(|| format!("{at}"))?;
        rows += 1;
    }
    Ok(rows)
}

fn read_points(
    path: &Path,
    columns: &Columns,
    frame: &SceneFrame,
    mut each: impl FnMut(Row, RowAt) -> Result<()>,
) -> Result<u64> {
    let file = read_geojson(path, frame)?;
    let names = columns.names();
    let mut rows = 0;
    for (i, f) in file.collection.features.iter().enumerate() {
        let at = RowAt::Feature(i);
        let parse = || -> Result<Row> {
            let Some(geojson::GeometryValue::Point { coordinates }) = f.geometry.as_ref().map(|g| &g.value) else {
                bail!("not a Point");
            };
            let props = f.properties.as_ref().context("no properties")?;
            let num = |k: usize| -> Result<Option<f64>> {
                match props.get(&names[k].1) {
                    None | Some(serde_json::Value::Null) => Ok(None),
                    Some(serde_json::Value::Number(n)) => Ok(n.as_f64()),
                    Some(serde_json::Value::String(s)) => number(s, &names[k].1).map(Some),
                    Some(v) => bail!("property `{}`: {} is not a number", names[k].1, clip(&v.to_string())),
                }
            };
            let species = props
                .get(&names[2].1)
                .and_then(|v| v.as_str())
                .with_context(|| format!("property `{}` (a string) is missing", names[2].1))?;
            Ok(Row {
                position: file.place(frame, coordinates)?,
                species,
                height: num(3)?.with_context(|| format!("property `{}` is missing", names[3].1))?,
                z: num(4)?,
                crown: num(5)?,
                rotation: num(6)?,
            })
        };
        let row = parse().with_context(|| format!("{at}"))?;
        each(row, at).with_context(|| format!("{at}"))?;
        rows += 1;
    }
    Ok(rows)
}
