//! Per-species lighting parameters (data only; the formulas live in `sylva-lighting`).

use serde::{Deserialize, Serialize};

/// How the luminance term falls off inside the crown (Colditz): Lum' = f(Lum).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Falloff {
    /// f(x) = x.
    #[default]
    Linear,
    /// f(x) = x²: dense crowns, dark inside.
    Quadratic,
    /// f(x) = √x: open crowns, light reaches deep.
    Sqrt,
}

impl Falloff {
    /// Applies the falloff to a luminance in [0, 1] (input clamped; NaN gives 0).
    pub fn apply(self, x: f32) -> f32 {
        let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
        match self {
            Falloff::Linear => x,
            Falloff::Quadratic => x * x,
            Falloff::Sqrt => x.sqrt(),
        }
    }

    /// Parses `linear`, `quadratic` or `sqrt`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "linear" => Some(Falloff::Linear),
            "quadratic" => Some(Falloff::Quadratic),
            "sqrt" => Some(Falloff::Sqrt),
            _ => None,
        }
    }

    /// Index used by the shaders (0 linear, 1 quadratic, 2 sqrt).
    pub fn index(self) -> u32 {
        self as u32
    }
}

/// A fitted continuous luminance falloff f(x) = clamp(scale · x^gamma + offset, 0, 1), from the
/// ray-traced reference (`sylva reference --fit`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LuminanceFit {
    /// Exponent.
    pub gamma: f32,
    /// Scale.
    pub scale: f32,
    /// Offset.
    pub offset: f32,
}

/// Lighting parameters of a species.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Optics {
    /// Luminance falloff through the crown.
    pub falloff: Falloff,
    /// Weight of light transmitted through leaves and petals (translucency), 0..1.
    pub transmission: f32,
    /// Phong specular strength.
    pub specular: f32,
    /// Phong exponent.
    pub shininess: f32,
    /// Fitted falloff; when set it replaces `falloff` in the renderer.
    #[serde(default)]
    pub fit: Option<LuminanceFit>,
}

impl Default for Optics {
    fn default() -> Self {
        Self { falloff: Falloff::Linear, transmission: 0.5, specular: 0.2, shininess: 20.0, fit: None }
    }
}
