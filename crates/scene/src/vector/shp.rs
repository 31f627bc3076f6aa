//! ESRI Shapefiles: shapes from the `.shp` (the shapefile crate), attributes from the `.dbf`
//! (dbase), the CRS from the `.prj` (matched to an EPSG code), read in step record by record.
//! Each record's declared sizes are checked against the file before the crate reads it, so
//! that counts past the record (or negative ones) are an error, not an allocation or a panic.

use std::fs::File;
use std::io::{BufReader, Cursor, Read};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use geo::MultiPolygon;
use shapefile::{ReadableShape, Shape};

use super::{EachFeature, LayerOptions, Placed, Value, prj};
use crate::crs::{Reprojection, SceneFrame, epsg_code};

/// Largest `.prj` read, bytes.
const MAX_PRJ_BYTES: u64 = 64 << 10;

/// Largest shape record read, bytes.
const MAX_RECORD_BYTES: usize = 64 << 20;

/// An open Shapefile.
pub(super) struct ShpLayer {
    shp: BufReader<File>,
    /// Bytes of the `.shp` after its 100-byte header.
    shp_left: u64,
    dbf: dbase::Reader<BufReader<File>>,
    /// The `.shp` and `.dbf`, reopened for each read after the first.
    paths: (PathBuf, PathBuf),
    /// Whether a read has gone through the files (the next starts them again).
    read: bool,
    name: String,
    fields: Vec<String>,
    reprojection: Reprojection,
}

fn sibling(path: &Path, ext: &str) -> Option<PathBuf> {
    // `.dbf` or `.DBF`, as the `.shp` is written.
    [ext.to_string(), ext.to_ascii_uppercase()].into_iter().map(|e| path.with_extension(e)).find(|p| p.exists())
}

impl ShpLayer {
    pub(super) fn open(path: &Path, options: &LayerOptions, frame: &SceneFrame) -> Result<Self> {
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        if let Some(l) = &options.layer
            && *l != name
        {
            bail!("a Shapefile holds one layer, {name:?}, not {l:?}");
        }
        let file = File::open(path).with_context(|| format!("{}", path.display()))?;
        let len = file.metadata()?.len();
        let mut shp = BufReader::new(file);
        shapefile::header::Header::read_from(&mut shp).map_err(|e| anyhow::anyhow!("not a Shapefile: {e}"))?;
        let dbf_path = sibling(path, "dbf").context("no .dbf beside it (a Shapefile's attributes)")?;
        let dbf = dbase::Reader::from_path(&dbf_path).map_err(|e| anyhow::anyhow!("{}: {e}", dbf_path.display()))?;
        let fields = dbf.fields().iter().map(|f| f.name().to_string()).filter(|n| n != "DeletionFlag").collect();
        let reprojection = match &options.crs {
            Some(c) => {
                Reprojection::from_epsg(epsg_code(c).with_context(|| format!("crs `{c}`: EPSG:<code>"))?, frame)?
            }
            None => match sibling(path, "prj") {
                None => Reprojection::identity(frame),
                Some(p) => {
                    let bytes = sylva_plants::files::read_limited(&p, MAX_PRJ_BYTES)?;
                    let wkt = String::from_utf8_lossy(&bytes);
                    match prj::epsg_of_prj(&wkt) {
                        Some(code) => Reprojection::from_epsg(code, frame)?,
                        None => bail!(
                            "{}: CRS {:?} cannot be matched to an EPSG code: set crs = \"EPSG:…\" on this source",
                            p.display(),
                            prj::top_name(&wkt).unwrap_or("(no name)")
                        ),
                    }
                }
            },
        };
        let paths = (path.to_path_buf(), dbf_path);
        Ok(Self { shp, shp_left: len.saturating_sub(100), dbf, paths, read: false, name, fields, reprojection })
    }

    pub(super) fn name(&self) -> &str {
        &self.name
    }

    pub(super) fn fields(&self) -> &[String] {
        &self.fields
    }

    pub(super) fn features(&mut self, fields: &[usize], each: &mut EachFeature) -> Result<()> {
        if self.read {
            // Back to the first record: the .shp after its header, the .dbf reopened.
            let file = File::open(&self.paths.0).with_context(|| format!("{}", self.paths.0.display()))?;
            self.shp_left = file.metadata()?.len().saturating_sub(100);
            self.shp = BufReader::new(file);
            self.shp.seek_relative(100)?;
            self.dbf = dbase::Reader::from_path(&self.paths.1)
                .map_err(|e| anyhow::anyhow!("{}: {e}", self.paths.1.display()))?;
        }
        self.read = true;
        let names: Vec<&str> = fields.iter().map(|&k| self.fields[k].as_str()).collect();
        let mut records = self.dbf.iter_records();
        let mut values = Vec::with_capacity(fields.len());
        let mut content = Vec::new();
        for i in 0i64.. {
            let shape = next_record(&mut self.shp, &mut self.shp_left, &mut content)
                .with_context(|| format!("feature {i} of the .shp"))?;
            let record = records.next();
            let (shape, record) = match (shape, record) {
                (None, None) => break,
                (Some(s), Some(r)) => (s, r.map_err(|e| anyhow::anyhow!("feature {i} of the .dbf: {e}"))?),
                (Some(_), None) => bail!("the .dbf has {i} records, the .shp more shapes"),
                (None, Some(_)) => bail!("the .shp has {i} shapes, the .dbf more records"),
            };
            values.clear();
            for n in &names {
                values.push(record.get(n).map_or(Value::Null, value_of));
            }
            each(i, placed(shape, &self.reprojection), &values)?;
        }
        Ok(())
    }
}

/// The next shape of the `.shp`, its record's sizes checked first; `None` at the end.
fn next_record(shp: &mut impl Read, left: &mut u64, content: &mut Vec<u8>) -> Result<Option<Shape>> {
    if *left == 0 {
        return Ok(None);
    }
    let mut head = [0u8; 8];
    shp.read_exact(&mut head).context("a record header cut short")?;
    *left = left.saturating_sub(8);
    let words = i32::from_be_bytes([head[4], head[5], head[6], head[7]]);
    let bytes = usize::try_from(words).ok().and_then(|w| w.checked_mul(2)).filter(|&b| b >= 4);
    let Some(bytes) = bytes.filter(|&b| (b as u64) <= *left && b <= MAX_RECORD_BYTES) else {
        bail!("a record of {words} words where {} bytes are left", *left);
    };
    content.clear();
    content.resize(bytes, 0);
    shp.read_exact(content).context("a record cut short")?;
    *left -= bytes as u64;
    check_counts(content)?;
    let shape = Shape::read_from(&mut Cursor::new(&content[..]), bytes as i32).map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(Some(shape))
}

/// The part and point counts a record declares must fit in it (the crate reserves by them).
fn check_counts(c: &[u8]) -> Result<()> {
    let int = |at: usize| c.get(at..at + 4).map(|b| i32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    let Some(kind) = int(0) else { bail!("a record without a shape type") };
    let fits = |need: Option<i64>| need.is_some_and(|n| n >= 0 && n <= c.len() as i64);
    let count = |at: usize| int(at).map(i64::from).filter(|n| *n >= 0);
    match kind {
        // Polyline, Polygon (and their Z, M), Multipatch: parts at 36, points at 40.
        3 | 5 | 13 | 15 | 23 | 25 | 31 => {
            let need = count(36).zip(count(40)).map(|(parts, points)| 44 + 4 * parts + 16 * points);
            if !fits(need) {
                bail!("its part and point counts do not fit its {} bytes", c.len());
            }
        }
        // Multipoint (and Z, M): points at 36.
        8 | 18 | 28 if !fits(count(36).map(|points| 40 + 16 * points)) => {
            bail!("its point count does not fit its {} bytes", c.len());
        }
        _ => {}
    }
    Ok(())
}

fn value_of(v: &dbase::FieldValue) -> Value {
    use dbase::FieldValue as F;
    match v {
        F::Character(Some(s)) | F::Memo(s) => Value::Text(s.trim().to_string()),
        F::Numeric(Some(n)) | F::Double(n) | F::Currency(n) => Value::Real(*n),
        F::Float(Some(f)) => Value::Real(*f as f64),
        F::Integer(i) => Value::Integer(*i as i64),
        F::Logical(Some(b)) => Value::Integer(*b as i64),
        F::Date(Some(d)) => Value::Text(format!("{:04}-{:02}-{:02}", d.year(), d.month(), d.day())),
        _ => Value::Null,
    }
}

fn placed(shape: Shape, r: &Reprojection) -> Result<Placed> {
    let point = |x: f64, y: f64| r.place(x, y).map(|(x, y)| Placed::Point(x, y));
    let polygons = |m: MultiPolygon<f64>| -> Result<Placed> {
        let mut out = Vec::with_capacity(m.0.len());
        for p in m {
            let (ext, holes) = p.into_inner();
            let ring = |l: geo::LineString<f64>| -> Result<geo::LineString<f64>> {
                l.0.into_iter()
                    .map(|c| r.place(c.x, c.y).map(|(x, y)| geo::Coord { x, y }))
                    .collect::<Result<Vec<_>>>()
                    .map(geo::LineString::new)
            };
            let holes: Result<Vec<_>> = holes.into_iter().map(ring).collect();
            out.push(geo::Polygon::new(ring(ext)?, holes?));
        }
        Ok(Placed::Polygons(MultiPolygon::new(out)))
    };
    match shape {
        Shape::Point(p) => point(p.x, p.y),
        Shape::PointZ(p) => point(p.x, p.y),
        Shape::PointM(p) => point(p.x, p.y),
        Shape::Multipoint(m) if m.points().len() == 1 => point(m.points()[0].x, m.points()[0].y),
        Shape::Polygon(p) => polygons(p.into()),
        Shape::PolygonZ(p) => polygons(p.into()),
        Shape::PolygonM(p) => polygons(p.into()),
        Shape::NullShape => Ok(Placed::Other("no geometry")),
        Shape::Multipoint(_) | Shape::MultipointM(_) | Shape::MultipointZ(_) => Ok(Placed::Other("Multipoint")),
        Shape::Polyline(_) | Shape::PolylineM(_) | Shape::PolylineZ(_) => Ok(Placed::Other("Polyline")),
        Shape::Multipatch(_) => Ok(Placed::Other("Multipatch")),
    }
}
