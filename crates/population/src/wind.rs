//! The scene's one wind: a mean speed and the direction it blows from, with gusts. What it
//! does to plants and blades (their displacement at a time) is the renderer's
//! (`sylva_lighting::wind`, CPU reference of `shaders/wind.wgsl`); this is the plain data
//! the scene file, the command line and the frame engine pass along.

/// Wind over the landscape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wind {
    /// Mean speed at crown height, metres a second (0: calm).
    pub speed: f32,
    /// Where it blows from, degrees clockwise from north (−Z), as weather reports give it:
    /// 240 is a west-south-westerly, blowing toward 60°.
    pub direction_deg: f32,
    /// How strongly gusts vary the speed: 0 steady, 1 gusts from still air to twice the mean.
    pub gustiness: f32,
}

/// Fastest mean wind taken (m/s): a violent storm; beyond it plants would break, not sway.
pub const MAX_WIND_SPEED: f32 = 32.0;

impl Wind {
    /// Still air.
    pub const CALM: Wind = Wind { speed: 0.0, direction_deg: 240.0, gustiness: 0.5 };

    /// A wind of `speed` m/s from `direction_deg`, with the default gustiness (0.5);
    /// `None` if either is not finite, the speed is negative or above [`MAX_WIND_SPEED`].
    pub fn new(speed: f32, direction_deg: f32) -> Option<Wind> {
        Wind::with_gusts(speed, direction_deg, 0.5)
    }

    /// A wind of `speed` from `direction_deg` with `gustiness` (0..1); `None` outside the
    /// ranges [`Wind::new`] takes or a gustiness outside 0..1.
    pub fn with_gusts(speed: f32, direction_deg: f32, gustiness: f32) -> Option<Wind> {
        let ok = speed.is_finite()
            && (0.0..=MAX_WIND_SPEED).contains(&speed)
            && direction_deg.is_finite()
            && (0.0..=1.0).contains(&gustiness);
        ok.then_some(Wind { speed, direction_deg: direction_deg.rem_euclid(360.0), gustiness })
    }

    /// Whether anything moves.
    pub fn is_calm(&self) -> bool {
        self.speed <= 0.0
    }

    /// Unit (x, z) of the direction the wind blows toward (the opposite of where it comes
    /// from; north is −Z, east +X).
    pub fn toward(&self) -> [f32; 2] {
        let a = (self.direction_deg + 180.0).to_radians();
        [a.sin(), -a.cos()]
    }
}

impl Default for Wind {
    fn default() -> Self {
        Wind::CALM
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_westerly_blows_toward_the_east() {
        let w = Wind::new(5.0, 270.0).unwrap();
        let [x, z] = w.toward();
        assert!((x - 1.0).abs() < 1e-6 && z.abs() < 1e-6, "{x} {z}");
        // From the north (0°) toward the south (+Z).
        let [x, z] = Wind::new(5.0, 0.0).unwrap().toward();
        assert!(x.abs() < 1e-6 && (z - 1.0).abs() < 1e-6, "{x} {z}");
    }

    #[test]
    fn out_of_range_winds_are_refused() {
        assert!(Wind::new(-1.0, 0.0).is_none());
        assert!(Wind::new(f32::NAN, 0.0).is_none());
        assert!(Wind::new(40.0, 0.0).is_none());
        assert!(Wind::new(3.0, f32::INFINITY).is_none());
        assert!(Wind::with_gusts(3.0, 10.0, 1.5).is_none());
        assert_eq!(Wind::new(3.0, 600.0).unwrap().direction_deg, 240.0);
        assert!(Wind::new(0.0, 240.0).unwrap().is_calm());
    }
}
