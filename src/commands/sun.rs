//! `sylva sun`: the sun's azimuth and elevation at a date and a place by NREL's SPA, and its
//! colour through a clear sky, printed or written as JSON.

use std::path::PathBuf;

use anyhow::{Context, Result, bail, ensure};
use sylva_scene::solar::when::{Zone, parse_instant};
use sylva_scene::solar::{Observer, sun_position};

use sylva_scene::BUILT_IN_PLACE;

/// Arguments of `sylva sun`.
#[derive(clap::Args, Debug)]
pub struct SunArgs {
    /// `YYYY-MM-DD` (12:00 local time) or `YYYY-MM-DDTHH:MM[:SS]`, with an optional `Z` or
    /// `±HH:MM` offset.
    #[arg(long)]
    pub date: String,
    /// A scene file: the sun at its origin (its CRS, else its `[sun] latitude/longitude`),
    /// dates local to its `[sun] timezone`.
    #[arg(long, conflicts_with_all = ["lat", "lon"])]
    pub scene: Option<PathBuf>,
    /// Latitude in degrees north (with --lon); default: the built-in scene's, Konstanz.
    #[arg(long, allow_hyphen_values = true)]
    pub lat: Option<f64>,
    /// Longitude in degrees east (with --lat).
    #[arg(long, allow_hyphen_values = true)]
    pub lon: Option<f64>,
    /// Time zone of the date: an IANA name (Europe/Berlin), UTC or ±HH:MM; default: the
    /// built-in place's Europe/Berlin without --lat/--lon, UTC with them.
    #[arg(long, allow_hyphen_values = true)]
    pub timezone: Option<String>,
    /// Height above sea level, metres.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub elevation: f64,
    /// Air pressure for refraction, hPa.
    #[arg(long, default_value_t = 1013.25)]
    pub pressure: f64,
    /// Air temperature for refraction, °C.
    #[arg(long, default_value_t = 12.0, allow_hyphen_values = true)]
    pub temperature: f64,
    /// ΔT = TT − UT in seconds.
    #[arg(long, default_value_t = 67.0, allow_hyphen_values = true)]
    pub delta_t: f64,
    /// Ångström turbidity of the air for the sun's colour (0.02 clean … 0.3 hazy).
    #[arg(long, default_value_t = 0.05)]
    pub turbidity: f64,
    /// Write JSON here (`-`: standard output) instead of the line.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

fn finite_in(v: f64, range: std::ops::RangeInclusive<f64>, what: &str) -> Result<()> {
    ensure!(v.is_finite() && range.contains(&v), "{what} {v}: must lie in {}..{}", range.start(), range.end());
    Ok(())
}

/// Runs `sylva sun`.
pub fn sun(a: &SunArgs) -> Result<()> {
    let place = match &a.scene {
        Some(f) => Some(sylva_scene::LoadedScene::load(Some(f), 0)?.place),
        None => None,
    };
    let (lat, lon, default_zone) = match (&place, a.lat, a.lon) {
        (Some(p), _, _) => (p.latitude, p.longitude, p.timezone.as_deref().unwrap_or("")),
        (None, Some(lat), Some(lon)) => (lat, lon, "UTC"),
        (None, None, None) => BUILT_IN_PLACE,
        _ => bail!("--lat and --lon go together"),
    };
    if place.as_ref().is_some_and(|p| p.source == sylva_scene::PlaceSource::BuiltIn) {
        eprintln!("sylva: the scene has no crs and no [sun] latitude/longitude: the built-in scene's place is taken");
    }
    finite_in(lat, -90.0..=90.0, "--lat")?;
    finite_in(lon, -180.0..=180.0, "--lon")?;
    finite_in(a.elevation, -500.0..=9000.0, "--elevation")?;
    finite_in(a.pressure, 1.0..=1100.0, "--pressure")?;
    finite_in(a.temperature, -90.0..=60.0, "--temperature")?;
    finite_in(a.delta_t, -100_000.0..=100_000.0, "--delta-t")?;
    finite_in(a.turbidity, 0.0..=2.0, "--turbidity")?;
    let mut zone_name = a.timezone.as_deref().unwrap_or(default_zone);
    if zone_name.is_empty() {
        ensure!(
            sylva_scene::solar::when::has_offset(&a.date),
            "--date {}: the scene names no [sun] timezone; give --timezone or an offset (like {}+02:00)",
            a.date,
            a.date
        );
        zone_name = "UTC";
    }
    let zone = Zone::parse(zone_name).context("--timezone")?;
    let unix = parse_instant(&a.date, &zone).context("--date")?;
    let o = Observer {
        latitude: lat,
        longitude: lon,
        elevation: a.elevation,
        pressure: a.pressure,
        temperature: a.temperature,
        delta_t: a.delta_t,
    };
    let p = sun_position(unix, &o);
    // The direct beam through the renderer's physical atmosphere of this turbidity, relative
    // to the sun above the air, along the apparent (refracted) elevation.
    let air = sylva_lighting::atmosphere::Atmosphere::from_turbidity(a.turbidity, 0.2);
    let tables = sylva_lighting::atmosphere::reference::Tables::transmittance_only(air.coefficients());
    let r = sylva_lighting::atmosphere::BOTTOM_RADIUS + (a.elevation / 1000.0).max(0.0);
    let rgb = tables.sun_transmittance(r, p.elevation.to_radians().sin()).to_array();
    match &a.json {
        None => crate::outln!(
            "azimuth {:.4}°, elevation {:.4}° (zenith {:.4}°) at {lat}°, {lon}°; sun colour {:.3}, {:.3}, {:.3}",
            p.azimuth,
            p.elevation,
            p.zenith,
            rgb[0],
            rgb[1],
            rgb[2]
        ),
        Some(path) => {
            let v = serde_json::json!({
                "azimuth_deg": p.azimuth,
                "elevation_deg": p.elevation,
                "zenith_deg": p.zenith,
                "sun_rgb": rgb,
                "unix_time": unix,
                "latitude": lat,
                "longitude": lon,
                "timezone": zone_name,
                "grid_azimuth_deg": place.as_ref().map(|pl| (p.azimuth - pl.convergence_deg).rem_euclid(360.0)),
            });
            let text = serde_json::to_string_pretty(&v)?;
            if path.as_os_str() == "-" {
                crate::outln!("{text}")
            } else {
                crate::output::write_bytes(format!("{text}\n").as_bytes(), path)
            }
        }
    }
}
