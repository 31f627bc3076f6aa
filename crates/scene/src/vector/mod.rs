//! Vector layers from GIS files: GeoPackage (QGIS's default, SQLite) and ESRI Shapefile.
//! Features stream to a callback one at a time, their geometry placed in the scene's CRS and
//! the attributes asked for by name; nothing is kept per feature.

use std::path::Path;

use anyhow::Result;
use geo::MultiPolygon;

use crate::crs::SceneFrame;

mod gpkg;
mod prj;
mod shp;

pub use prj::epsg_of_prj;

/// Which layer of a file and in which CRS its coordinates are, where the file does not say.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LayerOptions {
    /// The layer's name (a GeoPackage's table); `None`: the file's only feature layer.
    pub layer: Option<String>,
    /// `EPSG:nnnn` of the coordinates, overriding what the file says (a Shapefile whose
    /// `.prj` cannot be matched, say).
    pub crs: Option<String>,
}

/// A feature's geometry in scene coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Placed {
    /// A point (easting, northing).
    Point(f64, f64),
    /// Polygons with their holes.
    Polygons(MultiPolygon<f64>),
    /// A geometry of another kind (line, collection), or an empty one: named in errors.
    Other(&'static str),
}

/// An attribute's value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// No value (SQL NULL, an empty dBase field).
    Null,
    /// An integer.
    Integer(i64),
    /// A real number.
    Real(f64),
    /// Text.
    Text(String),
}

impl Value {
    /// The value as text (numbers in their shortest form); `None` for no value.
    pub fn text(&self) -> Option<String> {
        match self {
            Value::Null => None,
            Value::Integer(i) => Some(i.to_string()),
            Value::Real(r) => Some(r.to_string()),
            Value::Text(t) => Some(t.clone()),
        }
    }

    /// The value as JSON, for properties read as GeoJSON's are (text that is itself a JSON
    /// object or array, as OGR writes JSON fields, parsed).
    pub fn json(&self) -> serde_json::Value {
        match self {
            Value::Null => serde_json::Value::Null,
            Value::Integer(i) => (*i).into(),
            Value::Real(r) => serde_json::Number::from_f64(*r).map_or(serde_json::Value::Null, Into::into),
            Value::Text(t) => {
                let s = t.trim_start();
                if (s.starts_with('{') || s.starts_with('['))
                    && let Ok(v) = serde_json::from_str(t)
                {
                    return v;
                }
                ogr_list(t).unwrap_or_else(|| serde_json::Value::String(t.clone()))
            }
        }
    }
}

/// OGR's text form of a list field where a format has no lists, `(2:1.5,3)`, as a JSON array.
fn ogr_list(t: &str) -> Option<serde_json::Value> {
    let inner = t.trim().strip_prefix('(')?.strip_suffix(')')?;
    let (n, items) = inner.split_once(':')?;
    let n: usize = n.trim().parse().ok()?;
    let values: Vec<serde_json::Value> = items
        .split(',')
        .map(|v| v.trim().parse::<f64>().ok().and_then(serde_json::Number::from_f64).map(Into::into))
        .collect::<Option<_>>()?;
    (values.len() == n).then_some(serde_json::Value::Array(values))
}

/// A box in scene coordinates, half-open: `min` inside, `max` not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bbox {
    /// Lowest easting and northing.
    pub min: (f64, f64),
    /// Easting and northing just past the box.
    pub max: (f64, f64),
}

impl Bbox {
    /// Whether the point (east, north) lies in the box.
    pub fn contains(&self, e: f64, n: f64) -> bool {
        e >= self.min.0 && e < self.max.0 && n >= self.min.1 && n < self.max.1
    }

    /// Whether a rectangle meets the box.
    pub fn meets(&self, r: &geo::Rect<f64>) -> bool {
        r.max().x >= self.min.0 && r.min().x < self.max.0 && r.max().y >= self.min.1 && r.min().y < self.max.1
    }
}

/// What receives a layer's features: the feature's id, its geometry (or why it cannot be
/// read) and the values of the fields asked for.
pub type EachFeature<'a> = dyn FnMut(i64, Result<Placed>, &[Value]) -> Result<()> + 'a;

/// One layer, open: its name, CRS and fields, and its features on demand.
pub struct VectorLayer {
    inner: Inner,
}

enum Inner {
    Gpkg(gpkg::GpkgLayer),
    Shp(shp::ShpLayer),
}

/// Whether a file is read as a vector layer (by its extension: `.gpkg`, `.shp`).
pub fn is_vector_file(path: &Path) -> bool {
    matches!(extension(path).as_str(), "gpkg" | "shp")
}

fn extension(path: &Path) -> String {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default()
}

impl VectorLayer {
    /// Opens the layer `options` names (or the only one) of a GeoPackage or Shapefile.
    pub fn open(path: &Path, options: &LayerOptions, frame: &SceneFrame) -> Result<Self> {
        let inner = match extension(path).as_str() {
            "gpkg" => Inner::Gpkg(gpkg::GpkgLayer::open(path, options, frame)?),
            "shp" => Inner::Shp(shp::ShpLayer::open(path, options, frame)?),
            e => anyhow::bail!("`.{e}` is not a vector format Sylva reads (GeoPackage .gpkg, Shapefile .shp)"),
        };
        Ok(Self { inner })
    }

    /// The layer's name.
    pub fn name(&self) -> &str {
        match &self.inner {
            Inner::Gpkg(g) => g.name(),
            Inner::Shp(s) => s.name(),
        }
    }

    /// Its attribute fields, in the file's order.
    pub fn fields(&self) -> &[String] {
        match &self.inner {
            Inner::Gpkg(g) => g.fields(),
            Inner::Shp(s) => s.fields(),
        }
    }

    /// How messages name a feature's id: `fid` (GeoPackage) or `feature` (Shapefile, 0-based
    /// as QGIS numbers them).
    pub fn id_label(&self) -> &'static str {
        match &self.inner {
            Inner::Gpkg(_) => "fid",
            Inner::Shp(_) => "feature",
        }
    }

    /// Hands each feature to `each` with its id, its geometry in scene coordinates and the
    /// values of `fields` (indices into [`VectorLayer::fields`]) in that order.
    pub fn features(&mut self, fields: &[usize], each: &mut EachFeature) -> Result<()> {
        match &mut self.inner {
            Inner::Gpkg(g) => g.features(fields, None, each),
            Inner::Shp(s) => s.features(fields, each),
        }
    }

    /// About how many features a GeoPackage layer holds (its largest rowid, no scan);
    /// `None` for a Shapefile.
    pub fn estimated_count(&self) -> Result<Option<u64>> {
        match &self.inner {
            Inner::Gpkg(g) => g.estimated_count().map(Some),
            Inner::Shp(_) => Ok(None),
        }
    }

    /// Whether box queries use a spatial index (a GeoPackage's R-tree); without one
    /// [`VectorLayer::features_in`] reads every feature.
    pub fn has_index(&self) -> bool {
        match &self.inner {
            Inner::Gpkg(g) => g.has_index(),
            Inner::Shp(_) => false,
        }
    }

    /// [`VectorLayer::features`] for the features in `within`: points in the half-open box,
    /// polygons whose bounding box meets it. Features whose geometry cannot be read are
    /// handed on where the index places them in the box (without an index: all of them).
    pub fn features_in(&mut self, within: Bbox, fields: &[usize], each: &mut EachFeature) -> Result<()> {
        use geo::BoundingRect;
        let mut keep = |id: i64, placed: Result<Placed>, values: &[Value]| -> Result<()> {
            let inside = match &placed {
                Ok(Placed::Point(e, n)) => within.contains(*e, *n),
                Ok(Placed::Polygons(m)) => m.bounding_rect().is_some_and(|r| within.meets(&r)),
                Ok(Placed::Other(_)) => false,
                Err(_) => true,
            };
            if inside { each(id, placed, values) } else { Ok(()) }
        };
        match &mut self.inner {
            Inner::Gpkg(g) => g.features(fields, Some(within), &mut keep),
            Inner::Shp(s) => s.features(fields, &mut keep),
        }
    }
}

/// The field named `name`, or one the Shapefile format cut to its 10 characters
/// (`min_spacing` is written `min_spacin`).
pub fn find_field(fields: &[String], name: &str) -> Option<usize> {
    fields.iter().position(|f| f == name).or_else(|| {
        let cut: String = name.chars().take(10).collect();
        (cut.len() < name.len()).then(|| fields.iter().position(|f| *f == cut)).flatten()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_as_text_and_json() {
        assert_eq!(Value::Real(18.3).text().as_deref(), Some("18.3"));
        assert_eq!(Value::Integer(-4).text().as_deref(), Some("-4"));
        assert_eq!(Value::Null.text(), None);
        let mix = Value::Text("{ \"Quercus robur\": 0.7 }".into()).json();
        assert_eq!(mix["Quercus robur"].as_f64(), Some(0.7));
        assert_eq!(Value::Text("(2:1.5,3)".into()).json(), serde_json::json!([1.5, 3.0]));
        assert_eq!(Value::Text("(3:1.5,3)".into()).json(), serde_json::json!("(3:1.5,3)"));
        assert_eq!(Value::Text("{broken".into()).json(), serde_json::json!("{broken"));
        let fields = ["name".to_string(), "min_spacin".to_string()];
        assert_eq!(find_field(&fields, "min_spacing"), Some(1));
        assert_eq!(find_field(&fields, "name"), Some(0));
        assert_eq!(find_field(&fields, "density"), None);
    }
}
