//! 3D turtle interpretation of bracketed L-system strings (ABOP chapter 1.5).
//!
//! Symbols: `F` move and draw a branch segment, `f` move without drawing, `+`/`-` turn
//! left/right about the up vector, `&`/`^` pitch down/up about the left vector, `\`/`/` roll
//! left/right about the heading, `|` turn around, `$` roll so the left vector is horizontal,
//! `[`/`]` push/pop the state, `!` multiply the width by the width decay, `L` place a leaf,
//! `P` place a petal. A rotation, `F`, `f`, `!`, `L` or `P` may carry a parameter in
//! parentheses: an angle in degrees, a length factor, a width factor or a size factor.
//! Any other symbol is ignored by the turtle.

use glam::{Quat, Vec3};

use crate::error::PlantError;

/// Geometry parameters of the turtle.
#[derive(Debug, Clone, PartialEq)]
pub struct TurtleParams {
    /// Default turning angle in degrees.
    pub angle_deg: f32,
    /// Length of one `F` step in metres.
    pub step: f32,
    /// Starting branch diameter in metres.
    pub width: f32,
    /// Factor applied to the width by `!`.
    pub width_decay: f32,
    /// Factor applied to the width along each `F`, so chains taper.
    pub taper: f32,
    /// Length and width of a leaf quad in metres.
    pub leaf_size: (f32, f32),
    /// Length and width of a petal quad in metres.
    pub petal_size: (f32, f32),
    /// Tropism (ABOP 2.2): after each `F` the heading bends toward this vector by
    /// `strength · |H × T|` radians; +Y makes branches curve up, −Y droop. Zero: none.
    pub tropism: Vec3,
}

impl Default for TurtleParams {
    fn default() -> Self {
        Self {
            angle_deg: 25.7,
            step: 1.0,
            width: 0.1,
            width_decay: 0.7,
            taper: 1.0,
            leaf_size: (0.3, 0.15),
            petal_size: (0.1, 0.06),
            tropism: Vec3::ZERO,
        }
    }
}

/// A drawn branch segment: a tapered cylinder from `start` to `end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Base of the segment.
    pub start: Vec3,
    /// Tip of the segment.
    pub end: Vec3,
    /// Diameter at the base.
    pub width_start: f32,
    /// Diameter at the tip.
    pub width_end: f32,
    /// Bracket depth (0 for the main axis).
    pub depth: u32,
}

/// What an organ quad is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrganKind {
    /// A leaf (or needle cluster).
    Leaf,
    /// A flower petal.
    Petal,
}

/// A leaf or petal placed by the turtle: a quad growing along `heading`, spread along `left`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Organ {
    /// Leaf or petal.
    pub kind: OrganKind,
    /// Attachment point.
    pub position: Vec3,
    /// Direction the blade grows in (unit).
    pub heading: Vec3,
    /// Direction across the blade (unit).
    pub left: Vec3,
    /// Length and width in metres.
    pub size: (f32, f32),
}

/// The turtle's drawing: branch segments and organs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Skeleton {
    /// Branch segments, in drawing order.
    pub segments: Vec<Segment>,
    /// Leaves and petals, in drawing order.
    pub organs: Vec<Organ>,
}

#[derive(Clone, Copy)]
struct State {
    pos: Vec3,
    h: Vec3,
    l: Vec3,
    u: Vec3,
    width: f32,
    depth: u32,
}

impl State {
    fn rotate(&mut self, axis: Vec3, deg: f32) {
        let q = Quat::from_axis_angle(axis, deg.to_radians());
        self.h = (q * self.h).normalize();
        self.l = (q * self.l).normalize();
        self.u = (q * self.u).normalize();
    }
}

/// Interprets `symbols` with the turtle, starting at the origin heading up (+Y).
pub fn interpret(symbols: &str, params: &TurtleParams) -> Result<Skeleton, PlantError> {
    let mut out = Skeleton::default();
    let mut st = State { pos: Vec3::ZERO, h: Vec3::Y, l: Vec3::NEG_X, u: Vec3::Z, width: params.width, depth: 0 };
    let mut stack: Vec<State> = Vec::new();
    let bytes = symbols.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        i += 1;
        let arg = read_arg(bytes, &mut i).map_err(|why| PlantError::Turtle { at: i, why })?;
        let angle = arg.unwrap_or(params.angle_deg);
        match c {
            b'F' | b'f' => {
                let len = params.step * arg.unwrap_or(1.0);
                let start = st.pos;
                st.pos += st.h * len;
                if c == b'F' {
                    let w0 = st.width;
                    st.width *= params.taper;
                    out.segments.push(Segment {
                        start,
                        end: st.pos,
                        width_start: w0,
                        width_end: st.width,
                        depth: st.depth,
                    });
                    let axis = st.h.cross(params.tropism);
                    let bend = axis.length();
                    if bend > 1e-6 {
                        st.rotate(axis / bend, bend.to_degrees());
                    }
                }
            }
            b'+' => st.rotate(st.u, angle),
            b'-' => st.rotate(st.u, -angle),
            b'&' => st.rotate(st.l, angle),
            b'^' => st.rotate(st.l, -angle),
            b'\\' => st.rotate(st.h, angle),
            b'/' => st.rotate(st.h, -angle),
            b'|' => st.rotate(st.u, 180.0),
            b'$' => {
                let l = Vec3::Y.cross(st.h);
                if l.length_squared() > 1e-8 {
                    st.l = l.normalize();
                    st.u = st.h.cross(st.l).normalize();
                }
            }
            b'!' => st.width *= arg.unwrap_or(params.width_decay),
            b'[' => {
                stack.push(st);
                st.depth += 1;
            }
            b']' => {
                st = stack.pop().ok_or_else(|| PlantError::Turtle { at: i, why: "`]` without `[`".into() })?;
            }
            b'L' | b'P' => {
                let (kind, base) =
                    if c == b'L' { (OrganKind::Leaf, params.leaf_size) } else { (OrganKind::Petal, params.petal_size) };
                let s = arg.unwrap_or(1.0);
                out.organs.push(Organ {
                    kind,
                    position: st.pos,
                    heading: st.h,
                    left: st.l,
                    size: (base.0 * s, base.1 * s),
                });
            }
            _ => {}
        }
    }
    Ok(out)
}

/// Reads an optional `(number)` right after a symbol.
fn read_arg(bytes: &[u8], i: &mut usize) -> Result<Option<f32>, String> {
    if bytes.get(*i) != Some(&b'(') {
        return Ok(None);
    }
    let close = bytes[*i..].iter().position(|&b| b == b')').ok_or_else(|| "unclosed `(` parameter".to_string())?;
    let text = std::str::from_utf8(&bytes[*i + 1..*i + close]).map_err(|_| "parameter is not text".to_string())?;
    let v: f32 = text.trim().parse().map_err(|_| format!("parameter `{text}` is not a number"))?;
    if !v.is_finite() {
        return Err(format!("parameter `{text}` is not finite"));
    }
    *i += close + 1;
    Ok(Some(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_turn_and_brackets() {
        let p = TurtleParams { angle_deg: 90.0, step: 1.0, ..Default::default() };
        let sk = interpret("F[+F]F", &p).unwrap();
        assert_eq!(sk.segments.len(), 3);
        // Second segment turns left (toward -X) from the tip of the first.
        let s1 = sk.segments[1];
        assert!((s1.end - Vec3::new(-1.0, 1.0, 0.0)).length() < 1e-5, "{:?}", s1.end);
        // The bracket restores the state: the third segment continues straight up.
        assert!((sk.segments[2].end - Vec3::new(0.0, 2.0, 0.0)).length() < 1e-5);
        assert_eq!(sk.segments[1].depth, 1);
    }

    #[test]
    fn parameters_and_organs() {
        let p = TurtleParams { step: 2.0, ..Default::default() };
        let sk = interpret("F(0.5)&(90)L(2)", &p).unwrap();
        assert!((sk.segments[0].end.y - 1.0).abs() < 1e-6);
        let leaf = sk.organs[0];
        assert_eq!(leaf.kind, OrganKind::Leaf);
        assert!((leaf.size.0 - 0.6).abs() < 1e-6);
        // Pitching down 90° from up about the left (-X) axis turns the heading to +Z... or -Z;
        // either way it is horizontal.
        assert!(leaf.heading.y.abs() < 1e-5);
        assert!(interpret("F(abc)", &p).is_err());
        assert!(interpret("F(1", &p).is_err());
        assert!(interpret("F]", &p).is_err());
    }
}
