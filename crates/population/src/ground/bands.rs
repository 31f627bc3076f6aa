//! The distance bands of a frame's blades (Deussen et al.): polygons near, then one line a
//! blade thinned to what the blades cover, then none. CPU reference of `band` in
//! `grass_select.wgsl`.

/// A frame's band constants, shared by [`band`] and the GPU.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GroundFrame {
    /// See [`GroundSettings::polygon_distance`].
    pub polygon_distance: f32,
    /// See [`GroundSettings::line_distance`].
    pub line_distance: f32,
    /// Angle of one pixel, radians.
    pub pixel_angle: f32,
    /// Line width in pixels.
    pub line_px: f32,
    /// Share of blades kept by the budget (1: none thinned).
    pub thin: f32,
    /// Candidates per tile: the largest density times a tile's area.
    pub candidates: u32,
    /// See [`super::GroundSettings::coverage`].
    pub coverage: bool,
}

/// How a blade is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Band {
    /// A tapered, curved strip.
    Polygon,
    /// One line.
    Line,
    /// Not at all (thinned away, or beyond the lines).
    None,
}

/// Share of blades drawn as lines at distance `d` for blades `width` wide: the blade's width
/// in pixels over the line's (so lines cover what the blades would), faded out over the last
/// quarter of the line band.
pub fn line_fraction(d: f32, width: f32, f: &GroundFrame) -> f32 {
    let px = width / (d.max(1e-3) * f.pixel_angle * f.line_px);
    let fade = ((f.line_distance - d) / (0.25 * f.line_distance)).clamp(0.0, 1.0);
    px.clamp(0.0, 1.0) * fade * f.thin
}

/// The band of blade `rank` (of `f.candidates` in its tile) of a cover whose blades are
/// `width` wide on average, `d` metres from the eye. The twin of `band` in `grass_select.wgsl`.
pub fn band(d: f32, rank: u32, width: f32, f: &GroundFrame) -> Band {
    let n = f.candidates as f32;
    if d < f.polygon_distance {
        return if (rank as f32) < n * f.thin { Band::Polygon } else { Band::None };
    }
    if d >= f.line_distance {
        return Band::None;
    }
    if (rank as f32) < n * line_fraction(d, width, f) { Band::Line } else { Band::None }
}
