//! Coordinates: the scene's CRS (x east, y north, metres), GeoJSON's WGS84 reprojected into
//! it, and the scene origin that keeps world positions small.

use anyhow::{Context, Result, bail};
use glam::Vec2;
use proj4rs::Proj;

/// The scene's coordinate reference system, and the origin subtracted (in f64) from every
/// position so that survey coordinates (easting 512,000, northing 5,400,000) render exactly
/// like a scene at the origin. World (x, z) = (east − origin east, −(north − origin north)).
#[derive(Debug, Clone)]
pub struct SceneFrame {
    /// `EPSG:nnnn`, where known.
    pub crs: Option<String>,
    /// Scene coordinates of the world origin.
    pub origin: (f64, f64),
    proj: Option<Proj>,
}

/// Parses `EPSG:25832` (also `epsg:25832`, `urn:ogc:def:crs:EPSG::25832`) into its code.
pub fn epsg_code(s: &str) -> Option<u16> {
    let s = s.trim();
    let tail = s.rsplit(':').next()?;
    let upper = s.to_ascii_uppercase();
    if !upper.contains("EPSG") {
        return None;
    }
    tail.parse().ok()
}

impl SceneFrame {
    /// A frame in `crs` (`None`: unknown, so GeoJSON cannot be reprojected) around `origin`.
    pub fn new(crs: Option<&str>, origin: (f64, f64)) -> Result<Self> {
        let (crs, proj) = match crs {
            Some(c) => {
                let code = epsg_code(c).with_context(|| format!("`{c}`: write the CRS as EPSG:<code>"))?;
                let proj = Proj::from_epsg_code(code).map_err(|e| anyhow::anyhow!("EPSG:{code}: {e}"))?;
                if proj.is_latlong() {
                    bail!("EPSG:{code} is geographic (degrees); a scene needs a metric CRS such as a UTM zone");
                }
                (Some(format!("EPSG:{code}")), Some(proj))
            }
            None => (None, None),
        };
        Ok(Self { crs, origin, proj })
    }

    /// The CRS's definition, where the scene has one.
    pub(crate) fn proj(&self) -> Option<&Proj> {
        self.proj.as_ref()
    }

    /// World (x, z) of scene coordinates.
    pub fn to_world(&self, east: f64, north: f64) -> Vec2 {
        Vec2::new((east - self.origin.0) as f32, -((north - self.origin.1) as f32))
    }

    /// Scene coordinates of world (x, z).
    pub fn to_scene(&self, x: f32, z: f32) -> (f64, f64) {
        (x as f64 + self.origin.0, -(z as f64) + self.origin.1)
    }

    /// Scene coordinates of a WGS84 longitude/latitude (degrees).
    pub fn from_wgs84(&self, lon: f64, lat: f64) -> Result<(f64, f64)> {
        let Some(dst) = &self.proj else {
            bail!("the scene has no `crs`, so WGS84 coordinates cannot be placed (set crs = \"EPSG:…\")");
        };
        if !(lon.is_finite() && lat.is_finite() && lon.abs() <= 180.0 && lat.abs() <= 90.0) {
            bail!("({lon}, {lat}) is not a WGS84 longitude/latitude");
        }
        let src = Proj::from_epsg_code(4326).map_err(|e| anyhow::anyhow!("EPSG:4326: {e}"))?;
        let mut p = (lon.to_radians(), lat.to_radians(), 0.0);
        proj4rs::transform::transform(&src, dst, &mut p)
            .map_err(|e| anyhow::anyhow!("reprojecting ({lon}, {lat}): {e}"))?;
        Ok((p.0, p.1))
    }
}

/// Positions of a vector layer in its own CRS placed in the scene's: the identity where the
/// two agree, else through PROJ's definitions of both (proj4rs).
#[derive(Debug)]
pub struct Reprojection {
    /// Source → scene, `None` where the layer is in the scene's CRS.
    through: Option<(Proj, Proj)>,
    /// The source CRS is geographic: positions are longitude, latitude in degrees.
    geographic: bool,
    /// `EPSG:nnnn` of the source, for messages.
    source: String,
}

impl Reprojection {
    /// From `EPSG:code` into the scene's CRS. Errors when the scene has none and the codes
    /// differ, or when PROJ does not know the code.
    pub fn from_epsg(code: u16, frame: &SceneFrame) -> Result<Self> {
        let source = format!("EPSG:{code}");
        if frame.crs.as_deref() == Some(source.as_str()) {
            return Ok(Self { through: None, geographic: false, source });
        }
        let Some(dst) = &frame.proj else {
            bail!("it is in {source} and the scene has no `crs` to place it in (set crs = \"EPSG:…\")");
        };
        let src = Proj::from_epsg_code(code).map_err(|e| anyhow::anyhow!("{source}: {e}"))?;
        let geographic = src.is_latlong();
        Ok(Self { through: Some((src, dst.clone())), geographic, source })
    }

    /// In the scene's own CRS (a layer without a CRS of its own, taken as the scene's).
    pub fn identity(frame: &SceneFrame) -> Self {
        Self { through: None, geographic: false, source: frame.crs.clone().unwrap_or_else(|| "unset".into()) }
    }

    /// Scene coordinates of a position in the source CRS.
    pub fn place(&self, x: f64, y: f64) -> Result<(f64, f64)> {
        if !(x.is_finite() && y.is_finite()) {
            bail!("position ({x}, {y}) is not finite");
        }
        let Some((src, dst)) = &self.through else { return Ok((x, y)) };
        let mut p = if self.geographic {
            if x.abs() > 180.0 || y.abs() > 90.0 {
                bail!("({x}, {y}) is not a longitude/latitude in {}", self.source);
            }
            (x.to_radians(), y.to_radians(), 0.0)
        } else {
            (x, y, 0.0)
        };
        proj4rs::transform::transform(src, dst, &mut p)
            .map_err(|e| anyhow::anyhow!("reprojecting ({x}, {y}) from {}: {e}", self.source))?;
        if !(p.0.is_finite() && p.1.is_finite()) {
            bail!("({x}, {y}) in {} has no place in the scene's CRS", self.source);
        }
        Ok((p.0, p.1))
    }

    /// A rectangle of the source CRS that holds every point the scene rectangle
    /// `[x0, x1] × [y0, y1]` holds (for a spatial index's box query): the identity where the
    /// CRSs agree, else the rectangle's edges sampled, taken back into the source and widened
    /// by a share of its size (a projection's edges bend between samples).
    pub fn source_rect(&self, (x0, y0): (f64, f64), (x1, y1): (f64, f64)) -> Result<((f64, f64), (f64, f64))> {
        let Some((src, dst)) = &self.through else { return Ok(((x0, y0), (x1, y1))) };
        const SAMPLES: usize = 16;
        let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
        for k in 0..=SAMPLES {
            let t = k as f64 / SAMPLES as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            for q in [(x, y0), (x, y1), (x0, y), (x1, y)] {
                let mut p = (q.0, q.1, 0.0);
                proj4rs::transform::transform(dst, src, &mut p)
                    .map_err(|e| anyhow::anyhow!("({}, {}) back into {}: {e}", q.0, q.1, self.source))?;
                if self.geographic {
                    p = (p.0.to_degrees(), p.1.to_degrees(), 0.0);
                }
                if !(p.0.is_finite() && p.1.is_finite()) {
                    bail!("({}, {}) has no place in {}", q.0, q.1, self.source);
                }
                (lo, hi) = ((lo.0.min(p.0), lo.1.min(p.1)), (hi.0.max(p.0), hi.1.max(p.1)));
            }
        }
        let pad = ((hi.0 - lo.0) * 0.01, (hi.1 - lo.1) * 0.01);
        Ok(((lo.0 - pad.0, lo.1 - pad.1), (hi.0 + pad.0, hi.1 + pad.1)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_round_trips() {
        assert_eq!(epsg_code("EPSG:25832"), Some(25832));
        assert_eq!(epsg_code("urn:ogc:def:crs:EPSG::25832"), Some(25832));
        assert_eq!(epsg_code("WGS84"), None);
        let f = SceneFrame::new(Some("EPSG:25832"), (512_000.0, 5_400_000.0)).unwrap();
        let w = f.to_world(512_010.5, 5_400_020.25);
        assert_eq!(w, Vec2::new(10.5, -20.25));
        assert_eq!(f.to_scene(w.x, w.y), (512_010.5, 5_400_020.25));
        assert!(SceneFrame::new(Some("EPSG:4326"), (0.0, 0.0)).is_err());
        assert!(SceneFrame::new(Some("bogus"), (0.0, 0.0)).is_err());
    }

    /// Against pyproj 3.7 (PROJ): `Transformer.from_crs(4326, 25832, always_xy=True)
    /// .transform(lon, lat)`. UTM 32N's central meridian is 9° E, so the easting there is the
    /// false easting exactly.
    #[test]
    fn wgs84_to_utm_matches_proj() {
        let f = SceneFrame::new(Some("EPSG:25832"), (0.0, 0.0)).unwrap();
        for ((lon, lat), (pe, pn)) in
            [((9.0, 48.75), (500_000.0, 5_399_665.072_995)), ((9.01, 48.76), (500_734.933_054, 5_400_776.726_287))]
        {
            let (e, n) = f.from_wgs84(lon, lat).unwrap();
            assert!((e - pe).abs() < 1e-3 && (n - pn).abs() < 1e-3, "({e}, {n}) vs pyproj ({pe}, {pn})");
        }
        let none = SceneFrame::new(None, (0.0, 0.0)).unwrap();
        assert!(none.from_wgs84(9.0, 48.75).is_err());
    }
}
