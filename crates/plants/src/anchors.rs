//! Where each vertex hangs from. Shaping a plant (a measured crown base, crown width and stem
//! diameter) moves each vertex's anchor with the crown and scales the vertex's offset from
//! it by its part's own scale: branch rings stay round about their axis, leaves keep their
//! form on their twig. Generated models know their anchors; imported ones are estimated.

use glam::{Mat3, Vec3};

use crate::model::{PartKind, PlantModel, Primitive};

/// Each vertex's offset from its anchor (`position − anchor`), in model space: the
/// generator's anchors where it recorded them, else estimated per connected component:
/// a leaf or petal hangs from its component's centre, a stem vertex from the nearest point
/// of its component's principal axis (a tube's centre line).
pub fn vertex_offsets(p: &Primitive) -> Vec<[f32; 3]> {
    if p.anchors.len() == p.positions.len() {
        return p.positions.iter().zip(&p.anchors).map(|(q, a)| (Vec3::from(*q) - Vec3::from(*a)).to_array()).collect();
    }
    let mut out = vec![[0.0; 3]; p.positions.len()];
    for group in components(p) {
        let pts: Vec<Vec3> = group.iter().map(|&i| Vec3::from(p.positions[i as usize])).collect();
        // The centre of the distinct positions (a tube's seam repeats its first column).
        let key = |v: &Vec3| (v.to_array()).map(|c| (c * 1e5).round() as i64);
        let mut distinct: Vec<Vec3> = pts.clone();
        distinct.sort_by_key(key);
        distinct.dedup_by_key(|v| key(v));
        let mean = distinct.iter().copied().sum::<Vec3>() / distinct.len() as f32;
        let axis = if p.kind() == PartKind::Stem {
            let mut cov = Mat3::ZERO;
            for q in &distinct {
                let d = *q - mean;
                cov += Mat3::from_cols(d * d.x, d * d.y, d * d.z);
            }
            Some(principal_axis(cov))
        } else {
            None
        };
        for (&i, q) in group.iter().zip(&pts) {
            let d = *q - mean;
            let off = match axis {
                Some(a) => d - a * d.dot(a),
                None => d,
            };
            out[i as usize] = off.to_array();
        }
    }
    out
}

/// The longest offset of a model's vertices from their anchors (metres, model space): how
/// far shaping can move a vertex beyond where its anchor goes.
pub fn max_offset(prims: &[Primitive]) -> f32 {
    prims.iter().flat_map(vertex_offsets).map(|o| Vec3::from(o).length()).fold(0.0, f32::max)
}

/// The farthest any vertex or anchor of a model lies from its vertical axis (model units):
/// how far out its branches reach (the wind's branch sway grows with an anchor's distance
/// from the stem, and a point or line end is its own anchor).
pub fn horizontal_reach(model: &PlantModel) -> f32 {
    let radius = |v: Vec3| (v.x * v.x + v.z * v.z).sqrt();
    let mut reach = 0.0f32;
    for p in &model.primitives {
        for (q, o) in p.positions.iter().zip(vertex_offsets(p)) {
            let q = Vec3::from(*q);
            reach = reach.max(radius(q)).max(radius(q - Vec3::from(o)));
        }
    }
    reach
}

/// Height of a model's crown base in model space: where its lowest leaf or petal hangs from
/// (its anchor; 0 for a model without organs, which is crown from the ground up). Shaping
/// stretches the bole below it and the crown above it separately; the organ's own vertices
/// may hang lower.
pub fn crown_base(model: &PlantModel) -> f32 {
    let low = model
        .primitives
        .iter()
        .filter(|p| p.kind() != PartKind::Stem)
        .flat_map(|p| p.positions.iter().zip(vertex_offsets(p)).map(|(q, o)| q[1] - o[1]).collect::<Vec<f32>>())
        .fold(f32::INFINITY, f32::min);
    let floor = model.bounds().map_or(0.0, |b| b.0[1]);
    if low.is_finite() { low.max(floor) } else { floor }
}

/// A model's stem diameter at its base in model units: twice the widest stem vertex's
/// distance from the vertical axis in the lowest 3 % of the model's height (at least its
/// lowest 0.3 units); 0 for a model without stems there (a herb). The wind's stiffness
/// goes with its fourth power.
pub fn base_stem_diameter(model: &PlantModel) -> f32 {
    let Some((lo, hi)) = model.bounds() else { return 0.0 };
    let top = lo[1] + (0.03 * (hi[1] - lo[1])).max(0.3);
    let r = model
        .primitives
        .iter()
        .filter(|p| p.kind() == PartKind::Stem)
        .flat_map(|p| p.positions.iter())
        .filter(|v| v[1] <= top)
        .map(|v| (v[0] * v[0] + v[2] * v[2]).sqrt())
        .fold(0.0f32, f32::max);
    2.0 * r
}

/// Connected components of a triangle list (union–find over shared vertices).
pub(crate) fn components(p: &Primitive) -> Vec<Vec<u32>> {
    let n = p.positions.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    for t in p.indices.chunks_exact(3) {
        for k in 1..3 {
            let (a, b) = (find(&mut parent, t[0]), find(&mut parent, t[k]));
            if a != b {
                parent[a as usize] = b;
            }
        }
    }
    let mut groups: std::collections::HashMap<u32, Vec<u32>> = std::collections::HashMap::new();
    let mut used = vec![false; n];
    for &i in &p.indices {
        used[i as usize] = true;
    }
    for i in 0..n as u32 {
        if used[i as usize] {
            let r = find(&mut parent, i);
            groups.entry(r).or_default().push(i);
        }
    }
    let mut out: Vec<Vec<u32>> = groups.into_values().collect();
    out.sort_by_key(|g| g[0]);
    out
}

/// The principal axis of a covariance (power iteration from the diagonal).
pub(crate) fn principal_axis(cov: glam::Mat3) -> Vec3 {
    let mut axis = Vec3::new(0.577, 0.577, 0.577);
    for _ in 0..24 {
        axis = (cov * axis).normalize_or(Vec3::Y);
    }
    axis
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{MeshParams, build_primitives};
    use crate::turtle::{TurtleParams, interpret};

    #[test]
    fn generated_anchors_are_ring_centres_and_attachment_points() {
        let sk = interpret("FFL", &TurtleParams::default()).unwrap();
        let prims = build_primitives(&sk, &MeshParams { sides: 5, ..Default::default() }, [0, 1, 2]);
        let stem = &prims[0];
        assert_eq!(stem.anchors.len(), stem.positions.len());
        // A ring's offsets are its radius, perpendicular to the (vertical) segment.
        for o in vertex_offsets(stem) {
            assert!(
                o[1].abs() < 1e-5
                    && (o[0].hypot(o[2]) - 0.5 * sk.segments[0].width_start).abs() < 0.5 * sk.segments[0].width_start
            );
        }
        // The leaf hangs from the end of the last segment.
        let leaf = &prims[1];
        let top = sk.segments.last().unwrap().end;
        for a in &leaf.anchors {
            assert!(Vec3::from(*a).distance(top) < 1e-5);
        }
    }

    #[test]
    fn estimated_offsets_follow_the_tube_axis_and_leaf_centre() {
        let sk = interpret("FFL", &TurtleParams::default()).unwrap();
        let mut prims = build_primitives(&sk, &MeshParams { sides: 8, ..Default::default() }, [0, 1, 2]);
        let known: Vec<Vec<[f32; 3]>> = prims.iter().map(vertex_offsets).collect();
        for p in &mut prims {
            p.anchors.clear();
        }
        // A vertical tube: the estimate is the ring's radius, as the generator's.
        for (e, k) in vertex_offsets(&prims[0]).iter().zip(&known[0]) {
            assert!(Vec3::from(*e).distance(Vec3::from(*k)) < 1e-3, "{e:?} {k:?}");
        }
        // A leaf's estimate hangs from its centre: the four offsets sum to zero.
        let sum: Vec3 = vertex_offsets(&prims[1]).iter().map(|o| Vec3::from(*o)).sum();
        assert!(sum.length() < 1e-5);
    }
}
