//! The CPU reference of every shading formula (after Colditz). Each function has a WGSL twin
//! of the same name in `shaders/model.wgsl`; a GPU test holds the two together.
//!
//! Conventions: vectors need not be unit length (they are normalised here); a zero vector
//! and non-finite input give a defined, finite answer, documented per function. Arithmetic
//! is done in f64 inside.

use glam::{DVec3, Vec3};

pub use sylva_plants::{Falloff, LuminanceFit};

/// The continuous falloff family fitted to the ray-traced reference:
/// clamp(scale · x^gamma + offset, 0, 1) with x clamped to [0, 1] (NaN counts as 0) and
/// gamma below 0.01 treated as 0.01.
pub fn fitted_falloff(x: f32, gamma: f32, scale: f32, offset: f32) -> f32 {
    let x = clamp01(x as f64);
    let g = if gamma.is_nan() { 1.0 } else { (gamma as f64).max(0.01) };
    clamp01(scale as f64 * x.powf(g) + offset as f64) as f32
}

fn unit(v: Vec3) -> Option<DVec3> {
    let d = v.as_dvec3();
    let l = d.length();
    (l.is_finite() && l > 1e-30).then(|| d / l)
}

fn clamp01(x: f64) -> f64 {
    if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) }
}

/// Leaf translucency as an RGB shift (Colditz, table of Fig. 10). Channels are clamped to
/// [0, 1] first (NaN counts as 0). If green is the largest (ties go to green, then red):
/// d = 1 − G, G = 1, R += d. Else if red is largest: d = 1 − R, R = 1, G += d. Else (blue):
/// d = 1 − B, B = 1, R += d/2, G += d/2. The result is clamped to [0, 1].
pub fn translucency(c: Vec3) -> Vec3 {
    let (r, g, b) = (clamp01(c.x as f64), clamp01(c.y as f64), clamp01(c.z as f64));
    let (r, g, b) = if g >= r && g >= b {
        let d = 1.0 - g;
        (r + d, 1.0, b)
    } else if r >= b {
        let d = 1.0 - r;
        (1.0, g + d, b)
    } else {
        let d = 1.0 - b;
        (r + d * 0.5, g + d * 0.5, 1.0)
    };
    Vec3::new(clamp01(r) as f32, clamp01(g) as f32, clamp01(b) as f32)
}

/// The luminance term before falloff: with O = p − center and L the unit sun direction,
/// len_ak = |O|·|cos α|, Lum = 0.5 ± len_ak / D (plus where cos α ≥ 0), clamped to [0, 1].
/// Equivalently 0.5 + (O·L)/D. Defined answers: 0.5 when |O| = 0, when `diameter` ≤ 0 or is
/// not finite (a degenerate sphere says nothing about the crown), and when `to_sun` is zero.
pub fn luminance(p: Vec3, center: Vec3, diameter: f32, to_sun: Vec3) -> f32 {
    let d = diameter as f64;
    let Some(l) = unit(to_sun) else { return 0.5 };
    if !(d.is_finite() && d > 0.0) {
        return 0.5;
    }
    let o = p.as_dvec3() - center.as_dvec3();
    if !o.is_finite() || o.length_squared() == 0.0 {
        return 0.5;
    }
    let len_o = o.length();
    let cos_a = o.dot(l) / len_o;
    let len_ak = (len_o * cos_a).abs();
    let lum = if cos_a >= 0.0 { 0.5 + len_ak / d } else { 0.5 - len_ak / d };
    clamp01(lum) as f32
}

/// Diffuse with interval shift: clamp((N·L + s) / (1 + s), 0, 1). s = 1 is half-Lambert,
/// s = 0 plain Lambert; negative s is treated as 0. NaN input gives 0.
pub fn wrap_diffuse(n_dot_l: f32, shift: f32) -> f32 {
    let s = if shift.is_nan() { 0.0 } else { (shift as f64).max(0.0) };
    if s.is_infinite() {
        return if n_dot_l.is_nan() { 0.0 } else { 1.0 };
    }
    clamp01((n_dot_l as f64 + s) / (1.0 + s)) as f32
}

/// Sun visibility: Vis = S + (1 − S)·Lum', with both clamped to [0, 1]. Attenuation by the
/// luminance term happens only where the shadow map says shadow.
pub fn sun_visibility(shadow: f32, lum: f32) -> f32 {
    let s = clamp01(shadow as f64);
    let l = clamp01(lum as f64);
    clamp01(s + (1.0 - s) * l) as f32
}

/// Extinction coefficient of a sward's blades (leaning at random: the light they intercept per
/// unit leaf area, after Monsi & Saeki's canopy light law).
pub const SWARD_EXTINCTION: f64 = 0.5;

/// Light reaching a point `depth` of the way down into a sward (0 at its top, 1 on the ground)
/// whose leaf area index is `lai`: the luminance term's idea applied to a layer, as
/// Beer–Lambert extinction through the blades above, exp(−K·LAI·depth). Blades darken toward
/// the base of the sward. Defined answers: depth clamped to [0, 1] (NaN: the top), `lai` ≤ 0 or
/// NaN gives 1 (no sward), an infinite `lai` gives 0 below the top.
pub fn sward_light(depth: f32, lai: f32) -> f32 {
    let d = clamp01(depth as f64);
    let lai = lai as f64;
    if lai.is_nan() || lai <= 0.0 || d == 0.0 {
        return 1.0;
    }
    if lai.is_infinite() {
        return 0.0;
    }
    (-SWARD_EXTINCTION * lai * d).exp() as f32
}

/// Normal alignment for two-sided leaves: the unit normal flipped toward the viewer when
/// N·V < 0. A zero normal gives +Y; a zero `to_eye` leaves the normal as it is.
pub fn align_normal(n: Vec3, to_eye: Vec3) -> Vec3 {
    let Some(n) = unit(n) else { return Vec3::Y };
    match unit(to_eye) {
        Some(v) if n.dot(v) < 0.0 => (-n).as_vec3(),
        _ => n.as_vec3(),
    }
}

/// Phong specular: max(R·V, 0)^shininess with R the sun direction mirrored about N; zero
/// where the surface faces away from the sun or any vector is zero. Shininess below 1 is 1.
pub fn phong_specular(n: Vec3, to_sun: Vec3, to_eye: Vec3, shininess: f32) -> f32 {
    let (Some(n), Some(l), Some(v)) = (unit(n), unit(to_sun), unit(to_eye)) else {
        return 0.0;
    };
    let ndl = n.dot(l);
    if ndl <= 0.0 {
        return 0.0;
    }
    let r = 2.0 * ndl * n - l;
    let e = if shininess.is_nan() { 1.0 } else { (shininess as f64).max(1.0) };
    clamp01(r.dot(v).max(0.0).powf(e)) as f32
}

/// ACES filmic tone curve (Narkowicz 2015 fit) per channel, for HDR output: maps [0, ∞) to
/// [0, 1) with a toe and a soft shoulder. NaN and negative input give 0; input is capped at 6e4.
pub fn aces_tonemap(c: Vec3) -> Vec3 {
    let f = |x: f32| {
        let x = if x.is_nan() { 0.0 } else { (x as f64).clamp(0.0, 6.0e4) };
        clamp01((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)) as f32
    };
    Vec3::new(f(c.x), f(c.y), f(c.z))
}

/// Which terms of the model are on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Effects {
    /// Constant ambient light.
    pub ambient: bool,
    /// Diffuse sun light.
    pub diffuse: bool,
    /// Interval shift of the diffuse term (off: plain Lambert).
    pub shift: bool,
    /// Phong specular.
    pub specular: bool,
    /// Two-sided normal alignment toward the viewer.
    pub align: bool,
    /// Shadow map.
    pub shadows: bool,
    /// Luminance term through the crown.
    pub luminance: bool,
    /// Leaf translucency.
    pub translucency: bool,
    /// Directional sky light from spherical harmonics instead of a constant ambient.
    pub sky_sh: bool,
}

impl Effects {
    /// Every effect.
    pub const ALL: Effects = Effects {
        ambient: true,
        diffuse: true,
        shift: true,
        specular: true,
        align: true,
        shadows: true,
        luminance: true,
        translucency: true,
        sky_sh: true,
    };
    /// No effect: texture colour alone (the paper's unlit picture).
    pub const NONE: Effects = Effects {
        ambient: false,
        diffuse: false,
        shift: false,
        specular: false,
        align: false,
        shadows: false,
        luminance: false,
        translucency: false,
        sky_sh: false,
    };
    /// Plain Phong: ambient, Lambert diffuse, specular.
    pub const PHONG: Effects = Effects { ambient: true, diffuse: true, specular: true, ..Effects::NONE };

    /// Names accepted by [`Effects::parse`], in order.
    pub const NAMES: [&'static str; 9] =
        ["ambient", "diffuse", "shift", "specular", "align", "shadows", "luminance", "translucency", "sky_sh"];

    fn flags_mut(&mut self) -> [&mut bool; 9] {
        [
            &mut self.ambient,
            &mut self.diffuse,
            &mut self.shift,
            &mut self.specular,
            &mut self.align,
            &mut self.shadows,
            &mut self.luminance,
            &mut self.translucency,
            &mut self.sky_sh,
        ]
    }

    /// Parses `all`, `none`, `phong` or a comma list of [`Effects::NAMES`].
    pub fn parse(s: &str) -> Result<Effects, String> {
        match s.trim() {
            "all" => return Ok(Effects::ALL),
            "none" | "" => return Ok(Effects::NONE),
            "phong" => return Ok(Effects::PHONG),
            _ => {}
        }
        let mut e = Effects::NONE;
        for name in s.split(',').map(str::trim) {
            if ["all", "none", "phong"].contains(&name) {
                return Err(format!("`{name}` stands alone: give it by itself, not in a list with other effects"));
            }
            let i = Effects::NAMES.iter().position(|n| *n == name).ok_or_else(|| {
                format!("unknown effect `{name}` (known: all, none, phong, {})", Effects::NAMES.join(", "))
            })?;
            *e.flags_mut()[i] = true;
        }
        Ok(e)
    }

    /// Whether effect `i` of [`Effects::NAMES`] is on (`false` past the end).
    pub fn get(mut self, i: usize) -> bool {
        self.flags_mut().get(i).is_some_and(|f| **f)
    }

    /// Switches effect `i` of [`Effects::NAMES`] (nothing past the end).
    pub fn toggle(&mut self, i: usize) {
        if let Some(f) = self.flags_mut().into_iter().nth(i) {
            *f = !*f;
        }
    }

    /// Bit mask for the shaders, bit i for [`Effects::NAMES`]\[i].
    pub fn bits(mut self) -> u32 {
        self.flags_mut().iter().enumerate().fold(0, |acc, (i, f)| acc | ((**f as u32) << i))
    }

    /// Whether any lighting term is on (otherwise the colour is the texture's).
    pub fn lit(&self) -> bool {
        self.ambient || self.diffuse || self.specular || self.translucency
    }
}

/// Light and material constants of one shading evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadeParams {
    /// Effects switched on.
    pub effects: Effects,
    /// Ambient light colour (times albedo).
    pub ambient: Vec3,
    /// Sun colour.
    pub sun: Vec3,
    /// Interval shift used when `effects.shift` is on.
    pub shift: f32,
    /// Specular strength.
    pub specular: f32,
    /// Phong exponent.
    pub shininess: f32,
    /// Translucency weight (species transmission factor).
    pub transmission: f32,
    /// Luminance falloff.
    pub falloff: Falloff,
    /// Fitted falloff, replacing `falloff` when set.
    pub fit: Option<LuminanceFit>,
    /// Whether the surface is a two-sided leaf or petal (alignment and translucency apply).
    pub two_sided: bool,
}

/// Per-fragment inputs of one shading evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadeInput {
    /// Texture colour (linear RGB).
    pub albedo: Vec3,
    /// Surface normal, already aligned if the caller used the rasteriser's facing.
    pub normal: Vec3,
    /// Toward the sun.
    pub to_sun: Vec3,
    /// Toward the eye.
    pub to_eye: Vec3,
    /// Shadow-map visibility S in [0, 1] (1 = lit).
    pub shadow: f32,
    /// Luminance term before falloff (from [`luminance`]).
    pub lum: f32,
}

/// The full model for one fragment: albedo·(ambient + sun·d·Vis) + sun·spec·S + sun·trans,
/// where d is the (shifted) diffuse term, Vis the sun visibility, and trans the translucent
/// colour weighted by (−N'·L)·Vis·transmission on the side facing away from the sun. With the
/// sun below the horizon only ambient remains. With no lighting effect the albedo is returned.
pub fn shade(p: &ShadeParams, i: &ShadeInput) -> Vec3 {
    let e = p.effects;
    if !e.lit() {
        return i.albedo;
    }
    let n = if e.align && p.two_sided {
        align_normal(i.normal, i.to_eye)
    } else {
        unit(i.normal).map_or(Vec3::Y, |n| n.as_vec3())
    };
    let l = unit(i.to_sun).map_or(Vec3::ZERO, |l| l.as_vec3());
    let albedo = i.albedo.as_dvec3();
    let mut c = if e.ambient { albedo * p.ambient.as_dvec3() } else { DVec3::ZERO };
    if l.y > 0.0 {
        let s = if e.shadows { clamp01(i.shadow as f64) as f32 } else { 1.0 };
        let lum = match p.fit {
            Some(f) => fitted_falloff(i.lum, f.gamma, f.scale, f.offset),
            None => p.falloff.apply(i.lum),
        };
        let vis = if e.luminance { sun_visibility(s, lum) } else { s } as f64;
        let ndl = n.as_dvec3().dot(l.as_dvec3()) as f32;
        let sun = p.sun.as_dvec3();
        if e.diffuse {
            let d = wrap_diffuse(ndl, if e.shift { p.shift } else { 0.0 }) as f64;
            c += albedo * sun * d * vis;
        }
        if e.specular {
            c += sun * (p.specular as f64 * phong_specular(n, l, i.to_eye, p.shininess) as f64 * s as f64);
        }
        if e.translucency && p.two_sided && ndl < 0.0 {
            let t = translucency(i.albedo).as_dvec3();
            c += sun * t * (-ndl as f64) * vis * p.transmission as f64;
        }
    }
    let c = c.as_vec3();
    if c.is_finite() { c } else { Vec3::ZERO }
}

/// A material's shading constants (what the shaders' `Material` holds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaterialParams {
    /// Two-sided parts (leaves, petals) are aligned and translucent.
    pub two_sided: bool,
    /// Whether the luminance term applies (plants, not the ground).
    pub luminance_on: bool,
    /// Luminance falloff (unless `fit` is given).
    pub falloff: Falloff,
    /// Fitted falloff, which replaces `falloff`.
    pub fit: Option<LuminanceFit>,
    /// Interval shift.
    pub shift: f32,
    /// Specular strength.
    pub specular: f32,
    /// Phong exponent.
    pub shininess: f32,
    /// Translucency weight.
    pub transmission: f32,
}

/// The frame's light as shading reads it (what the shaders' `Frame` holds of it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameLight {
    /// Constant ambient light.
    pub ambient: Vec3,
    /// Sun colour.
    pub sun: Vec3,
    /// Sky radiance as order-2 SH (used with `sky_sh`).
    pub sky: crate::sky::Sh9,
    /// Scale of the SH ambient (irradiance / π).
    pub sh_scale: f32,
}

/// The model's parameters for a material under a frame's light, for the aligned normal `n`:
/// with `sky_sh` the ambient is the sky's SH irradiance for `n` times `sh_scale / π` (crown
/// tops facing the sky get more than undersides); materials without a crown drop the
/// luminance term. Twin of `shade_params` in `frame.wgsl`.
pub fn shade_params(m: &MaterialParams, light: &FrameLight, effects: Effects, n: Vec3) -> ShadeParams {
    let ambient = if effects.sky_sh {
        (light.sky.irradiance(n).as_dvec3() * (light.sh_scale as f64 / std::f64::consts::PI)).as_vec3()
    } else {
        light.ambient
    };
    ShadeParams {
        effects: Effects { luminance: effects.luminance && m.luminance_on, ..effects },
        ambient,
        sun: light.sun,
        shift: m.shift,
        specular: m.specular,
        shininess: m.shininess,
        transmission: m.transmission,
        falloff: m.falloff,
        fit: m.fit,
        two_sided: m.two_sided,
    }
}

#[cfg(test)]
mod tests;
