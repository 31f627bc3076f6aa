//! The sun of a walk's frames: the scene's or `--date`'s, or with `--time-lapse` moving
//! through the day over the walk, each frame's a function of its index (as a shard needs).

use anyhow::{Result, bail, ensure};
use glam::Vec3;
use sylva_lighting::FrameSettings;
use sylva_scene::LoadedScene;

use crate::fly::FlyArgs;

/// The sun of every frame of a walk.
pub(crate) struct WalkSun {
    /// Toward the sun and its colour when it does not move.
    fixed: (Vec3, Option<Vec3>),
    /// `--time-lapse`: the day (`YYYY-MM-DD`) and the seconds after local midnight of the
    /// walk's first and last frames.
    lapse: Option<(String, u32, u32)>,
    place: sylva_scene::SunPlace,
}

impl WalkSun {
    /// The sun `a` asks for over `loaded`'s walk (its `sun` already follows `--date`).
    pub(crate) fn new(a: &FlyArgs, loaded: &LoadedScene) -> Result<Self> {
        let colour = a.date.as_ref().map(|_| crate::cli::sun_colour(loaded.sun.1));
        let fixed = (FrameSettings::sun_direction(loaded.sun.0, loaded.sun.1), colour);
        let lapse = match (a.time_lapse, &a.date) {
            (None, _) => None,
            (Some(_), None) => bail!("--time-lapse: needs --date for the day (YYYY-MM-DD)"),
            (Some((from, to)), Some(d)) => {
                let day = d.split(['T', ' ']).next().unwrap_or(d).to_string();
                ensure!(day.len() == 10, "--date {d}: expected YYYY-MM-DD for the day of --time-lapse");
                Some((day, from, to))
            }
        };
        Ok(Self { fixed, lapse, place: loaded.place.clone() })
    }

    /// Toward the sun of frame `i` of `frames`, and its colour (`None`: the renderer's
    /// default).
    pub(crate) fn at(&self, i: usize, frames: usize) -> Result<(Vec3, Option<Vec3>)> {
        let Some((day, from, to)) = &self.lapse else { return Ok(self.fixed) };
        let share = if frames > 1 { i as f64 / (frames - 1) as f64 } else { 0.0 };
        let t = (*from as f64 + share * (*to - *from) as f64).round() as u32;
        let (h, m, s) = (t / 3600, t / 60 % 60, t % 60);
        let when = if h == 24 { format!("{day}T23:59:59") } else { format!("{day}T{h:02}:{m:02}:{s:02}") };
        let (az, el) = self.place.sun_at(&when, None)?;
        Ok((FrameSettings::sun_direction(az, el), Some(crate::cli::sun_colour(el))))
    }

    /// Whether the sun moves from frame to frame.
    pub(crate) fn moves(&self) -> bool {
        self.lapse.is_some()
    }
}
