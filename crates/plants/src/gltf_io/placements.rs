//! Placements in a glTF file: every node that shows a mesh, once per instance of
//! `EXT_mesh_gpu_instancing` (or once), with its world transform — how a scene planted in
//! another tool (or exported by Sylva) comes in as an inventory. Read with the same limits and
//! checks as models: accessors inside their buffers, finite values, plants upright. A node
//! marked `"extras": {"sylva": "ground"}` (the terrain of Sylva's export) or `"crown"` (the
//! crown part of a shaped plant, whose bole node stands for the plant) is no plant.

use std::path::Path;

use glam::{DMat4, DQuat, DVec3, Mat4};
use gltf::accessor::{DataType, Dimensions};

use super::LoadLimits;
use super::checks::{MAX_ELEMENTS, check_accessor};
use super::import::{Opened, check_visit, open, root_nodes};
use super::resolve::Resolver;
use crate::error::PlantError;

/// Most a plant may lean from upright, degrees.
const MAX_TILT_DEG: f64 = 5.0;

/// One placed mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// The node's name, else its mesh's, else `mesh N`.
    pub name: String,
    /// The mesh's name, where it has one: what names the plant when the node's own name
    /// does not (Blender's geometry nodes export the scattering object as the node, the
    /// instanced tree as its mesh).
    pub mesh: Option<String>,
    /// Where the mesh's origin lands, in the file's frame (y up).
    pub translation: [f64; 3],
    /// Turn about the vertical, radians (counter-clockwise seen from above, as glTF's +y).
    pub yaw: f64,
    /// Scale along the mesh's own x, y, z.
    pub scale: [f64; 3],
}

/// Reads every placement of the file's default scene, and the asset's `extras` (Sylva's
/// export puts its CRS and origin there).
pub fn read_placements(path: &Path, limits: &LoadLimits) -> Result<(Vec<Placement>, serde_json::Value), PlantError> {
    let file = path.display().to_string();
    let bytes = crate::files::read_limited(path, limits.max_file_bytes)
        .map_err(|source| PlantError::Io { file: file.clone(), source })?;
    let base = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
    let base =
        base.map(|b| b.canonicalize().map_err(|source| PlantError::Io { file: file.clone(), source })).transpose()?;
    placements(&bytes, &Resolver { base, limits: *limits }).map_err(|why| PlantError::Gltf { file, why })
}

fn placements(bytes: &[u8], resolver: &Resolver) -> Result<(Vec<Placement>, serde_json::Value), String> {
    let Opened { doc, raw, buffers, .. } = open(bytes, resolver)?;
    let mut out = Vec::new();
    let mut stack: Vec<(gltf::Node, DMat4, usize)> =
        root_nodes(&doc).into_iter().map(|n| (n, DMat4::IDENTITY, 0)).collect();
    let mut visits = 0usize;
    while let Some((node, parent, depth)) = stack.pop() {
        visits += 1;
        check_visit(&resolver.limits, depth, visits)?;
        let m = parent * Mat4::from_cols_array_2d(&node.transform().matrix()).as_dmat4();
        if !m.is_finite() {
            return Err(format!("node {} has a non-finite transform", node.index()));
        }
        let role = &raw["nodes"][node.index()]["extras"]["sylva"];
        let ground = role == "ground" || role == "crown";
        if let Some(mesh) = node.mesh().filter(|_| !ground) {
            let name = node.name().or(mesh.name()).map_or_else(|| format!("mesh {}", mesh.index()), str::to_string);
            let ext = &raw["nodes"][node.index()]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
            let rows =
                if ext.is_object() { instance_rows(&doc, &buffers, ext, node.index())? } else { vec![DMat4::IDENTITY] };
            if out.len() + rows.len() > MAX_ELEMENTS {
                return Err(format!("more than {MAX_ELEMENTS} placements"));
            }
            for (k, row) in rows.into_iter().enumerate() {
                let what = format!("node {} (`{name}`), instance {k}", node.index());
                let mut p = placement(&(m * row), &name).map_err(|e| format!("{what}: {e}"))?;
                p.mesh = mesh.name().map(str::to_string);
                out.push(p);
            }
        }
        for c in node.children() {
            stack.push((c, m, depth + 1));
        }
    }
    Ok((out, raw["asset"]["extras"].clone()))
}

/// The instance matrices of a node's `EXT_mesh_gpu_instancing` attributes (floats; rotations
/// also normalized bytes or shorts).
fn instance_rows(
    doc: &gltf::Document,
    buffers: &[Vec<u8>],
    attributes: &serde_json::Value,
    node: usize,
) -> Result<Vec<DMat4>, String> {
    let read = |key: &str, dims: Dimensions| -> Result<Option<Vec<Vec<f32>>>, String> {
        let Some(index) = attributes.get(key) else { return Ok(None) };
        let index = index.as_u64().ok_or_else(|| format!("node {node}: {key} is not an accessor index"))? as usize;
        let acc =
            doc.accessors().nth(index).ok_or_else(|| format!("node {node}: {key} accessor {index} does not exist"))?;
        // Rotations may be normalized bytes or shorts (as the extension allows), the rest floats.
        let types: &[DataType] =
            if key == "ROTATION" { &[DataType::F32, DataType::I8, DataType::I16] } else { &[DataType::F32] };
        check_accessor(&acc, key, types, dims)?;
        if acc.data_type() != DataType::F32 && !acc.normalized() {
            return Err(format!("node {node}: {key} accessor {index} holds integers that are not normalized"));
        }
        let n = if dims == Dimensions::Vec4 { 4 } else { 3 };
        Ok(Some(match n {
            4 => super::primitive::read_floats::<4>(&acc, buffers).into_iter().map(|v| v.to_vec()).collect(),
            _ => super::primitive::read_floats::<3>(&acc, buffers).into_iter().map(|v| v.to_vec()).collect(),
        }))
    };
    let t = read("TRANSLATION", Dimensions::Vec3)?;
    let r = read("ROTATION", Dimensions::Vec4)?;
    // A unit quaternion in normalized bytes is off its length by up to 2 · 0.5/127.
    let accessor = |i: &serde_json::Value| i.as_u64().and_then(|i| doc.accessors().nth(i as usize));
    let unit_tolerance = match attributes.get("ROTATION").and_then(accessor).map(|a| a.data_type()) {
        Some(DataType::I8) => 1e-2,
        _ => 1e-3,
    };
    let s = read("SCALE", Dimensions::Vec3)?;
    let counts: Vec<usize> = [&t, &r, &s].iter().filter_map(|a| a.as_ref().map(Vec::len)).collect();
    let n = *counts.first().ok_or_else(|| format!("node {node}: EXT_mesh_gpu_instancing without attributes"))?;
    if counts.iter().any(|&c| c != n) {
        return Err(format!("node {node}: instance attributes of different lengths {counts:?}"));
    }
    (0..n)
        .map(|i| {
            let v = |a: &Option<Vec<Vec<f32>>>, d: &[f64]| {
                a.as_ref().map_or(d.to_vec(), |a| a[i].iter().map(|&x| x as f64).collect())
            };
            let (t, r, s) = (v(&t, &[0.0; 3]), v(&r, &[0.0, 0.0, 0.0, 1.0]), v(&s, &[1.0; 3]));
            if t.iter().chain(&r).chain(&s).any(|x| !x.is_finite()) {
                return Err(format!("node {node}: instance {i} has a non-finite value"));
            }
            let q = DQuat::from_xyzw(r[0], r[1], r[2], r[3]);
            if (q.length() - 1.0).abs() > unit_tolerance {
                return Err(format!("node {node}: instance {i}'s rotation is not a unit quaternion"));
            }
            Ok(DMat4::from_scale_rotation_translation(
                DVec3::new(s[0], s[1], s[2]),
                q.normalize(),
                DVec3::new(t[0], t[1], t[2]),
            ))
        })
        .collect()
}

/// A world matrix as a placement: upright (within [`MAX_TILT_DEG`]), positive scales.
fn placement(m: &DMat4, name: &str) -> Result<Placement, String> {
    let (scale, rotation, translation) = m.to_scale_rotation_translation();
    if !(scale.is_finite() && scale.min_element() > 0.0) {
        return Err(format!("scale {scale}: must be positive (a mirrored or flattened plant)"));
    }
    let up = rotation * DVec3::Y;
    let tilt = up.y.clamp(-1.0, 1.0).acos().to_degrees();
    if tilt > MAX_TILT_DEG {
        return Err(format!("tilted {tilt:.1}° from upright (at most {MAX_TILT_DEG}°)"));
    }
    let x = rotation * DVec3::X;
    Ok(Placement {
        name: name.to_string(),
        mesh: None,
        translation: translation.to_array(),
        yaw: (-x.z).atan2(x.x),
        scale: scale.to_array(),
    })
}
