//! Safe glTF import into a [`PlantModel`]: the entry points, the buffers and the walk through
//! the scene graph. Primitives are read in `primitive.rs`, materials and images in
//! `material.rs`.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::Mat4;
use image::RgbaImage;

use super::checks::{check_refs, check_semantics, check_views};
use super::extensions::check_extensions;
use super::mesh_ops::merge_by_material;
use super::resolve::{Resolver, split_glb};
use super::{LoadLimits, LoadReport, MaterialReport, PartMap};
use crate::error::PlantError;
use crate::model::{Material, PartKind, PlantModel, Primitive};

/// Loads a `.gltf` or `.glb` file; external files must lie inside its folder.
pub fn load_gltf(path: &Path, limits: &LoadLimits) -> Result<PlantModel, PlantError> {
    load_gltf_with(path, limits, &PartMap::new()).map(|(m, _)| m)
}

/// Loads a `.gltf` or `.glb` file with materials mapped to parts by name, and reports what
/// was read: extensions, each material's part and why, what was ignored.
pub fn load_gltf_with(
    path: &Path,
    limits: &LoadLimits,
    parts: &PartMap,
) -> Result<(PlantModel, LoadReport), PlantError> {
    let file = path.display().to_string();
    let io = |source| PlantError::Io { file: file.clone(), source };
    let bytes = crate::files::read_limited(path, limits.max_file_bytes).map_err(io)?;
    let base = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
    let base =
        base.map(|b| b.canonicalize().map_err(|source| PlantError::Io { file: file.clone(), source })).transpose()?;
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    load_inner(&bytes, Resolver { base, limits: *limits }, &name, parts).map_err(|why| PlantError::Gltf { file, why })
}

/// Loads a model from bytes in memory; only embedded data (GLB blob, `data:` URIs) resolves.
pub fn load_gltf_slice(bytes: &[u8], name: &str, limits: &LoadLimits) -> Result<PlantModel, PlantError> {
    load_inner(bytes, Resolver { base: None, limits: *limits }, name, &PartMap::new())
        .map(|(m, _)| m)
        .map_err(|why| PlantError::Gltf { file: name.to_owned(), why })
}

/// A glTF file parsed, checked (extensions, semantics, references, views) and its buffers
/// resolved within limits.
pub(super) struct Opened {
    pub(super) doc: gltf::Document,
    pub(super) raw: serde_json::Value,
    pub(super) buffers: Vec<Vec<u8>>,
    pub(super) extensions: super::Extensions,
}

/// Opens `bytes` (GLB or JSON glTF) as [`Opened`].
pub(super) fn open(bytes: &[u8], resolver: &Resolver) -> Result<Opened, String> {
    let (json, blob) = if bytes.starts_with(b"glTF") {
        let chunks = split_glb(bytes)?;
        (chunks.json, chunks.bin)
    } else {
        (bytes, None)
    };
    let root: gltf::json::Root =
        gltf::json::deserialize::from_slice(json).map_err(|e| format!("invalid glTF JSON: {e}"))?;
    let raw: serde_json::Value = serde_json::from_slice(json).map_err(|e| format!("invalid glTF JSON: {e}"))?;
    let extensions = check_extensions(&raw)?;
    check_semantics(&raw)?;
    check_refs(&root)?;
    let doc = gltf::Document::from_json_without_validation(root);
    let buffers = load_buffers(&doc, blob, resolver)?;
    check_views(&doc, &buffers)?;
    Ok(Opened { doc, raw, buffers, extensions })
}

/// Refuses a walk through the scene graph past the limits' depth or number of visits (a node
/// reached along several paths is visited once per path).
pub(super) fn check_visit(limits: &LoadLimits, depth: usize, visits: usize) -> Result<(), String> {
    if depth > limits.max_node_depth || visits > limits.max_node_visits {
        return Err(format!(
            "node hierarchy deeper than {} or larger than {} visits",
            limits.max_node_depth, limits.max_node_visits
        ));
    }
    Ok(())
}

/// The root nodes of the default scene (or of the first, or every node without a parent).
pub(super) fn root_nodes(doc: &gltf::Document) -> Vec<gltf::Node<'_>> {
    match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => doc.nodes().filter(|n| !doc.nodes().any(|p| p.children().any(|c| c.index() == n.index()))).collect(),
    }
}

fn load_inner(
    bytes: &[u8],
    resolver: Resolver,
    name: &str,
    parts: &PartMap,
) -> Result<(PlantModel, LoadReport), String> {
    let Opened { doc, raw, buffers, extensions } = open(bytes, &resolver)?;
    let mut notes = Vec::new();
    for (what, n) in [
        ("camera", raw["cameras"].as_array().map_or(0, Vec::len)),
        ("skin", raw["skins"].as_array().map_or(0, Vec::len)),
        ("animation", raw["animations"].as_array().map_or(0, Vec::len)),
        ("light", raw["extensions"]["KHR_lights_punctual"]["lights"].as_array().map_or(0, Vec::len)),
    ] {
        if n > 0 {
            notes.push(format!("{n} {what}{} ignored", if n == 1 { "" } else { "s" }));
        }
    }
    let instanced = raw["nodes"]
        .as_array()
        .map_or(0, |n| n.iter().filter(|n| n["extensions"]["EXT_mesh_gpu_instancing"].is_object()).count());
    if instanced > 0 {
        notes.push(format!(
            "{instanced} instanced node{} (EXT_mesh_gpu_instancing) drawn once each: a planted scene reads as plants through [[inventory]] file = \"…\"",
            if instanced == 1 { "" } else { "s" }
        ));
    }
    let mut loader = Loader {
        doc: &doc,
        raw: &raw,
        buffers: &buffers,
        resolver: &resolver,
        quantized: extensions.uses("KHR_mesh_quantization"),
        parts,
        images: HashMap::new(),
        materials: Vec::new(),
        material_map: HashMap::new(),
        report: Vec::new(),
    };
    let mut primitives = Vec::new();
    let roots = root_nodes(&doc);
    let scene_has_mesh = !roots.is_empty() && doc.nodes().any(|n| n.mesh().is_some());
    // Every primitive counts toward the model's triangle limit, wherever it comes from.
    let mut triangles = 0usize;
    let max_triangles = resolver.limits.max_triangles;
    let mut add = |out: &mut Vec<Primitive>, p: Option<Primitive>| -> Result<(), String> {
        let Some(p) = p else { return Ok(()) };
        triangles += p.triangles();
        if triangles > max_triangles {
            return Err(format!("more than {max_triangles} triangles"));
        }
        out.push(p);
        Ok(())
    };
    let mut stack: Vec<(gltf::Node, Mat4, usize)> = roots.into_iter().map(|n| (n, Mat4::IDENTITY, 0)).collect();
    let mut visits = 0usize;
    while let Some((node, parent, depth)) = stack.pop() {
        visits += 1;
        check_visit(&resolver.limits, depth, visits)?;
        let m = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if !m.is_finite() {
            return Err(format!("node {} has a non-finite transform", node.index()));
        }
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                add(&mut primitives, loader.primitive(&prim, m, mesh.index())?)?;
            }
        }
        for c in node.children() {
            stack.push((c, m, depth + 1));
        }
    }
    if primitives.is_empty() && !scene_has_mesh {
        // A library file with meshes but no nodes: take each mesh as it is.
        for mesh in doc.meshes() {
            for prim in mesh.primitives() {
                add(&mut primitives, loader.primitive(&prim, Mat4::IDENTITY, mesh.index())?)?;
            }
        }
    }
    if primitives.is_empty() {
        return Err("no triangle primitives with positions".into());
    }
    let primitives = merge_by_material(primitives);
    let report = LoadReport { extensions, materials: loader.report, notes };
    Ok((PlantModel { name: name.to_owned(), primitives, materials: loader.materials }, report))
}

fn load_buffers(doc: &gltf::Document, blob: Option<&[u8]>, resolver: &Resolver) -> Result<Vec<Vec<u8>>, String> {
    let mut out = Vec::new();
    for b in doc.buffers() {
        let what = format!("buffer {}", b.index());
        let data = match b.source() {
            gltf::buffer::Source::Bin => {
                blob.ok_or_else(|| format!("{what} refers to a GLB BIN chunk that is missing"))?.to_vec()
            }
            gltf::buffer::Source::Uri(uri) => resolver.fetch(uri, &what)?,
        };
        if data.len() < b.length() {
            return Err(format!("{what} declares {} bytes but only {} are present", b.length(), data.len()));
        }
        out.push(data);
    }
    Ok(out)
}

pub(super) struct Loader<'a> {
    pub(super) doc: &'a gltf::Document,
    pub(super) raw: &'a serde_json::Value,
    pub(super) buffers: &'a [Vec<u8>],
    pub(super) resolver: &'a Resolver,
    /// KHR_mesh_quantization: integer positions, normals and UVs are allowed.
    pub(super) quantized: bool,
    pub(super) parts: &'a PartMap,
    pub(super) images: HashMap<usize, Arc<RgbaImage>>,
    pub(super) materials: Vec<Material>,
    pub(super) material_map: HashMap<Option<usize>, (usize, PartKind)>,
    pub(super) report: Vec<MaterialReport>,
}
