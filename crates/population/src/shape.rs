//! A plant's shape beyond its uniform scale: the bole below the crown base, the crown's
//! height and width, and the stem's thickness, each scaled on its own. The warp is applied
//! per vertex, about the vertex's anchor (see `sylva_plants::anchors`), so leaves keep their
//! form and branch rings stay round. The WGSL twin is `shape_warp` in `frame.wgsl`.

use glam::Vec3;
use half::f16;

/// Per-part scales of a plant, relative to its [`crate::Transform::scale`]: 1 everywhere is
/// the model's own proportions. Stored as half floats (8 bytes a plant).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    bole: f16,
    crown_height: f16,
    crown_width: f16,
    stem: f16,
}

impl Default for Shape {
    fn default() -> Self {
        Shape::UNIFORM
    }
}

/// Smallest and largest factor a shape holds (half floats keep 11 bits either way).
pub const SHAPE_FACTORS: (f32, f32) = (1e-3, 1e3);

impl Shape {
    /// The model's own proportions.
    pub const UNIFORM: Shape = Shape { bole: f16::ONE, crown_height: f16::ONE, crown_width: f16::ONE, stem: f16::ONE };

    /// A shape from its factors: the bole's vertical scale below the crown base, the
    /// crown's vertical scale above it, the crown's horizontal scale, the stem's thickness.
    /// Factors are clamped to [`SHAPE_FACTORS`] (a bole of height 0 keeps 1e-3).
    pub fn new(bole: f32, crown_height: f32, crown_width: f32, stem: f32) -> Shape {
        let h = |v: f32| f16::from_f32(if v.is_finite() { v.clamp(SHAPE_FACTORS.0, SHAPE_FACTORS.1) } else { 1.0 });
        Shape { bole: h(bole), crown_height: h(crown_height), crown_width: h(crown_width), stem: h(stem) }
    }

    /// A whole-model widening about the vertical axis (a glTF instance's x/z scale over
    /// its y): crown and stem alike.
    pub fn widened(widen: f32) -> Shape {
        Shape::new(1.0, 1.0, widen, widen)
    }

    /// The factors `[bole, crown_height, crown_width, stem]`.
    pub fn factors(&self) -> [f32; 4] {
        [self.bole.to_f32(), self.crown_height.to_f32(), self.crown_width.to_f32(), self.stem.to_f32()]
    }

    /// Whether this is the model's own proportions (the warp is then skipped exactly).
    pub fn is_uniform(&self) -> bool {
        *self == Shape::UNIFORM
    }

    /// The scale of a leaf or petal: the crown's volume scale, `(width² · height)^⅓`, so a
    /// narrowed crown is made of leaves of the same size, not of narrowed leaves.
    pub fn organ_scale(&self) -> f32 {
        let [_, c, w, _] = self.factors();
        (w * w * c).powf(1.0 / 3.0)
    }

    /// Height in model units of a point `y` (model units) after shaping: stretched by the
    /// bole's factor below `knee` (the model's crown base), by the crown's above.
    pub fn height_of(&self, knee: f32, y: f32) -> f32 {
        let [b, c, _, _] = self.factors();
        if y < knee { y * b } else { knee * b + (y - knee) * c }
    }

    /// The inverse of [`Shape::height_of`]: the model height that shaping puts at `y`.
    pub fn model_height_of(&self, knee: f32, y: f32) -> f32 {
        let [b, c, _, _] = self.factors();
        let k = knee * b;
        if y < k { y / b } else { knee + (y - k) / c }
    }

    /// Shapes one vertex (model space): its anchor `p − offset` goes where the crown takes
    /// it (vertical by [`Shape::height_of`], horizontal by the crown width), the offset is
    /// scaled by the part's own factor (organs: [`Shape::organ_scale`]; stems: the stem's).
    /// CPU reference of `shape_warp` in `frame.wgsl`.
    pub fn warp(&self, knee: f32, p: Vec3, offset: Vec3, organ: bool) -> Vec3 {
        self.warper(knee).warp(p, offset, organ)
    }

    /// [`Shape::warp`] for many vertices: the factors unpacked and the organ scale taken once.
    pub fn warper(&self, knee: f32) -> Warper {
        let [b, c, w, s] = self.factors();
        Warper { uniform: self.is_uniform(), knee, b, c, w, s, organ: self.organ_scale() }
    }
}

/// A shape's warp with its factors unpacked ([`Shape::warper`]): the same arithmetic as
/// [`Shape::warp`], without converting half floats or taking a cube root per vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Warper {
    uniform: bool,
    knee: f32,
    b: f32,
    c: f32,
    w: f32,
    s: f32,
    organ: f32,
}

impl Warper {
    /// [`Shape::warp`] of one vertex.
    #[inline]
    pub fn warp(&self, p: Vec3, offset: Vec3, organ: bool) -> Vec3 {
        if self.uniform {
            return p;
        }
        let a = p - offset;
        let k = if organ { self.organ } else { self.s };
        let y = if a.y < self.knee { a.y * self.b } else { self.knee * self.b + (a.y - self.knee) * self.c };
        Vec3::new(a.x * self.w, y, a.z * self.w) + offset * k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_is_exact_and_heights_invert() {
        let p = Vec3::new(0.3, 2.7, -1.1);
        assert_eq!(Shape::UNIFORM.warp(2.0, p, Vec3::new(0.1, 0.0, 0.0), true), p);
        let s = Shape::new(2.5, 0.6, 0.5, 1.8);
        for y in [0.0, 0.7, 2.0, 3.3, 9.0] {
            assert!((s.model_height_of(2.0, s.height_of(2.0, y)) - y).abs() < 1e-5);
        }
        // Continuous at the knee.
        assert!((s.height_of(2.0, 2.0 - 1e-6) - s.height_of(2.0, 2.0)).abs() < 1e-4);
    }

    #[test]
    fn offsets_scale_by_their_part() {
        let s = Shape::new(1.0, 2.0, 0.5, 3.0);
        let anchor = Vec3::new(1.0, 5.0, 0.0);
        let off = Vec3::new(0.0, 0.0, 0.2);
        let stem = s.warp(4.0, anchor + off, off, false);
        let leaf = s.warp(4.0, anchor + off, off, true);
        let moved = Vec3::new(0.5, 4.0 + 2.0, 0.0);
        assert!(stem.distance(moved + off * 3.0) < 1e-3);
        assert!(leaf.distance(moved + off * (0.5f32 * 0.5 * 2.0).powf(1.0 / 3.0)) < 1e-3);
    }
}
