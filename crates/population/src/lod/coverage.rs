//! Occlusion by coverage: a coarse grid over the screen (or a shadow map) holding how much
//! light still passes each bin after the crowns drawn so far, front to back. A plant or far
//! cell whose bounding sphere covers only bins that the crowns in front of it have all but
//! closed is not drawn: in a forest seen from inside (or from the sun) most of the plants
//! in view lie behind a few layers of nearer crowns, and their points would be drawn only
//! to fail the depth test.
//!
//! The model is statistical, as a forest's canopy is: each crown closes a share
//! [`CROWN_OPACITY`] of the bins its inner box covers (partly covered bins by the covered
//! part), and a sphere is hidden when even its most open bin passes less than
//! [`HIDDEN_BELOW`]. Occluders are the crowns' inner boxes (never the trunks below them,
//! which a walker sees between), occludees their whole bounding spheres, tested before
//! they add their own cover; both make the test conservative.

use glam::{Mat4, Vec3, Vec4Swizzles};

use crate::world::{Form, Transform};

/// Share of the light a trunk stops (all of it: bark is opaque).
pub const TRUNK_OPACITY: f32 = 1.0;

/// Share of the light a crown's inner box stops: a tree's foliage seen across, with the
/// gaps between its branches (a beech or spruce crown stops more, a birch less).
pub const CROWN_OPACITY: f32 = 0.7;

/// A plant of which less than this share passes the crowns in front of it is hidden.
pub const HIDDEN_BELOW: f32 = 0.04;

/// Bins across the wider side of the grid: a bin of 5 pixels on a 320-pixel frame, 36
/// texels of a 2304² shadow map.
pub const COVERAGE_BINS: u32 = 64;

/// A rectangle in normalised device coordinates (x, y in −1..1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdcRect {
    /// Lower corner.
    pub lo: glam::Vec2,
    /// Upper corner.
    pub hi: glam::Vec2,
}

/// Light passing each bin, front to back.
#[derive(Debug, Clone, Default)]
pub struct CoverageGrid {
    nx: u32,
    ny: u32,
    pass: Vec<f32>,
}

impl CoverageGrid {
    /// An open grid for a target of this aspect (width over height).
    pub fn reset(&mut self, aspect: f32) {
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect.clamp(0.25, 4.0) } else { 1.0 };
        let (nx, ny) = if aspect >= 1.0 {
            (COVERAGE_BINS, ((COVERAGE_BINS as f32 / aspect).round() as u32).max(1))
        } else {
            (((COVERAGE_BINS as f32 * aspect).round() as u32).max(1), COVERAGE_BINS)
        };
        self.reset_bins((nx, ny));
    }

    /// An open grid of `nx` × `ny` bins (each at least 1, at most 4 × [`COVERAGE_BINS`]).
    pub fn reset_bins(&mut self, (nx, ny): (u32, u32)) {
        let (nx, ny) = (nx.clamp(1, 4 * COVERAGE_BINS), ny.clamp(1, 4 * COVERAGE_BINS));
        self.nx = nx;
        self.ny = ny;
        self.pass.clear();
        self.pass.resize((nx * ny) as usize, 1.0);
    }

    /// The rectangle in bin units (x in 0..nx, y in 0..ny).
    fn bins(&self, r: &NdcRect) -> (f32, f32, f32, f32) {
        let (sx, sy) = (self.nx as f32 * 0.5, self.ny as f32 * 0.5);
        ((r.lo.x + 1.0) * sx, (r.hi.x + 1.0) * sx, (r.lo.y + 1.0) * sy, (r.hi.y + 1.0) * sy)
    }

    /// Light passing the rectangle, its bins weighted by the share of each it covers (1
    /// for a rectangle off the grid or not finite: what cannot be placed is never hidden).
    pub fn passing(&self, r: &NdcRect) -> f32 {
        let (x0, x1, y0, y1) = self.bins(r);
        if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite()) || self.pass.is_empty() {
            return 1.0;
        }
        let (x0, x1) = (x0.max(0.0), x1.min(self.nx as f32));
        let (y0, y1) = (y0.max(0.0), y1.min(self.ny as f32));
        if !(x0 < x1 && y0 < y1) {
            return 1.0;
        }
        let (i0, i1) = (x0.floor() as u32, (x1.ceil() as u32).min(self.nx));
        let (j0, j1) = (y0.floor() as u32, (y1.ceil() as u32).min(self.ny));
        let (mut sum, mut area) = (0.0f32, 0.0f32);
        for j in j0..j1 {
            let fy = (y1.min((j + 1) as f32) - y0.max(j as f32)).clamp(0.0, 1.0);
            for i in i0..i1 {
                let fx = (x1.min((i + 1) as f32) - x0.max(i as f32)).clamp(0.0, 1.0);
                sum += self.pass[(j * self.nx + i) as usize] * fx * fy;
                area += fx * fy;
            }
        }
        if area > 0.0 { sum / area } else { 1.0 }
    }

    /// Whether a plant's rectangle is hidden by what is covered so far: less than
    /// [`HIDDEN_BELOW`] of it passes.
    pub fn hidden(&self, r: &NdcRect) -> bool {
        self.passing(r) < HIDDEN_BELOW
    }

    /// Closes `opacity` of each bin the rectangle covers, a partly covered bin by the part
    /// covered.
    pub fn cover(&mut self, r: &NdcRect, opacity: f32) {
        let (x0, x1, y0, y1) = self.bins(r);
        // Checked before clamping: `max` would turn a NaN corner into the grid's edge.
        if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite() && opacity.is_finite()) {
            return;
        }
        let (x0, x1) = (x0.max(0.0), x1.min(self.nx as f32));
        let (y0, y1) = (y0.max(0.0), y1.min(self.ny as f32));
        if !(x0 < x1 && y0 < y1) {
            return;
        }
        let opacity = opacity.clamp(0.0, 1.0);
        let (i0, i1) = (x0.floor() as u32, (x1.ceil() as u32).min(self.nx));
        let (j0, j1) = (y0.floor() as u32, (y1.ceil() as u32).min(self.ny));
        for j in j0..j1 {
            let fy = (y1.min((j + 1) as f32) - y0.max(j as f32)).clamp(0.0, 1.0);
            for i in i0..i1 {
                let fx = (x1.min((i + 1) as f32) - x0.max(i as f32)).clamp(0.0, 1.0);
                self.pass[(j * self.nx + i) as usize] *= 1.0 - opacity * fx * fy;
            }
        }
    }
}

/// A crown's inner box as an occluder: the vertical segment through its middle (world
/// space) and its half width. `None` for a model without a crown (no organs above a
/// bole, or an empty form).
pub fn crown_core(form: &Form, t: &Transform) -> Option<(Vec3, Vec3, f32)> {
    let (lo, hi, knee) = (form.lo, form.hi, form.knee);
    let (width, height) = ((hi.x - lo.x).min(hi.z - lo.z), hi.y - knee);
    if !(width > 0.0 && height > 0.0 && t.scale.is_finite() && t.scale > 0.0) {
        return None;
    }
    let [_, _, w, _] = t.shape.factors();
    // The inner part where the foliage is dense: above the lowest branches, below the
    // thinning top, within the middle of the crown's width.
    let (y0, y1) = (knee + 0.15 * height, hi.y - 0.15 * height);
    let (y0, y1) = (t.shape.height_of(knee, y0) * t.scale, t.shape.height_of(knee, y1) * t.scale);
    let centre = glam::Vec2::new(lo.x + hi.x, lo.z + hi.z) * 0.5 * w * t.scale;
    let (s, c) = t.yaw.sin_cos();
    let offset = Vec3::new(c * centre.x + s * centre.y, 0.0, -s * centre.x + c * centre.y);
    let base = t.position + offset;
    Some((base + Vec3::Y * y0, base + Vec3::Y * y1, 0.35 * width * w * t.scale))
}

/// A plant's box in world space (lowest, highest corner), from its species' form under its
/// shape turned any way about its stem (the form's widest reach either side); a form
/// without extent gives the bounding sphere's box.
pub fn plant_box(form: &Form, t: &Transform, sphere: glam::Vec4) -> (Vec3, Vec3) {
    if form.hi.y.partial_cmp(&form.lo.y) != Some(std::cmp::Ordering::Greater) {
        return (sphere.xyz() - sphere.w, sphere.xyz() + sphere.w);
    }
    let (l, h) = form.shaped_box(&t.shape);
    let r = l.x.abs().max(h.x.abs()).max(l.z.abs()).max(h.z.abs()) * t.scale;
    let p = t.position;
    (Vec3::new(p.x - r, p.y + l.y * t.scale, p.z - r), Vec3::new(p.x + r, p.y + h.y * t.scale, p.z + r))
}

/// A trunk's core as an occluder: the segment along its bole (world space, from above the
/// root flare to below the crown) and its half width (the base's radius tapered by a
/// third). `None` for a plant without a trunk or whose crown starts at the ground.
pub fn trunk_core(form: &Form, t: &Transform) -> Option<(Vec3, Vec3, f32)> {
    let [b, _, _, stem] = t.shape.factors();
    let top = form.knee * b * 0.9 * t.scale;
    let bottom = 0.3 * t.scale;
    if !(form.trunk > 0.0 && top > bottom && t.scale.is_finite()) {
        return None;
    }
    Some((t.position + Vec3::Y * bottom, t.position + Vec3::Y * top, 0.67 * form.trunk * stem * t.scale))
}

/// Projection of world points into a view's normalised device coordinates, relative to
/// an origin (the camera's eye: far coordinates keep their precision).
#[derive(Debug, Clone, Copy)]
pub struct Projector {
    /// World position relative to `origin` → clip space.
    pub clip: Mat4,
    /// The origin of the positions `clip` takes.
    pub origin: Vec3,
    /// Whether the projection is orthographic (a shadow map) rather than perspective.
    pub ortho: bool,
}

impl Projector {
    fn clip_of(&self, p: Vec3) -> glam::Vec4 {
        self.clip * (p - self.origin).extend(1.0)
    }

    /// Clip-space scale of one metre across (x) and up (y) the view.
    fn metre(&self) -> glam::Vec2 {
        let r = self.clip.transpose();
        glam::Vec2::new(r.x_axis.xyz().length(), r.y_axis.xyz().length())
    }

    /// Depth used to order occluders front to back (smaller is nearer).
    pub fn depth(&self, p: Vec3) -> f32 {
        let c = self.clip_of(p);
        if self.ortho { c.z } else { c.w }
    }

    /// The rectangle that holds a sphere's projection; `None` when the sphere reaches the
    /// eye (it must be drawn).
    pub fn sphere(&self, centre: Vec3, radius: f32) -> Option<NdcRect> {
        let c = self.clip_of(centre);
        let m = self.metre() * radius;
        if self.ortho {
            let p = c.xy();
            return Some(NdcRect { lo: p - m, hi: p + m });
        }
        // The nearest depth of the sphere bounds its projection from outside.
        let w = c.w - radius;
        if w.is_nan() || w <= 1e-3 {
            return None;
        }
        let p = c.xy() / c.w;
        let half = m / w;
        Some(NdcRect { lo: p - half, hi: p + half })
    }

    /// The rectangle that holds a box's projection (its eight corners); `None` when a
    /// corner lies at or behind the eye (it must be drawn), or, for a shadow map, outside
    /// its depth range: the map clips such a box, so it may not occlude what lies behind
    /// it (at a low sun, crowns at the sun's end of the map's volume would otherwise hide
    /// the casters whose shadows they do not draw).
    pub fn aabb(&self, lo: Vec3, hi: Vec3) -> Option<NdcRect> {
        let (mut a, mut b) = (glam::Vec2::splat(f32::INFINITY), glam::Vec2::splat(f32::NEG_INFINITY));
        for k in 0..8 {
            let p = Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            let c = self.clip_of(p);
            let q = if self.ortho {
                if !(0.0..=1.0).contains(&c.z) {
                    return None;
                }
                c.xy()
            } else if c.w > 1e-3 {
                c.xy() / c.w
            } else {
                return None;
            };
            a = a.min(q);
            b = b.max(q);
        }
        Some(NdcRect { lo: a, hi: b })
    }

    /// The share of a box inside the view (sampled on a 4 × 4 × 4 lattice: a box around the
    /// eye or behind it is measured as well as one in front).
    pub fn share_inside(&self, lo: Vec3, hi: Vec3) -> f32 {
        const N: u32 = 4;
        let step = (hi - lo) / N as f32;
        let mut inside = 0;
        for k in 0..N * N * N {
            let cell = Vec3::new((k % N) as f32, (k / N % N) as f32, (k / (N * N)) as f32) + 0.5;
            let c = self.clip_of(lo + step * cell);
            let w = if self.ortho { 1.0 } else { c.w };
            if w > 0.0 && c.x.abs() <= w && c.y.abs() <= w {
                inside += 1;
            }
        }
        inside as f32 / (N * N * N) as f32
    }

    /// The rectangle an occluder's core covers: the box of half width `half_width` about
    /// the segment from `bottom` up to `top` (see [`crown_core`], [`trunk_core`]); `None`
    /// when a corner is at or behind the eye.
    pub fn core(&self, bottom: Vec3, top: Vec3, half_width: f32) -> Option<NdcRect> {
        let side = Vec3::new(half_width, 0.0, half_width);
        self.aabb(bottom - side, top + side)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn rect(x0: f32, y0: f32, x1: f32, y1: f32) -> NdcRect {
        NdcRect { lo: Vec2::new(x0, y0), hi: Vec2::new(x1, y1) }
    }

    #[test]
    fn covering_closes_bins_by_the_share_covered() {
        let mut g = CoverageGrid::default();
        g.reset(1.0);
        let all = rect(-1.0, -1.0, 1.0, 1.0);
        assert_eq!(g.passing(&all), 1.0);
        g.cover(&all, 0.5);
        assert!((g.passing(&all) - 0.5).abs() < 1e-6);
        g.cover(&all, 0.5);
        assert!((g.passing(&all) - 0.25).abs() < 1e-6);
        // Half a bin covered closes half the opacity there.
        let mut h = CoverageGrid::default();
        h.reset(1.0);
        let bin = 2.0 / COVERAGE_BINS as f32;
        h.cover(&rect(-1.0, -1.0, -1.0 + 0.5 * bin, -1.0 + bin), 1.0);
        assert!((h.passing(&rect(-1.0, -1.0, -1.0 + 0.1 * bin, -1.0 + 0.1 * bin)) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn a_rectangle_is_hidden_only_where_the_bins_under_it_are_closed() {
        let mut g = CoverageGrid::default();
        g.reset(16.0 / 9.0);
        for _ in 0..8 {
            g.cover(&rect(-0.5, -0.5, 0.5, 0.5), CROWN_OPACITY);
        }
        assert!(g.hidden(&rect(-0.4, -0.4, 0.4, 0.4)));
        // A rectangle half over open bins passes half: drawn.
        assert!(!g.hidden(&rect(-0.4, -0.4, 0.6, 0.4)));
        assert!((g.passing(&rect(0.0, -0.4, 1.0, 0.4)) - 0.5).abs() < 0.05);
        // Off the grid, reversed or not finite: never hidden.
        assert!(!g.hidden(&rect(2.0, 2.0, 3.0, 3.0)));
        assert!(!g.hidden(&rect(0.4, 0.4, -0.4, -0.4)));
        assert!(!g.hidden(&rect(f32::NAN, 0.0, 0.1, 0.1)));
        g.cover(&rect(f32::NAN, -1.0, 1.0, 1.0), 1.0);
        g.cover(&rect(-1.0, -1.0, 1.0, 1.0), f32::INFINITY);
        assert!(!g.hidden(&rect(0.6, 0.6, 0.9, 0.9)));
    }

    #[test]
    fn a_sphere_behind_the_eye_or_reaching_it_is_never_hidden() {
        let cam = crate::Camera {
            eye: Vec3::ZERO,
            target: Vec3::NEG_Z,
            fov_y_deg: 60.0,
            aspect: 1.0,
            near: 0.1,
            far: 1000.0,
        };
        let p = Projector { clip: cam.projection() * cam.view_rotation(), origin: cam.eye, ortho: false };
        assert!(p.sphere(Vec3::new(0.0, 0.0, -1.0), 2.0).is_none());
        assert!(p.sphere(Vec3::new(0.0, 0.0, 5.0), 1.0).is_none());
        let r = p.sphere(Vec3::new(0.0, 0.0, -100.0), 10.0).unwrap();
        // Half the field of view's tangent (0.577) over 90 m: the rectangle's half size.
        let want = 10.0 / 90.0 / (30f32.to_radians().tan());
        assert!((r.hi.x - want).abs() < 1e-4 && (r.lo.y + want).abs() < 1e-4, "{r:?}");
        assert!(p.depth(Vec3::new(0.0, 0.0, -10.0)) < p.depth(Vec3::new(0.0, 0.0, -20.0)));
    }

    #[test]
    fn a_crown_core_is_inside_its_plant_and_turns_with_it() {
        let form = Form {
            knee: 4.0,
            lo: Vec3::new(-1.0, 0.0, -2.0),
            hi: Vec3::new(3.0, 10.0, 2.0),
            reach: 0.1,
            fill: 1.0,
            trunk: 0.2,
        };
        let t = Transform::uniform(Vec3::new(10.0, 1.0, 0.0), 0.0, 2.0);
        let (b, top, hw) = crown_core(&form, &t).unwrap();
        assert!((b - Vec3::new(12.0, 1.0 + 2.0 * 4.9, 0.0)).length() < 1e-4, "{b}");
        assert!((top - Vec3::new(12.0, 1.0 + 2.0 * 9.1, 0.0)).length() < 1e-4, "{top}");
        assert!((hw - 0.35 * 4.0 * 2.0).abs() < 1e-5);
        // A quarter turn carries the crown's offset from +x to −z.
        let q = Transform::uniform(t.position, std::f32::consts::FRAC_PI_2, 2.0);
        let (b, _, _) = crown_core(&form, &q).unwrap();
        assert!((glam::Vec2::new(b.x, b.z) - glam::Vec2::new(10.0, -2.0)).length() < 1e-4, "{b}");
        assert!(crown_core(&Form::default(), &t).is_none());
    }
}
