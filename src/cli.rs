//! The command line's value types and parsers: switches, anti-aliasing, occlusion and
//! streaming choices, and the checks every command shares for fields of view, suns and
//! number lists.

/// On or off, for command-line switches such as `--hdr on|off`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    /// Switched on.
    On,
    /// Switched off.
    Off,
}

impl Switch {
    /// Whether it is on.
    pub fn on(self) -> bool {
        self == Switch::On
    }
}

/// Occlusion by coverage (`LodSettings::occlusion`), for `--occlusion`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Occlusion {
    /// On where the scene streams (a landscape's dense forests), off for a resident scene.
    Auto,
    /// Leave out plants hidden behind the crowns and trunks in front of them, in the view and
    /// the shadow maps, and the parts of crowns outside the frame or hidden.
    On,
    /// Draw every plant in the frustum with the points its size asks for.
    Off,
    /// As `on` in the view, but every caster in a shadow map's volume is drawn: the truth
    /// the shadow maps' occlusion is measured against.
    View,
}

impl Occlusion {
    /// Whether occlusion is on for a scene that streams (`streamed`) or not.
    pub fn resolve(self, streamed: bool) -> bool {
        match self {
            Occlusion::Auto => streamed,
            Occlusion::On | Occlusion::View => true,
            Occlusion::Off => false,
        }
    }

    /// Whether the shadow maps' casters are occluded where occlusion is on.
    pub fn casters(self) -> bool {
        self != Occlusion::View
    }
}

/// Streaming of a scene's sources, for `--stream`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StreamChoice {
    /// Stream when the sources hold more plants than `[stream] budget`.
    Auto,
    /// Stream GeoPackage inventories and areas whatever their size.
    On,
    /// Keep every plant resident.
    Off,
}

impl StreamChoice {
    /// The scene loader's mode.
    pub fn mode(self) -> sylva_scene::StreamMode {
        match self {
            StreamChoice::Auto => sylva_scene::StreamMode::Auto,
            StreamChoice::On => sylva_scene::StreamMode::On,
            StreamChoice::Off => sylva_scene::StreamMode::Off,
        }
    }
}

/// Frames a TAA still is drawn over: a jitter cycle, so that every offset contributes.
pub const TAA_STILL_FRAMES: usize = 16;

/// Anti-aliasing of the frame, for `--aa`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Aa {
    /// One sample per pixel, alpha test by discard.
    None,
    /// 2× MSAA with alpha-to-coverage.
    Msaa2,
    /// 4× MSAA with alpha-to-coverage.
    Msaa4,
    /// 8× MSAA with alpha-to-coverage.
    Msaa8,
    /// Temporal: a jittered projection, the history reprojected by depth and clamped to
    /// the neighbourhood. A still converges over 16 frames.
    Taa,
}

impl Aa {
    /// Samples per pixel.
    pub fn samples(self) -> u32 {
        match self {
            Aa::None => 1,
            Aa::Msaa2 => 2,
            Aa::Msaa4 => 4,
            Aa::Msaa8 => 8,
            Aa::Taa => 1,
        }
    }

    /// Whether it is temporal.
    pub fn temporal(self) -> bool {
        self == Aa::Taa
    }

    /// Frames a still is accumulated over (one for a method without history).
    pub fn still_frames(self) -> usize {
        if self.temporal() { TAA_STILL_FRAMES } else { 1 }
    }
}

/// Checks a vertical field of view in degrees, for every command that takes one (below a
/// tenth of a degree the projection degenerates to a flat frame).
pub fn check_fov(fov: f32, what: &str) -> anyhow::Result<()> {
    anyhow::ensure!((0.1..=179.0).contains(&fov), "{what} {fov}: must be in 0.1..179 degrees");
    Ok(())
}

/// Checks a sun (azimuth, elevation) in degrees: finite, elevation within −90..90, as scene
/// files require.
pub fn check_sun(sun: (f32, f32), what: &str) -> anyhow::Result<()> {
    anyhow::ensure!(
        sun.0.is_finite() && (-90.0..=90.0).contains(&sun.1),
        "{what} {},{}: the elevation must lie in -90..90 degrees",
        sun.0,
        sun.1
    );
    Ok(())
}

/// Parses `A,B` into two finite numbers (for command-line arguments).
pub fn parse_pair_arg(s: &str) -> Result<(f32, f32), String> {
    let v = parse_numbers(s)?;
    match v[..] {
        [a, b] => Ok((a, b)),
        _ => Err(format!("`{s}`: expected two finite numbers like 135,35")),
    }
}

/// Parses `A,B` into two finite f64 numbers (coordinates in a CRS, where f32 is too coarse).
pub fn parse_pair64_arg(s: &str) -> Result<(f64, f64), String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{s}`: expected two numbers like 512150.5,5400149.5"))?;
    match v[..] {
        [a, b] if a.is_finite() && b.is_finite() => Ok((a, b)),
        _ => Err(format!("`{s}`: expected two finite numbers like 512150.5,5400149.5")),
    }
}

/// Parses `X,Y,Z` into a vector of three finite numbers (for command-line arguments).
pub fn parse_vec3_arg(s: &str) -> Result<glam::Vec3, String> {
    let v = parse_numbers(s)?;
    match v[..] {
        [x, y, z] => Ok(glam::Vec3::new(x, y, z)),
        _ => Err(format!("`{s}`: expected three finite numbers like 0,1.7,80")),
    }
}

fn parse_numbers(s: &str) -> Result<Vec<f32>, String> {
    let v: Vec<f32> =
        s.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().map_err(|e| format!("`{s}`: {e}"))?;
    if v.iter().all(|x| x.is_finite()) { Ok(v) } else { Err(format!("`{s}`: numbers must be finite")) }
}

/// The sun of `--date` at a scene's place (azimuth, elevation in degrees), saying once on
/// standard error when a scene file names no place and the built-in scene's is taken.
pub fn sun_of_date(place: &sylva_scene::SunPlace, date: &str, scene_file: bool) -> anyhow::Result<(f32, f32)> {
    if scene_file && place.source == sylva_scene::PlaceSource::BuiltIn {
        eprintln!(
            "sylva: the scene has no crs and no [sun] latitude/longitude: its sun is computed at the built-in scene's place, {}° N {}° E ({})",
            place.latitude,
            place.longitude,
            place.timezone.as_deref().unwrap_or("UTC")
        );
    }
    anyhow::Context::with_context(place.sun_at(date, None), || format!("--date {date}"))
}

/// `--year` is for a scene file's inventories: the built-in scene has none to grow.
pub fn check_year_flag(year: Option<f64>, scene_file: bool) -> anyhow::Result<()> {
    if let Some(y) = year {
        if !scene_file {
            anyhow::bail!(
                "--year {y}: applies to a scene file's inventories (--scene FILE); the built-in scene has none"
            );
        }
        sylva_scene::check_year(y, "--year")?;
    }
    Ok(())
}

/// The day of the year of `--date` (the leaves' season), naming the flag when it is no date.
pub fn day_of(date: &str) -> anyhow::Result<f32> {
    anyhow::Context::with_context(sylva_scene::day_of_year(date), || format!("--date {date}"))
}

/// The physical atmosphere of a scene's `[atmosphere]` under `--atmosphere` (`None`: the
/// analytic sky): the flag wins, else the file's `enabled`; the haze from its visibility or
/// turbidity, else a clear rural day's.
pub fn atmosphere_of(air: &sylva_scene::Air, flag: Option<Switch>) -> Option<sylva_lighting::atmosphere::Atmosphere> {
    use sylva_lighting::atmosphere::Atmosphere;
    if !flag.map_or(air.enabled, Switch::on) {
        return None;
    }
    let albedo = air.ground_albedo.unwrap_or(Atmosphere::default().ground_albedo);
    Some(match (air.visibility_km, air.turbidity) {
        (_, Some(t)) => Atmosphere::from_turbidity(t, albedo),
        (Some(v), None) => Atmosphere::from_visibility_km(v, albedo),
        (None, None) => Atmosphere { ground_albedo: albedo, ..Atmosphere::default() },
    })
}

/// The renderer's sun colour for a sun at `elevation_deg`: the clear-sky direct beam
/// (`sylva_scene::solar::beam`), scaled so that a sun at 40° has the renderer's default
/// green (0.93); warm and dim toward the horizon, near white at noon, black once set.
pub fn sun_colour(elevation_deg: f32) -> glam::Vec3 {
    let sky = sylva_scene::solar::beam::ClearSky::default();
    let reference = sky.sun_rgb(40.0)[1];
    let c = sky.sun_rgb(f64::from(elevation_deg)).map(|v| (v / reference * 0.93) as f32);
    glam::Vec3::from(c)
}

/// `--wind` and `--gustiness`, shared by render, fly and view.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct WindArgs {
    /// The wind the plants and the meadow move in: `SPEED,DIRECTION`, metres a second and
    /// the degrees from north it blows from (`6,240`: a west-south-westerly; `0,240`: calm).
    /// Default: the scene file's `[wind]`, else calm.
    #[arg(long, value_parser = parse_wind, allow_hyphen_values = true)]
    pub wind: Option<(f32, f32)>,
    /// How strongly gusts vary the wind, 0 (steady) to 1 (default: the scene's, else 0.5).
    #[arg(long)]
    pub gustiness: Option<f32>,
}

impl WindArgs {
    /// The wind these flags give over the scene's own.
    pub fn resolve(&self, scene: sylva_population::Wind) -> anyhow::Result<sylva_population::Wind> {
        let (speed, direction) = self.wind.unwrap_or((scene.speed, scene.direction_deg));
        let gustiness = self.gustiness.unwrap_or(scene.gustiness);
        if !(0.0..=1.0).contains(&gustiness) {
            anyhow::bail!("--gustiness {gustiness}: must lie in 0..1");
        }
        sylva_population::Wind::with_gusts(speed, direction, gustiness)
            .ok_or_else(|| anyhow::anyhow!("--wind {speed},{direction}: out of range"))
    }
}

/// `SPEED,DIRECTION` of `--wind`.
fn parse_wind(s: &str) -> Result<(f32, f32), String> {
    let (a, b) = s.split_once(',').ok_or("expected SPEED,DIRECTION (m/s, degrees from north), e.g. 6,240")?;
    let speed: f32 = a.trim().parse().map_err(|_| format!("speed {a:?} is no number"))?;
    let direction: f32 = b.trim().parse().map_err(|_| format!("direction {b:?} is no number"))?;
    if !(0.0..=sylva_population::MAX_WIND_SPEED).contains(&speed) {
        return Err(format!("speed {speed} m/s must lie in 0..{}", sylva_population::MAX_WIND_SPEED));
    }
    if !direction.is_finite() {
        return Err(format!("direction {direction} must be degrees from north"));
    }
    Ok((speed, direction))
}

/// Where the atmosphere's tables are kept between runs (see
/// `sylva_lighting::atmosphere::cache`): `SYLVA_CACHE_DIR` if set (empty or `off`: kept in
/// memory only), else `$XDG_CACHE_HOME/sylva`, else `$HOME/.cache/sylva`.
pub fn cache_dir_from_env() -> Option<std::path::PathBuf> {
    use std::path::PathBuf;
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
    if let Some(v) = std::env::var_os("SYLVA_CACHE_DIR") {
        return (!v.is_empty() && v != "off").then(|| PathBuf::from(v));
    }
    var("XDG_CACHE_HOME")
        .map(|x| PathBuf::from(x).join("sylva"))
        .or_else(|| var("HOME").map(|h| PathBuf::from(h).join(".cache/sylva")))
}
