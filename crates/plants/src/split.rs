//! A model cut at a height into the part that hangs below it (the bole), the stem along its
//! axis above it (the trunk through the crown) and the rest (the crown), so that a format
//! with one scale per instance (glTF instancing) can scale each part on its own as a shaped
//! plant's bole, crown height and width and stem thickness ask.

use crate::model::{PlantModel, Primitive};

/// The part of `model` whose anchors lie below `knee`, and the part above with heights
/// measured from `knee` (the crown's own origin at the cut); either may have no triangles.
/// A triangle whose anchors straddle the cut is cut along it (every attribute interpolated
/// where its anchor height crosses `knee`), so each vertex of either part has its anchor on
/// its own side. Materials are kept whole in both.
pub fn split_at(model: &PlantModel, knee: f32) -> (PlantModel, PlantModel) {
    let (below, above, _) = split_parts(model, knee, -1.0);
    (below, above)
}

/// The three parts of a model cut at `knee`: the bole, the crown without its axis, and the
/// axis (stem triangles above the cut whose anchors all lie within `axis_radius` of the
/// vertical axis: the trunk through the crown, which a shape thickens by the stem's factor,
/// not the crown's width), the last two with heights from `knee`.
pub fn split_parts(model: &PlantModel, knee: f32, axis_radius: f32) -> (PlantModel, PlantModel, PlantModel) {
    let named = |part: &str| PlantModel {
        name: format!("{} {part}", model.name),
        primitives: Vec::new(),
        materials: model.materials.clone(),
    };
    let (mut below, mut above, mut axis) = (named("bole"), named("crown"), named("axis"));
    for p in &model.primitives {
        let anchor = |i: u32| {
            let i = i as usize;
            p.anchors.get(i).unwrap_or(&p.positions[i])[1]
        };
        let mut parts = [Part::new(p), Part::new(p)];
        for t in p.indices.chunks_exact(3) {
            let side = |i: u32| usize::from(anchor(i) >= knee);
            if side(t[0]) == side(t[1]) && side(t[1]) == side(t[2]) {
                parts[side(t[0])].triangle(p, t);
                continue;
            }
            // The lone vertex on its side, and the two others in winding order.
            let k =
                (0..3).find(|&k| side(t[k]) != side(t[(k + 1) % 3]) && side(t[k]) != side(t[(k + 2) % 3])).unwrap_or(0);
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let cut = |from: u32, to: u32| {
                let (ya, yb) = (anchor(from), anchor(to));
                let f = if (yb - ya).abs() > 0.0 { ((knee - ya) / (yb - ya)).clamp(0.0, 1.0) } else { 0.5 };
                Corner::Edge(from, to, f)
            };
            let (ab, ac) = (cut(a, b), cut(a, c));
            let (lone, pair) = (side(a), 1 - side(a));
            parts[lone].corners(p, [Corner::Vertex(a), ab, ac]);
            parts[pair].corners(p, [ab, Corner::Vertex(b), Corner::Vertex(c)]);
            parts[pair].corners(p, [ab, Corner::Vertex(c), ac]);
        }
        let [b, mut a] = parts.map(|part| part.out);
        for v in a.positions.iter_mut().chain(a.anchors.iter_mut()) {
            v[1] -= knee;
        }
        let on_axis = |v: &[f32; 3]| v[0].hypot(v[2]) <= axis_radius;
        let mut split = [Part::new(&a), Part::new(&a)];
        for t in a.indices.chunks_exact(3) {
            let stem = a.kind() == crate::model::PartKind::Stem;
            let axial =
                stem && t.iter().all(|&i| on_axis(a.anchors.get(i as usize).unwrap_or(&a.positions[i as usize])));
            split[usize::from(axial)].triangle(&a, t);
        }
        let [rest, along] = split.map(|part| part.out);
        for (out, prim) in [(&mut below, b), (&mut above, rest), (&mut axis, along)] {
            if !prim.indices.is_empty() {
                out.primitives.push(prim);
            }
        }
    }
    (below, above, axis)
}

/// A triangle corner: a vertex of the source, or a point on the edge between two of them.
#[derive(Clone, Copy)]
enum Corner {
    Vertex(u32),
    Edge(u32, u32, f32),
}

/// A primitive being filled with some of another's triangles, its vertices renumbered.
struct Part {
    out: Primitive,
    remap: Vec<u32>,
}

impl Part {
    fn new(p: &Primitive) -> Self {
        let out = Primitive { part: p.part, material: p.material, ..Default::default() };
        Self { out, remap: vec![u32::MAX; p.positions.len()] }
    }

    /// Adds a triangle of corners (cut points get vertices of their own).
    fn corners(&mut self, p: &Primitive, corners: [Corner; 3]) {
        for c in corners {
            match c {
                Corner::Vertex(i) => self.vertex(p, i),
                Corner::Edge(a, b, f) => {
                    let (a, b) = (a as usize, b as usize);
                    let mix3 = |u: [f32; 3], v: [f32; 3]| std::array::from_fn(|k| u[k] + (v[k] - u[k]) * f);
                    let n: [f32; 3] = mix3(p.normals[a], p.normals[b]);
                    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-12);
                    self.out.indices.push(self.out.positions.len() as u32);
                    self.out.positions.push(mix3(p.positions[a], p.positions[b]));
                    self.out.normals.push(n.map(|x| x / len));
                    self.out.uvs.push(std::array::from_fn(|k| p.uvs[a][k] + (p.uvs[b][k] - p.uvs[a][k]) * f));
                    if let (Some(&u), Some(&v)) = (p.anchors.get(a), p.anchors.get(b)) {
                        self.out.anchors.push(mix3(u, v));
                    }
                }
            }
        }
    }

    fn vertex(&mut self, p: &Primitive, i: u32) {
        let k = i as usize;
        if self.remap[k] == u32::MAX {
            self.remap[k] = self.out.positions.len() as u32;
            self.out.positions.push(p.positions[k]);
            self.out.normals.push(p.normals[k]);
            self.out.uvs.push(p.uvs[k]);
            if let Some(a) = p.anchors.get(k) {
                self.out.anchors.push(*a);
            }
        }
        self.out.indices.push(self.remap[k]);
    }

    fn triangle(&mut self, p: &Primitive, t: &[u32]) {
        for &i in t {
            self.vertex(p, i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::PartKind;

    #[test]
    fn every_triangle_lands_in_one_part() {
        let mut p = Primitive::new(PartKind::Stem, 0);
        // Two quads stacked: one below 1 m, one above.
        for y in [0.0, 0.8, 1.2, 2.0] {
            p.positions.extend([[0.0, y, 0.0], [1.0, y, 0.0]]);
            p.normals.extend([[0.0, 0.0, 1.0]; 2]);
            p.uvs.extend([[0.0, 0.0]; 2]);
        }
        p.indices = vec![0, 1, 2, 1, 3, 2, 4, 5, 6, 5, 7, 6];
        let model = PlantModel { name: "t".into(), primitives: vec![p], materials: Vec::new() };
        let (below, above) = split_at(&model, 1.0);
        assert_eq!(below.primitives[0].indices.len(), 6);
        assert_eq!(above.primitives[0].indices.len(), 6);
        assert_eq!(below.primitives[0].positions.len(), 4);
        // The crown measured from the cut.
        let ys: Vec<f32> = above.primitives[0].positions.iter().map(|v| v[1]).collect();
        assert!(ys.iter().all(|&y| (0.19..=1.01).contains(&y)), "{ys:?}");
        // A quad straddling the cut is cut along it: no vertex on the wrong side.
        let (below, above) = split_at(&model, 1.6);
        assert!(below.primitives[0].positions.iter().all(|v| v[1] <= 1.6 + 1e-6));
        assert!(above.primitives[0].positions.iter().all(|v| v[1] >= -1e-6));
        let area = |m: &PlantModel| -> f32 {
            let p = &m.primitives[0];
            p.indices
                .chunks(3)
                .map(|t| {
                    let v = |i: u32| glam::Vec3::from(p.positions[i as usize]);
                    (v(t[1]) - v(t[0])).cross(v(t[2]) - v(t[0])).length() / 2.0
                })
                .sum()
        };
        // The crown's heights are from the cut: its area is still 0.8 m² of the top quad.
        assert!((area(&below) + area(&above) - 1.6).abs() < 1e-4, "{} + {}", area(&below), area(&above));
    }
}
