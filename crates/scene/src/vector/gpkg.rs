//! GeoPackage layers (OGC 12-128r18): SQLite opened read-only through rusqlite, the layer
//! found in `gpkg_contents` and `gpkg_geometry_columns`, its CRS in `gpkg_spatial_ref_sys`,
//! geometries (the GeoPackage header and WKB) decoded by geozero. Names from the file are
//! only ever bound as parameters or quoted as identifiers, never pasted into SQL.

use std::path::Path;

use anyhow::{Context, Result, bail};
use geo::{Coord, LineString, MultiPolygon, Polygon};
use geozero::GeozeroGeometry;
use rusqlite::types::ValueRef;
use rusqlite::{Connection, OpenFlags};

use super::{EachFeature, LayerOptions, Placed, Value};
use crate::crs::{Reprojection, SceneFrame, epsg_code};

/// `application_id` of GeoPackage 1.2+ (`GPKG`) and of 1.0 and 1.1 (`GP10`, `GP11`).
const APPLICATION_IDS: [i64; 3] = [0x4750_4B47, 0x4750_3130, 0x4750_3131];

/// Largest geometry read, bytes (a polygon of a few million vertices).
const MAX_GEOMETRY_BYTES: usize = 64 << 20;

/// Feature layers listed at most (a file with more is hostile, not a GeoPackage of plants).
const MAX_LAYERS: usize = 10_000;

/// An open GeoPackage layer.
pub(super) struct GpkgLayer {
    conn: Connection,
    table: String,
    geometry: String,
    fields: Vec<String>,
    reprojection: Reprojection,
    /// The layer's R-tree (`rtree_<table>_<column>`), where the file has one.
    rtree: Option<String>,
}

/// `"name"` with inner quotes doubled: an SQL identifier whatever the name holds.
fn quoted(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

fn sql(e: rusqlite::Error) -> anyhow::Error {
    // SQLite's own words ("file is not a database", "database disk image is malformed").
    anyhow::anyhow!("{}", e.to_string().lines().next().unwrap_or("SQLite error"))
}

impl GpkgLayer {
    pub(super) fn open(path: &Path, options: &LayerOptions, frame: &SceneFrame) -> Result<Self> {
        // SQLite would create a missing file, even read-only it reports it vaguely.
        std::fs::metadata(path).with_context(|| format!("{}", path.display()))?;
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conn = Connection::open_with_flags(path, flags).map_err(sql)?;
        let id: i64 = conn.query_row("PRAGMA application_id", [], |r| r.get(0)).map_err(sql)?;
        if !APPLICATION_IDS.contains(&id) {
            bail!("not a GeoPackage (SQLite application_id {id:#x}, not `GPKG`)");
        }
        let mut layers: Vec<(String, String, i64)> = Vec::new();
        {
            let mut q = conn
                .prepare(
                    "SELECT c.table_name, g.column_name, g.srs_id FROM gpkg_contents c \
                     JOIN gpkg_geometry_columns g ON g.table_name = c.table_name \
                     WHERE c.data_type = 'features' ORDER BY c.table_name",
                )
                .map_err(sql)?;
            let mut rows = q.query([]).map_err(sql)?;
            while let Some(r) = rows.next().map_err(sql)? {
                if layers.len() == MAX_LAYERS {
                    bail!("more than {MAX_LAYERS} feature layers");
                }
                layers.push((r.get(0).map_err(sql)?, r.get(1).map_err(sql)?, r.get(2).map_err(sql)?));
            }
        }
        let names = || {
            let shown: Vec<String> = layers.iter().take(20).map(|l| format!("{:?}", l.0)).collect();
            shown.join(", ")
        };
        let (table, geometry, srs_id) = match &options.layer {
            Some(want) => match layers.iter().find(|l| &l.0 == want) {
                Some(l) => l.clone(),
                None => bail!("no feature layer {want:?} (layers: {})", names()),
            },
            None => match &layers[..] {
                [only] => only.clone(),
                [] => bail!("no feature layers (gpkg_contents lists none with data_type 'features')"),
                _ => bail!("{} feature layers: name one with layer = \"…\" (layers: {})", layers.len(), names()),
            },
        };
        let kind: Option<String> =
            conn.query_row("SELECT type FROM sqlite_master WHERE name = ?1", [&table], |r| r.get(0)).ok();
        if kind.as_deref() != Some("table") {
            bail!("layer {table:?}: gpkg_contents lists it, but there is no such table");
        }
        let mut fields = Vec::new();
        {
            let mut q = conn.prepare(&format!("PRAGMA table_info({})", quoted(&table))).map_err(sql)?;
            let mut rows = q.query([]).map_err(sql)?;
            while let Some(r) = rows.next().map_err(sql)? {
                let name: String = r.get(1).map_err(sql)?;
                if name != geometry {
                    fields.push(name);
                }
            }
        }
        let reprojection = match &options.crs {
            Some(c) => {
                Reprojection::from_epsg(epsg_code(c).with_context(|| format!("crs `{c}`: EPSG:<code>"))?, frame)?
            }
            None => layer_crs(&conn, srs_id, frame).with_context(|| format!("layer {table:?}"))?,
        };
        let rtree_name = format!("rtree_{table}_{geometry}");
        let rtree: Option<String> = conn
            .query_row("SELECT name FROM sqlite_master WHERE type = 'table' AND name = ?1", [&rtree_name], |r| r.get(0))
            .ok();
        Ok(Self { conn, table, geometry, fields, reprojection, rtree })
    }

    pub(super) fn name(&self) -> &str {
        &self.table
    }

    pub(super) fn fields(&self) -> &[String] {
        &self.fields
    }

    /// About how many features the layer holds: its largest rowid (read from the table's
    /// b-tree, without a scan).
    pub(super) fn estimated_count(&self) -> Result<u64> {
        let text = format!("SELECT max(rowid) FROM {}", quoted(&self.table));
        let n: Option<i64> = self.conn.query_row(&text, [], |r| r.get(0)).map_err(sql)?;
        Ok(n.unwrap_or(0).max(0) as u64)
    }

    /// Whether the layer has a spatial index.
    pub(super) fn has_index(&self) -> bool {
        self.rtree.is_some()
    }

    /// Every feature, or (with `within`, a scene-CRS box) those whose R-tree box meets the
    /// box taken back into the layer's CRS: a superset the caller filters by position.
    pub(super) fn features(
        &mut self,
        fields: &[usize],
        within: Option<super::Bbox>,
        each: &mut EachFeature,
    ) -> Result<()> {
        let mut columns = vec!["t.rowid".to_string(), format!("t.{}", quoted(&self.geometry))];
        columns.extend(fields.iter().map(|&k| format!("t.{}", quoted(&self.fields[k]))));
        let mut text = format!("SELECT {} FROM {} t", columns.join(", "), quoted(&self.table));
        let mut bounds = Vec::new();
        if let (Some(b), Some(rtree)) = (within, &self.rtree) {
            let ((x0, y0), (x1, y1)) = self.reprojection.source_rect(b.min, b.max)?;
            text += &format!(
                " JOIN {} r ON r.id = t.rowid WHERE r.maxx >= ?1 AND r.minx <= ?2 AND r.maxy >= ?3 AND r.miny <= ?4",
                quoted(rtree)
            );
            bounds = vec![x0, x1, y0, y1];
        }
        let mut q = self.conn.prepare(&text).map_err(sql)?;
        let mut rows = q.query(rusqlite::params_from_iter(bounds.iter())).map_err(sql)?;
        let mut values = Vec::with_capacity(fields.len());
        while let Some(r) = rows.next().map_err(sql)? {
            let fid: i64 = r.get(0).map_err(sql)?;
            let placed = match r.get_ref(1).map_err(sql)? {
                ValueRef::Blob(b) => decode(b, &self.reprojection),
                ValueRef::Null => Ok(Placed::Other("no geometry")),
                _ => Err(anyhow::anyhow!("the geometry column holds no GeoPackage geometry")),
            };
            values.clear();
            for (k, &field) in fields.iter().enumerate() {
                values.push(match r.get_ref(k + 2).map_err(sql)? {
                    ValueRef::Null => Value::Null,
                    ValueRef::Integer(i) => Value::Integer(i),
                    ValueRef::Real(f) => Value::Real(f),
                    ValueRef::Text(t) => Value::Text(String::from_utf8_lossy(t).into_owned()),
                    ValueRef::Blob(_) => bail!("fid {fid}: field `{}` is binary", self.fields[field]),
                });
            }
            each(fid, placed, &values)?;
        }
        Ok(())
    }
}

/// The reprojection of a layer's `srs_id`: an EPSG code from `gpkg_spatial_ref_sys`; −1
/// (undefined Cartesian) is taken as the scene's CRS.
fn layer_crs(conn: &Connection, srs_id: i64, frame: &SceneFrame) -> Result<Reprojection> {
    if srs_id == -1 {
        return Ok(Reprojection::identity(frame));
    }
    let row: Option<(String, i64)> = conn
        .query_row(
            "SELECT organization, organization_coordsys_id FROM gpkg_spatial_ref_sys WHERE srs_id = ?1",
            [srs_id],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .ok();
    let Some((org, code)) = row else {
        bail!("srs_id {srs_id} is not in gpkg_spatial_ref_sys");
    };
    match u16::try_from(code) {
        Ok(c) if org.eq_ignore_ascii_case("EPSG") && c > 0 => Reprojection::from_epsg(c, frame),
        _ => bail!(
            "srs_id {srs_id} is {org} {code}, not an EPSG code Sylva can place: set crs = \"EPSG:…\" on this source"
        ),
    }
}

/// A GeoPackage geometry (header and WKB) placed in the scene's CRS.
fn decode(blob: &[u8], reprojection: &Reprojection) -> Result<Placed> {
    if blob.len() > MAX_GEOMETRY_BYTES {
        bail!("a geometry of {} MB (at most {} MB)", blob.len() >> 20, MAX_GEOMETRY_BYTES >> 20);
    }
    if blob.len() < 8 || &blob[..2] != b"GP" {
        bail!("the geometry is not a GeoPackage geometry (no `GP` header)");
    }
    let mut c = Collect::default();
    geozero::wkb::GpkgWkb(blob)
        .process_geom(&mut c)
        .map_err(|e| anyhow::anyhow!("the geometry cannot be read: {e}"))?;
    c.placed(reprojection)
}

/// What a geometry holds, gathered as geozero walks it. Coordinates are pushed as they come,
/// never reserved by the counts the WKB declares, so a hostile count costs nothing.
#[derive(Default)]
pub(super) struct Collect {
    kind: Option<&'static str>,
    points: Vec<Coord<f64>>,
    ring: Vec<Coord<f64>>,
    rings: Vec<LineString<f64>>,
    polygons: Vec<Polygon<f64>>,
    /// Geometry collections open: nesting is refused past [`MAX_NESTING`] (each level is a
    /// recursion in the reader).
    depth: usize,
}

/// Deepest nesting of geometry collections read.
const MAX_NESTING: usize = 8;

impl Collect {
    fn first(&mut self, kind: &'static str) {
        self.kind.get_or_insert(kind);
    }

    /// The geometry in scene coordinates: a point (a MultiPoint of one counts), polygons, or
    /// what else it was.
    pub(super) fn placed(self, r: &Reprojection) -> Result<Placed> {
        let place = |c: Coord<f64>| r.place(c.x, c.y).map(|(x, y)| Coord { x, y });
        match self.kind {
            Some("Point") | Some("MultiPoint") if self.points.len() == 1 => {
                let p = place(self.points[0])?;
                Ok(Placed::Point(p.x, p.y))
            }
            Some("MultiPoint") => Ok(Placed::Other("MultiPoint of several points")),
            Some("Polygon") | Some("MultiPolygon") => {
                let mut out = Vec::with_capacity(self.polygons.len());
                for p in self.polygons {
                    let (ext, holes) = p.into_inner();
                    let ring = |l: LineString<f64>| -> Result<LineString<f64>> {
                        l.0.into_iter().map(place).collect::<Result<Vec<_>>>().map(LineString::new)
                    };
                    let holes: Result<Vec<_>> = holes.into_iter().map(ring).collect();
                    out.push(Polygon::new(ring(ext)?, holes?));
                }
                if out.is_empty() {
                    return Ok(Placed::Other("empty polygon"));
                }
                Ok(Placed::Polygons(MultiPolygon::new(out)))
            }
            Some(k) => Ok(Placed::Other(k)),
            None => Ok(Placed::Other("empty geometry")),
        }
    }
}

impl geozero::GeomProcessor for Collect {
    fn xy(&mut self, x: f64, y: f64, _idx: usize) -> geozero::error::Result<()> {
        match self.kind {
            Some("Point") | Some("MultiPoint") => self.points.push(Coord { x, y }),
            _ => self.ring.push(Coord { x, y }),
        }
        Ok(())
    }
    fn point_begin(&mut self, _idx: usize) -> geozero::error::Result<()> {
        self.first("Point");
        Ok(())
    }
    fn multipoint_begin(&mut self, _size: usize, _idx: usize) -> geozero::error::Result<()> {
        self.first("MultiPoint");
        Ok(())
    }
    fn linestring_begin(&mut self, tagged: bool, _size: usize, _idx: usize) -> geozero::error::Result<()> {
        if tagged {
            self.first("LineString");
        }
        self.ring.clear();
        Ok(())
    }
    fn linestring_end(&mut self, tagged: bool, _idx: usize) -> geozero::error::Result<()> {
        if !tagged {
            self.rings.push(LineString::new(std::mem::take(&mut self.ring)));
        }
        Ok(())
    }
    fn multilinestring_begin(&mut self, _size: usize, _idx: usize) -> geozero::error::Result<()> {
        self.first("MultiLineString");
        Ok(())
    }
    fn polygon_begin(&mut self, tagged: bool, _size: usize, _idx: usize) -> geozero::error::Result<()> {
        if tagged {
            self.first("Polygon");
        }
        self.rings.clear();
        Ok(())
    }
    fn polygon_end(&mut self, _tagged: bool, _idx: usize) -> geozero::error::Result<()> {
        let mut rings = std::mem::take(&mut self.rings).into_iter();
        if let Some(exterior) = rings.next() {
            self.polygons.push(Polygon::new(exterior, rings.collect()));
        }
        Ok(())
    }
    fn multipolygon_begin(&mut self, _size: usize, _idx: usize) -> geozero::error::Result<()> {
        self.first("MultiPolygon");
        Ok(())
    }
    fn geometrycollection_begin(&mut self, _size: usize, _idx: usize) -> geozero::error::Result<()> {
        self.first("GeometryCollection");
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(geozero::error::GeozeroError::Geometry(format!(
                "geometry collections nested more than {MAX_NESTING} deep"
            )));
        }
        Ok(())
    }
    fn geometrycollection_end(&mut self, _idx: usize) -> geozero::error::Result<()> {
        self.depth -= 1;
        Ok(())
    }
}
