//! `[atmosphere]`: the air of the scene's physical sky — how hazy (visibility in km, or
//! Ångström's turbidity β) and what the ground reflects — or `enabled = false` for the
//! analytic sky.

use anyhow::{Result, bail};
use serde::Deserialize;

/// `[atmosphere]` as written.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct AirSpec {
    pub(super) enabled: Option<bool>,
    pub(super) visibility: Option<f64>,
    pub(super) turbidity: Option<f64>,
    pub(super) ground_albedo: Option<f64>,
}

/// A scene's air; `None` fields keep the renderer's defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Air {
    /// Whether the physical atmosphere is drawn (else the analytic sky and fog).
    pub enabled: bool,
    /// Meteorological visibility at the ground, km.
    pub visibility_km: Option<f64>,
    /// Ångström's turbidity β (aerosol optical depth at 1 µm).
    pub turbidity: Option<f64>,
    /// Diffuse albedo of the ground, 0 to 1.
    pub ground_albedo: Option<f64>,
}

impl Default for Air {
    fn default() -> Self {
        Air { enabled: true, visibility_km: None, turbidity: None, ground_albedo: None }
    }
}

/// The checked `[atmosphere]`.
pub(super) fn air_of(spec: Option<&AirSpec>, ctx: &dyn Fn(&str) -> String) -> Result<Air> {
    let Some(s) = spec else { return Ok(Air::default()) };
    if s.visibility.is_some() && s.turbidity.is_some() {
        bail!("{}: give visibility or turbidity, not both (each sets the haze)", ctx("atmosphere"));
    }
    if let Some(v) = s.visibility
        && !(v.is_finite() && (0.1..=1000.0).contains(&v))
    {
        bail!("{}: {v} km must lie in 0.1..1000", ctx("atmosphere.visibility"));
    }
    if let Some(t) = s.turbidity
        && !(t.is_finite() && (0.0..=2.0).contains(&t))
    {
        bail!("{}: {t} must lie in 0..2 (Ångström's β: 0.02 clean, 0.05 rural, 0.2 hazy)", ctx("atmosphere.turbidity"));
    }
    if let Some(a) = s.ground_albedo
        && !(a.is_finite() && (0.0..=1.0).contains(&a))
    {
        bail!("{}: {a} must lie in 0..1", ctx("atmosphere.ground_albedo"));
    }
    Ok(Air {
        enabled: s.enabled.unwrap_or(true),
        visibility_km: s.visibility,
        turbidity: s.turbidity,
        ground_albedo: s.ground_albedo,
    })
}
