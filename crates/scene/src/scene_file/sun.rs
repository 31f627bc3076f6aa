//! `[sun]`: the sun given by azimuth and elevation, or by a date at the scene's place. The
//! place is the scene origin's (its CRS), else `[sun] latitude, longitude`, else the
//! built-in scene's (Konstanz); the date is local to `[sun] timezone`, else the place's.

use anyhow::{Context, Result, bail};

use super::schema::SunSpec;
use crate::crs::SceneFrame;
use crate::solar::when::{Zone, has_offset, parse_instant};
use crate::solar::{Observer, sun_position};

/// The built-in scene's place: Konstanz on Lake Constance, latitude and longitude in
/// degrees, and its time zone.
pub const BUILT_IN_PLACE: (f64, f64, &str) = (47.66, 9.18, "Europe/Berlin");

/// Where a scene's place came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlaceSource {
    /// The scene origin through its CRS.
    Crs,
    /// `[sun] latitude, longitude`.
    File,
    /// The built-in scene's, for a scene that names none.
    BuiltIn,
}

/// Where on the Earth a scene's sun is computed, and the zone its dates are local to.
#[derive(Debug, Clone, PartialEq)]
pub struct SunPlace {
    /// Latitude, degrees north.
    pub latitude: f64,
    /// Longitude, degrees east.
    pub longitude: f64,
    /// Time zone of dates without an offset (IANA name, UTC or ±HH:MM); `None`: such dates
    /// are refused (a scene placed by its CRS or `[sun] latitude` names its zone).
    pub timezone: Option<String>,
    /// Grid north's angle east of true north at the origin (0 without a CRS), degrees: the
    /// sun's grid azimuth is its true azimuth less this.
    pub convergence_deg: f64,
    /// Where the place came from.
    pub source: PlaceSource,
}

impl SunPlace {
    /// The built-in scene's place.
    pub fn built_in() -> Self {
        let (latitude, longitude, tz) = BUILT_IN_PLACE;
        Self { latitude, longitude, timezone: Some(tz.into()), convergence_deg: 0.0, source: PlaceSource::BuiltIn }
    }

    /// The sun (grid azimuth clockwise from the scene's north, refraction-corrected
    /// elevation, degrees) at `date` (see [`parse_instant`]), local to `zone` or the place's.
    pub fn sun_at(&self, date: &str, zone: Option<&str>) -> Result<(f32, f32)> {
        let zone = match zone.or(self.timezone.as_deref()) {
            Some(z) => Zone::parse(z).with_context(|| format!("time zone {z}"))?,
            None if has_offset(date) => Zone::utc(),
            None => bail!(
                "{date}: the scene names no [sun] timezone; give the time an offset (like {date}+02:00 or Z) or the scene a timezone"
            ),
        };
        let unix = parse_instant(date, &zone)?;
        let p = sun_position(unix, &Observer::at(self.latitude, self.longitude));
        Ok(((p.azimuth - self.convergence_deg).rem_euclid(360.0) as f32, p.elevation as f32))
    }
}

/// The scene's place from its CRS and `[sun]`.
pub(super) fn place_of(spec: Option<&SunSpec>, frame: &SceneFrame, ctx: &dyn Fn(&str) -> String) -> Result<SunPlace> {
    let tz = spec.and_then(|s| s.timezone.clone());
    if let Some(t) = &tz {
        Zone::parse(t).with_context(|| ctx("sun.timezone"))?;
    }
    let own = spec.map(|s| (s.latitude, s.longitude));
    let mut place = match own {
        Some((Some(lat), Some(lon))) => {
            if !(lat.is_finite() && (-90.0..=90.0).contains(&lat)) {
                bail!("{}: {lat} must lie in -90..90", ctx("sun.latitude"));
            }
            if !(lon.is_finite() && (-180.0..=180.0).contains(&lon)) {
                bail!("{}: {lon} must lie in -180..180", ctx("sun.longitude"));
            }
            SunPlace { latitude: lat, longitude: lon, timezone: None, convergence_deg: 0.0, source: PlaceSource::File }
        }
        Some((Some(_), None)) | Some((None, Some(_))) => bail!("{}: latitude and longitude go together", ctx("sun")),
        _ => match frame.placement() {
            Ok(p) => SunPlace {
                latitude: p.lon_lat.1,
                longitude: p.lon_lat.0,
                timezone: None,
                convergence_deg: p.convergence_deg,
                source: PlaceSource::Crs,
            },
            Err(_) => SunPlace::built_in(),
        },
    };
    if tz.is_some() {
        place.timezone = tz;
    }
    Ok(place)
}

/// The scene's sun: `[sun] date` at its place, else azimuth and elevation, else `default`.
pub(super) fn sun_of(
    spec: Option<&SunSpec>,
    place: &SunPlace,
    default: (f32, f32),
    ctx: &dyn Fn(&str) -> String,
) -> Result<(f32, f32)> {
    let Some(s) = spec else { return Ok(default) };
    match (&s.date, s.azimuth, s.elevation) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            bail!("{}: give a date or an azimuth and elevation, not both", ctx("sun"))
        }
        (Some(d), None, None) => place.sun_at(d, None).with_context(|| ctx("sun.date")),
        (None, Some(az), Some(el)) => {
            if !az.is_finite() {
                bail!("{}: {az} is not a finite number", ctx("sun.azimuth"));
            }
            if !(el.is_finite() && (-90.0..=90.0).contains(&el)) {
                bail!("{}: {el} must lie in -90..90", ctx("sun.elevation"));
            }
            Ok((az, el))
        }
        (None, None, None) => Ok(default),
        _ => bail!("{}: azimuth and elevation go together", ctx("sun")),
    }
}
