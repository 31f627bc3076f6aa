//! Where a scene stands on the Earth: its origin as WGS84 longitude and latitude, and the
//! frame that takes the scene's grid metres (east, north, up) to Earth-centred, Earth-fixed
//! coordinates (ECEF, metres), as a 3D Tiles root transform needs.

use anyhow::{Result, bail};
use glam::DVec3;
use proj4rs::Proj;

use crate::crs::SceneFrame;

/// WGS84's semi-major axis (metres) and flattening.
const A: f64 = 6_378_137.0;
const F: f64 = 1.0 / 298.257_223_563;

/// ECEF of a WGS84 longitude, latitude (degrees) and ellipsoidal height (metres).
pub fn ecef(lon: f64, lat: f64, height: f64) -> DVec3 {
    let (l, p) = (lon.to_radians(), lat.to_radians());
    let e2 = F * (2.0 - F);
    let n = A / (1.0 - e2 * p.sin().powi(2)).sqrt();
    DVec3::new((n + height) * p.cos() * l.cos(), (n + height) * p.cos() * l.sin(), (n * (1.0 - e2) + height) * p.sin())
}

/// The local east, north and up unit vectors at a longitude and latitude (degrees), in ECEF.
pub fn enu_axes(lon: f64, lat: f64) -> [DVec3; 3] {
    let (l, p) = (lon.to_radians(), lat.to_radians());
    [
        DVec3::new(-l.sin(), l.cos(), 0.0),
        DVec3::new(-p.sin() * l.cos(), -p.sin() * l.sin(), p.cos()),
        DVec3::new(p.cos() * l.cos(), p.cos() * l.sin(), p.sin()),
    ]
}

/// A scene's place on the Earth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// The origin's WGS84 longitude and latitude, degrees.
    pub lon_lat: (f64, f64),
    /// Grid north's angle east of true north at the origin (the meridian convergence), degrees.
    pub convergence_deg: f64,
    /// Grid metres per true metre at the origin (the projection's scale factor).
    pub scale_factor: f64,
    /// Column-major 4×4 matrix taking (grid east, grid north, height) metres from the origin to
    /// ECEF: grid axes turned by the convergence and shrunk by the scale factor onto the local
    /// east and north, heights along the local up, the origin at ellipsoidal height 0.
    pub to_ecef: [f64; 16],
}

impl SceneFrame {
    /// WGS84 longitude and latitude (degrees) of scene coordinates.
    pub fn to_wgs84(&self, east: f64, north: f64) -> Result<(f64, f64)> {
        let Some(src) = self.proj() else {
            bail!("the scene has no `crs`, so it cannot be placed on the Earth (set crs = \"EPSG:…\")");
        };
        let dst = Proj::from_epsg_code(4326).map_err(|e| anyhow::anyhow!("EPSG:4326: {e}"))?;
        let mut p = if src.is_latlong() { (east.to_radians(), north.to_radians(), 0.0) } else { (east, north, 0.0) };
        proj4rs::transform::transform(src, &dst, &mut p)
            .map_err(|e| anyhow::anyhow!("placing ({east}, {north}) on WGS84: {e}"))?;
        let (lon, lat) = (p.0.to_degrees(), p.1.to_degrees());
        if !(lon.is_finite() && lat.is_finite() && lat.abs() <= 90.0) {
            bail!("({east}, {north}) has no WGS84 place");
        }
        Ok((lon, lat))
    }

    /// The scene origin's place on the Earth, from its CRS: the convergence and scale factor
    /// measured by taking a point 10 grid metres north of the origin to WGS84.
    pub fn placement(&self) -> Result<Placement> {
        let (e, n) = self.origin;
        let (lon, lat) = self.to_wgs84(e, n)?;
        let o = ecef(lon, lat, 0.0);
        let [east, north, up] = enu_axes(lon, lat);
        let geographic = self.proj().is_some_and(|p| p.is_latlong());
        let (gx, gy) = if geographic {
            // Degrees are no grid: the frame is the local east and north, unscaled.
            (east, north)
        } else {
            const STEP: f64 = 10.0;
            let (lon2, lat2) = self.to_wgs84(e, n + STEP)?;
            let d = ecef(lon2, lat2, 0.0) - o;
            let (de, dn) = (d.dot(east), d.dot(north));
            let (gamma, k) = (de.atan2(dn), STEP / (de * de + dn * dn).sqrt());
            let gn = (east * gamma.sin() + north * gamma.cos()) / k;
            let ge = (east * gamma.cos() - north * gamma.sin()) / k;
            (ge, gn)
        };
        let k = 1.0 / gx.length();
        let convergence_deg = gy.dot(east).atan2(gy.dot(north)).to_degrees();
        let to_ecef = [gx.x, gx.y, gx.z, 0.0, gy.x, gy.y, gy.z, 0.0, up.x, up.y, up.z, 0.0, o.x, o.y, o.z, 1.0];
        Ok(Placement { lon_lat: (lon, lat), convergence_deg, scale_factor: k, to_ecef })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ECEF of the origins of scenes in several CRSs, as pyproj 3.7.2 (PROJ 9.5.1) puts them:
    /// `scripts/ecef_fixture.py` wrote these.
    const PYPROJ: &str = include_str!("../tests/data/ecef_pyproj.csv");

    #[test]
    fn origins_land_where_proj_puts_them() {
        let mut rows = 0;
        for line in PYPROJ.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let num = |i: usize| f[i].parse::<f64>().unwrap();
            let frame = SceneFrame::new(Some(f[0]), (num(1), num(2))).unwrap();
            let p = frame.placement().unwrap();
            let want = DVec3::new(num(3), num(4), num(5));
            let got = DVec3::new(p.to_ecef[12], p.to_ecef[13], p.to_ecef[14]);
            assert!(got.distance(want) < 0.01, "{line}: {got} is {} m off", got.distance(want));
            // 100 m grid north of the origin lands where PROJ puts that point (within 1 cm).
            let north = DVec3::new(num(6), num(7), num(8));
            let m = p.to_ecef;
            let at = DVec3::new(m[12], m[13], m[14]) + DVec3::new(m[4], m[5], m[6]) * 100.0;
            assert!(at.distance(north) < 0.01, "{line}: 100 m north is {} m off", at.distance(north));
            rows += 1;
        }
        assert!(rows >= 4);
    }

    #[test]
    fn axes_are_orthogonal_and_up_is_the_normal() {
        let [e, n, u] = enu_axes(9.5, 48.7);
        assert!(e.dot(n).abs() < 1e-12 && e.dot(u).abs() < 1e-12 && n.dot(u).abs() < 1e-12);
        let p = ecef(9.5, 48.7, 0.0);
        let q = ecef(9.5, 48.7, 100.0);
        assert!(((q - p) / 100.0).distance(u) < 1e-9);
        assert!((ecef(0.0, 0.0, 0.0).x - A).abs() < 1e-6);
    }

    #[test]
    fn a_scene_without_a_crs_is_not_placed() {
        let frame = SceneFrame::new(None, (0.0, 0.0)).unwrap();
        assert!(frame.placement().unwrap_err().to_string().contains("crs"));
    }
}
