//! The arguments of `sylva fly`: its range of frames for a shard of a farm and its time-lapse.

use std::path::PathBuf;

/// Arguments of `sylva fly`.
#[derive(clap::Args, Debug)]
pub struct FlyArgs {
    /// Scene file (TOML, see data/scenes/); default: the built-in scene.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Plants of the built-in scene (ignored with --scene).
    #[arg(long, default_value_t = 4000)]
    pub plants: usize,
    /// Frames along the path.
    #[arg(long, default_value_t = 120)]
    pub frames: usize,
    /// Frame width.
    #[arg(long, default_value_t = 800)]
    pub width: u32,
    /// Frame height.
    #[arg(long, default_value_t = 450)]
    pub height: u32,
    /// Output folder.
    #[arg(long, default_value = "fly")]
    pub out: PathBuf,
    /// Effects (as for `render`).
    #[arg(long, default_value = "all")]
    pub effects: String,
    /// Level-of-detail quality (1 default).
    #[arg(long, default_value_t = 1.0)]
    pub quality: f32,
    /// Do not write the frame PNGs (profile only).
    #[arg(long)]
    pub no_frames: bool,
    /// HDR rendering with automatic exposure and tone mapping (`off`: the 8-bit path).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub hdr: crate::cli::Switch,
    /// Reuse the sun's shadow map while the view slice and the eye stay inside it (`off`:
    /// draw it every frame; see `bench frame`).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub shadow_cache: crate::cli::Switch,
    /// Leave out plants hidden behind the crowns and trunks in front of them, in the view
    /// and the shadow maps, and the parts of crowns outside the frame or hidden (`auto`:
    /// where the scene streams; see `bench lod --occlusion`).
    #[arg(long, value_enum, default_value_t = crate::cli::Occlusion::Auto)]
    pub occlusion: crate::cli::Occlusion,
    /// Anti-aliasing: TAA, none, or MSAA with alpha-to-coverage for leaves (see `bench aa`).
    #[arg(long, value_enum, default_value_t = crate::cli::Aa::Taa)]
    pub aa: crate::cli::Aa,
    /// Ground vegetation of the scene's cover (`off`: bare, painted ground; see `bench ground`).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub ground: crate::cli::Switch,
    /// Also encode the walk as an H.264 video (MP4) with the system's ffmpeg, while rendering.
    #[arg(long)]
    pub video: Option<PathBuf>,
    /// Frames per second of the walk: frame i is at i / fps seconds (the wind's time) and
    /// the video plays at this rate.
    #[arg(long, default_value_t = 30)]
    pub fps: u32,
    /// The wind (`--wind`, `--gustiness`).
    #[command(flatten)]
    pub wind: crate::cli::WindArgs,
    /// Hold the camera at the walk's start: a still camera watching the wind (the frames'
    /// times run on).
    #[arg(long)]
    pub hold: bool,
    /// Stream the scene's sources by cells around the walker (`auto`: past the scene's
    /// `[stream] budget`).
    #[arg(long, value_enum, default_value_t = crate::cli::StreamChoice::Auto)]
    pub stream: crate::cli::StreamChoice,
    /// A streamed scene's plants beyond its reach drawn to `[stream] far` from the far-field
    /// cache beside the scene (built at the first start, or by `sylva scene pack`).
    #[arg(long, value_enum, default_value_t = crate::cli::Switch::On)]
    pub far: crate::cli::Switch,
    /// The sun of a date at the scene's place (NREL's SPA): `YYYY-MM-DD` (12:00 local) or
    /// `YYYY-MM-DDTHH:MM[:SS]` with an optional `±HH:MM`; overrides the scene file's sun.
    #[arg(long)]
    pub date: Option<String>,
    /// The year the scene file's inventories are drawn in (trees grown from the survey,
    /// planted or felled; default: the file's `[time] year`, else as surveyed).
    #[arg(long)]
    pub year: Option<f64>,
    /// The physical atmosphere: the sun's colour through the air, the sky, its SH light and
    /// the aerial perspective from one model of the air (`off`: the analytic sky and fixed
    /// fog; default: the scene's `[atmosphere]`, on).
    #[arg(long, value_enum)]
    pub atmosphere: Option<crate::cli::Switch>,
    /// Move the sun through the day of `--date` over the walk's frames, `HH:MM..HH:MM` local
    /// time (first frame at the start, last at the end); the shadow maps follow every frame.
    #[arg(long, value_parser = parse_time_lapse)]
    pub time_lapse: Option<(u32, u32)>,
    /// Render only frames A to B of the walk (B exclusive), as a shard of a farm: the same
    /// files as a whole fly for those frames, named by their index in the walk.
    #[arg(long, value_parser = parse_range)]
    pub range: Option<std::ops::Range<usize>>,
    /// Frames of the walk before `--range`'s first drawn and discarded, so that what
    /// depends on earlier frames (TAA history, automatic exposure, the shadow cache,
    /// streamed cells) is as a whole fly has it (see `DEFAULT_WARMUP`).
    #[arg(long, default_value_t = DEFAULT_WARMUP)]
    pub warmup: usize,
}

/// Warm-up frames of a shard by default: the automatic exposure remembers 16 frames
/// (`sylva_lighting::EXPOSURE_WINDOW`), so from 15 on a shard's exposure is a whole fly's,
/// and the TAA history keeps 0.9¹⁶ = 19 % of what came before, under the frame's own
/// colour range. `bench farm` measures shard frames against a whole fly's
/// (docs/PERFORMANCE.md).
pub const DEFAULT_WARMUP: usize = 16;

/// Parses `A..B` (frame indices, B exclusive) for `--range`.
pub fn parse_range(s: &str) -> Result<std::ops::Range<usize>, String> {
    let (a, b) = s.split_once("..").ok_or_else(|| format!("`{s}`: expected A..B, like 0..60"))?;
    let num = |x: &str| x.trim().parse::<usize>().map_err(|e| format!("`{s}`: {e}"));
    let (a, b) = (num(a)?, num(b)?);
    if a >= b {
        return Err(format!("`{s}`: the range is empty (B is exclusive)"));
    }
    Ok(a..b)
}

impl FlyArgs {
    /// The frames this run writes: `--range`, or the whole walk.
    pub fn frame_range(&self) -> std::ops::Range<usize> {
        self.range.clone().unwrap_or(0..self.frames)
    }
}

/// Parses `HH:MM..HH:MM` into seconds after midnight.
pub fn parse_time_lapse(s: &str) -> Result<(u32, u32), String> {
    let clock = |t: &str| -> Result<u32, String> {
        let (h, m) = t.trim().split_once(':').ok_or_else(|| format!("`{t}`: expected HH:MM"))?;
        let (h, m): (u32, u32) = (
            h.parse().map_err(|_| format!("`{t}`: expected HH:MM"))?,
            m.parse().map_err(|_| format!("`{t}`: expected HH:MM"))?,
        );
        if h > 24 || m > 59 || (h == 24 && m > 0) {
            return Err(format!("`{t}`: not a time of day"));
        }
        Ok(h * 3600 + m * 60)
    };
    let (a, b) = s.split_once("..").ok_or_else(|| format!("`{s}`: expected HH:MM..HH:MM, like 06:00..21:00"))?;
    let (a, b) = (clock(a)?, clock(b)?);
    if a >= b {
        return Err(format!("`{s}`: the end must come after the start"));
    }
    Ok((a, b))
}

#[cfg(test)]
mod tests {
    use super::parse_time_lapse;

    #[test]
    fn time_lapses_are_two_times_of_day_in_order() {
        assert_eq!(parse_time_lapse("06:00..21:30"), Ok((6 * 3600, 21 * 3600 + 1800)));
        for bad in ["06:00", "21:00..06:00", "6..7", "25:00..26:00", "06:00..06:00"] {
            assert!(parse_time_lapse(bad).is_err(), "{bad}");
        }
    }
}
