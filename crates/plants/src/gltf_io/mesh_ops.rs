//! Mesh operations of the import: normals repaired or computed, primitives merged per material.

use glam::Vec3;

use crate::model::Primitive;

/// Unit normals pass unchanged; others are normalised; non-finite or zero ones are repaired
/// to +Y rather than rejected.
pub(super) fn repair_normal(n: Vec3) -> [f32; 3] {
    let l2 = n.length_squared();
    if !n.is_finite() || l2 < 1e-20 {
        [0.0, 1.0, 0.0]
    } else if (l2 - 1.0).abs() < 1e-6 {
        n.to_array()
    } else {
        n.normalize().to_array()
    }
}

/// Joins the primitives of each (material, part) into one, in order of first appearance: a
/// model exported as many meshes draws in as few calls as it has materials.
pub(super) fn merge_by_material(prims: Vec<Primitive>) -> Vec<Primitive> {
    let mut out: Vec<Primitive> = Vec::new();
    for p in prims {
        match out.iter_mut().find(|o| o.material == p.material && o.part == p.part) {
            Some(o) => {
                let base = o.positions.len() as u32;
                o.positions.extend_from_slice(&p.positions);
                o.normals.extend_from_slice(&p.normals);
                o.uvs.extend_from_slice(&p.uvs);
                o.indices.extend(p.indices.iter().map(|i| i + base));
            }
            None => out.push(p),
        }
    }
    out
}

/// Area-weighted vertex normals for models that ship none.
pub(super) fn vertex_normals(pos: &[[f32; 3]], idx: &[u32]) -> Vec<[f32; 3]> {
    let mut acc = vec![Vec3::ZERO; pos.len()];
    for t in idx.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(pos[i as usize]));
        let n = (b - a).cross(c - a);
        for &i in t {
            acc[i as usize] += n;
        }
    }
    acc.into_iter().map(|n| n.normalize_or(Vec3::Y).to_array()).collect()
}
