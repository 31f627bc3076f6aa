//! Safe glTF import into a [`PlantModel`].

use std::collections::HashMap;
use std::io::Cursor;
use std::path::Path;
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use image::RgbaImage;

use super::checks::{check_accessor, check_refs, check_semantics, check_views};
use super::extensions::{UvTransform, check_extensions};
use super::resolve::{Resolver, split_glb};
use super::{LoadLimits, PART_PREFIX};
use super::{LoadReport, MaterialReport, PartMap};
use crate::PlantError;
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

fn load_inner(
    bytes: &[u8],
    resolver: Resolver,
    name: &str,
    parts: &PartMap,
) -> Result<(PlantModel, LoadReport), String> {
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
    let buffers = load_buffers(&doc, blob, &resolver)?;
    check_views(&doc, &buffers)?;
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
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => doc.nodes().filter(|n| !doc.nodes().any(|p| p.children().any(|c| c.index() == n.index()))).collect(),
    };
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
        if depth > resolver.limits.max_node_depth || visits > 100_000 {
            return Err(format!(
                "node hierarchy deeper than {} or larger than 100000 visits",
                resolver.limits.max_node_depth
            ));
        }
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

/// Reads an accessor that [`check_accessor`] accepted: its elements, or zeros when it has no view.
fn read_or_zeros<T: Copy>(acc: &gltf::Accessor, read: Option<impl Iterator<Item = T>>, zero: T) -> Vec<T> {
    match (acc.view(), read) {
        (Some(_), Some(it)) => it.collect(),
        _ => vec![zero; acc.count()],
    }
}

struct Loader<'a> {
    doc: &'a gltf::Document,
    raw: &'a serde_json::Value,
    buffers: &'a [Vec<u8>],
    resolver: &'a Resolver,
    /// KHR_mesh_quantization: integer positions, normals and UVs are allowed.
    quantized: bool,
    parts: &'a PartMap,
    images: HashMap<usize, Arc<RgbaImage>>,
    materials: Vec<Material>,
    material_map: HashMap<Option<usize>, (usize, PartKind)>,
    report: Vec<MaterialReport>,
}

/// Reads float vectors from an accessor [`check_accessor`] accepted: f32, or normalised and
/// plain integers (KHR_mesh_quantization); zeros when it has no view.
fn read_floats<const N: usize>(acc: &gltf::Accessor, buffers: &[Vec<u8>]) -> Vec<[f32; N]> {
    let Some(view) = acc.view() else { return vec![[0.0; N]; acc.count()] };
    let buf = &buffers[view.buffer().index()][view.offset()..view.offset() + view.length()];
    let (ty, norm) = (acc.data_type(), acc.normalized());
    let comp = ty.size();
    let stride = view.stride().unwrap_or(acc.size());
    let value = |b: &[u8]| -> f32 {
        match ty {
            DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            DataType::I8 if norm => (b[0] as i8 as f32 / 127.0).max(-1.0),
            DataType::I8 => b[0] as i8 as f32,
            DataType::U8 if norm => b[0] as f32 / 255.0,
            DataType::U8 => b[0] as f32,
            DataType::I16 if norm => (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0),
            DataType::I16 => i16::from_le_bytes([b[0], b[1]]) as f32,
            DataType::U16 if norm => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
            DataType::U16 => u16::from_le_bytes([b[0], b[1]]) as f32,
            DataType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        }
    };
    (0..acc.count())
        .map(|i| {
            let base = acc.offset() + i * stride;
            std::array::from_fn(|k| value(&buf[base + k * comp..base + (k + 1) * comp]))
        })
        .collect()
}

impl Loader<'_> {
    fn primitive(&mut self, prim: &gltf::Primitive, m: Mat4, mesh: usize) -> Result<Option<Primitive>, String> {
        if prim.mode() != Mode::Triangles {
            return Ok(None); // points/lines/strips carry no surface we light
        }
        let what = format!("mesh {mesh} primitive {}", prim.index());
        let pos_acc = prim.get(&gltf::Semantic::Positions).ok_or_else(|| format!("{what} has no POSITION"))?;
        // KHR_mesh_quantization allows integer positions, normals and UVs.
        let (pos_types, normal_types, uv_types): (&[DataType], &[DataType], &[DataType]) = if self.quantized {
            use DataType::*;
            (&[F32, I8, U8, I16, U16], &[F32, I8, I16], &[F32, I8, U8, I16, U16])
        } else {
            (&[DataType::F32], &[DataType::F32], &[DataType::F32, DataType::U8, DataType::U16])
        };
        check_accessor(&pos_acc, "POSITION", pos_types, Dimensions::Vec3)?;
        let normal_acc = prim.get(&gltf::Semantic::Normals);
        if let Some(a) = &normal_acc {
            check_accessor(a, "NORMAL", normal_types, Dimensions::Vec3)?;
            if a.data_type() != DataType::F32 && !a.normalized() {
                return Err(format!("{what}: integer NORMAL accessor {} must be normalized", a.index()));
            }
        }
        let uv_acc = prim.get(&gltf::Semantic::TexCoords(0));
        if let Some(a) = &uv_acc {
            check_accessor(a, "TEXCOORD_0", uv_types, Dimensions::Vec2)?;
            if !self.quantized && a.data_type() != DataType::F32 && !a.normalized() {
                return Err(format!(
                    "{what}: integer TEXCOORD_0 must be normalized (or the file use KHR_mesh_quantization)"
                ));
            }
        }
        if let Some(a) = prim.indices() {
            check_accessor(&a, "indices", &[DataType::U8, DataType::U16, DataType::U32], Dimensions::Scalar)?;
        }
        let material = prim.material();
        let transform = match material.index() {
            Some(m) => UvTransform::of(&self.raw["materials"][m]["pbrMetallicRoughness"]["baseColorTexture"])
                .map_err(|e| format!("material {m}: {e}"))?,
            None => None,
        };
        let uv_set = transform
            .and_then(|t| t.tex_coord)
            .unwrap_or_else(|| material.pbr_metallic_roughness().base_color_texture().map_or(0, |t| t.tex_coord()));
        let uv_acc = if uv_set == 0 {
            uv_acc
        } else {
            let a = prim.get(&gltf::Semantic::TexCoords(uv_set)).ok_or_else(|| {
                format!("{what}: the base colour texture uses TEXCOORD_{uv_set}, which the primitive lacks")
            })?;
            check_accessor(&a, "TEXCOORD", uv_types, Dimensions::Vec2)?;
            Some(a)
        };
        for (name, a) in [("NORMAL", &normal_acc), ("TEXCOORD", &uv_acc)] {
            if let Some(a) = a
                && a.count() != pos_acc.count()
            {
                return Err(format!("{what}: {name} has {} elements but POSITION has {}", a.count(), pos_acc.count()));
            }
        }
        let reader = prim.reader(|b| self.buffers.get(b.index()).map(|d| &d[..]));
        let positions: Vec<[f32; 3]> = read_floats(&pos_acc, self.buffers);
        if let Some(i) = positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(format!("{what}: POSITION {i} is not finite (rejected)"));
        }
        let n = positions.len();
        let indices: Vec<u32> = match prim.indices() {
            Some(acc) => read_or_zeros(&acc, reader.read_indices().map(|r| r.into_u32()), 0),
            None => (0..n as u32).collect(),
        };
        if let Some(bad) = indices.iter().find(|&&i| i as usize >= n) {
            return Err(format!("{what}: index {bad} is out of range for {n} vertices"));
        }
        if let Some(acc) = prim.indices() {
            let restart = match acc.data_type() {
                DataType::U8 => 0xff,
                DataType::U16 => 0xffff,
                _ => u32::MAX,
            };
            if indices.contains(&restart) {
                return Err(format!("{what}: index {restart} is the primitive-restart value, not allowed in glTF"));
            }
        }
        let indices: Vec<u32> = indices[..indices.len() / 3 * 3].to_vec();
        let mut normals: Vec<[f32; 3]> = match &normal_acc {
            Some(acc) => read_floats(acc, self.buffers),
            None => Vec::new(),
        };
        // Normals must be unit length (the spec's rule); non-finite or non-unit ones are
        // rejected, not repaired: they point at a broken exporter. Quantized ones are unit
        // to within their precision (1/127 for bytes).
        let tolerance = if normal_acc.as_ref().is_some_and(|a| a.data_type() != DataType::F32) { 0.02 } else { 1e-3 };
        if let Some(i) = normals.iter().position(|v| {
            let l = Vec3::from(*v).length();
            !l.is_finite() || (l - 1.0).abs() > tolerance
        }) && normal_acc.as_ref().is_some_and(|a| a.view().is_some())
        {
            return Err(format!("{what}: NORMAL {i} is not a finite unit vector (rejected)"));
        }
        if normals.len() != n {
            normals = vertex_normals(&positions, &indices);
        }
        let mut uvs: Vec<[f32; 2]> = match &uv_acc {
            Some(acc) => read_floats(acc, self.buffers),
            None => Vec::new(),
        };
        if let Some(t) = transform {
            uvs.iter_mut().for_each(|uv| *uv = t.apply(*uv));
        }
        if uvs.len() != n || uvs.iter().any(|uv| !uv.iter().all(|c| c.is_finite())) {
            uvs = vec![[0.0, 0.0]; n];
        }
        // A texture whose UVs leave 0..1 under a wrapping sampler repeats (tiled cards).
        let wraps = material.pbr_metallic_roughness().base_color_texture().is_some_and(|t| {
            let s = t.texture().sampler();
            s.wrap_s() != gltf::texture::WrappingMode::ClampToEdge
                || s.wrap_t() != gltf::texture::WrappingMode::ClampToEdge
        });
        let outside = uvs.iter().any(|uv| uv.iter().any(|c| !(-1e-4..=1.0001).contains(c)));
        let repeat = wraps && outside;
        // Into model space; a mirroring transform flips the winding back.
        if m == Mat4::IDENTITY {
            let normals = normals.iter().map(|v| repair_normal(Vec3::from(*v))).collect();
            let (material, part) = self.material(material)?;
            self.materials[material].repeat |= repeat;
            return Ok(Some(Primitive { part: Some(part), material, positions, normals, uvs, indices }));
        }
        let nm = Mat3::from_mat4(m).inverse().transpose();
        let positions: Vec<[f32; 3]> =
            positions.iter().map(|p| m.transform_point3(Vec3::from(*p)).to_array()).collect();
        let normals: Vec<[f32; 3]> = normals.iter().map(|v| repair_normal(nm * Vec3::from(*v))).collect();
        let mut indices = indices;
        if m.determinant() < 0.0 {
            for t in indices.chunks_exact_mut(3) {
                t.swap(1, 2);
            }
        }
        let (material, part) = self.material(material)?;
        self.materials[material].repeat |= repeat;
        Ok(Some(Primitive { part: Some(part), material, positions, normals, uvs, indices }))
    }

    fn material(&mut self, mat: gltf::Material) -> Result<(usize, PartKind), String> {
        if let Some(&hit) = self.material_map.get(&mat.index()) {
            return Ok(hit);
        }
        let pbr = mat.pbr_metallic_roughness();
        let factor = pbr.base_color_factor();
        // A texture whose source lives only in an extension (or is missing) counts as none.
        let json = self.doc.as_json();
        let source = pbr
            .base_color_texture()
            .map(|t| {
                let t = t.texture().index();
                // EXT_texture_webp names its WebP image in the texture's extension object.
                let webp = self.raw["textures"][t]["extensions"]["EXT_texture_webp"]["source"].as_u64();
                webp.map_or(json.textures[t].source.value(), |w| w as usize)
            })
            .filter(|&s| s < json.images.len());
        let image = match source {
            Some(i) => self.image(i)?,
            None => Arc::new(RgbaImage::from_pixel(1, 1, image::Rgba([255; 4]))),
        };
        let image = if factor.iter().all(|&f| f == 1.0) { image } else { Arc::new(tint(&image, factor)) };
        // BLEND (leaf and grass cards, mostly) is drawn as the masked foliage it is.
        let (cutoff, mode) = match mat.alpha_mode() {
            gltf::material::AlphaMode::Opaque => (None, "OPAQUE"),
            gltf::material::AlphaMode::Mask => (Some(mat.alpha_cutoff().unwrap_or(0.5)), "MASK"),
            gltf::material::AlphaMode::Blend => (Some(mat.alpha_cutoff().unwrap_or(0.5)), "BLEND"),
        };
        let name = mat.name().unwrap_or("").to_owned();
        let (part, why) = match self.parts.get(&name) {
            Some(&k) => (k, format!("mapped: `{name}` = \"{}\"", k.tag())),
            None => part_of(&name, cutoff.is_some(), mat.double_sided()),
        };
        self.report.push(MaterialReport {
            name: name.clone(),
            part,
            why,
            alpha_mode: mode.to_string(),
            double_sided: mat.double_sided(),
        });
        self.materials.push(Material {
            name,
            base_color: image,
            alpha_cutoff: cutoff,
            double_sided: mat.double_sided(),
            transmission: None,
            repeat: false,
        });
        let hit = (self.materials.len() - 1, part);
        self.material_map.insert(mat.index(), hit);
        Ok(hit)
    }

    fn image(&mut self, index: usize) -> Result<Arc<RgbaImage>, String> {
        if let Some(img) = self.images.get(&index) {
            return Ok(img.clone());
        }
        let what = format!("image {index}");
        let img = self.doc.images().nth(index).ok_or_else(|| format!("{what} does not exist"))?;
        let bytes = match img.source() {
            gltf::image::Source::View { view, .. } => {
                let buf = &self.buffers[view.buffer().index()];
                buf[view.offset()..view.offset() + view.length()].to_vec()
            }
            gltf::image::Source::Uri { uri, .. } => self.resolver.fetch(uri, &what)?,
        };
        let limits = self.resolver.limits;
        let mut reader =
            image::ImageReader::new(Cursor::new(&bytes)).with_guessed_format().map_err(|e| format!("{what}: {e}"))?;
        let mut lim = image::Limits::default();
        lim.max_image_width = Some(limits.max_image_side);
        lim.max_image_height = Some(limits.max_image_side);
        lim.max_alloc = Some(limits.max_image_bytes);
        reader.limits(lim);
        let decoded = reader.decode().map_err(|e| format!("{what} cannot be decoded: {e}"))?;
        let rgba = Arc::new(decoded.into_rgba8());
        self.images.insert(index, rgba.clone());
        Ok(rgba)
    }
}

/// Part of a material and why: our own `sylva:` tag, else a guess from the name and alpha
/// mode.
fn part_of(name: &str, masked: bool, double_sided: bool) -> (PartKind, String) {
    if let Some(tag) = name.strip_prefix(PART_PREFIX)
        && let Some(k) = PartKind::ALL.into_iter().find(|k| k.tag() == tag)
    {
        return (k, format!("tagged `{name}`"));
    }
    let lower = name.to_ascii_lowercase();
    let word = |words: &[&'static str]| words.iter().find(|w| lower.contains(*w)).copied();
    if let Some(w) = word(&["petal", "flower", "blossom", "bloom"]) {
        (PartKind::Petal, format!("name contains `{w}`"))
    } else if let Some(w) = word(&["leaf", "leaves", "foliage", "needle", "frond"]) {
        (PartKind::Leaf, format!("name contains `{w}`"))
    } else if masked && double_sided {
        (PartKind::Leaf, "alpha-masked and double-sided (a card)".into())
    } else {
        (PartKind::Stem, "no leaf or petal word in the name, not a double-sided masked card".into())
    }
}

/// Unit normals pass unchanged; others are normalised; non-finite or zero ones are repaired
/// to +Y rather than rejected.
fn repair_normal(n: Vec3) -> [f32; 3] {
    let l2 = n.length_squared();
    if !n.is_finite() || l2 < 1e-20 {
        [0.0, 1.0, 0.0]
    } else if (l2 - 1.0).abs() < 1e-6 {
        n.to_array()
    } else {
        n.normalize().to_array()
    }
}

fn tint(img: &RgbaImage, f: [f32; 4]) -> RgbaImage {
    let mut out = img.clone();
    for p in out.pixels_mut() {
        for (c, f) in p.0.iter_mut().zip(f) {
            *c = (*c as f32 * f.clamp(0.0, 1.0)).round() as u8;
        }
    }
    out
}

/// Joins the primitives of each (material, part) into one, in order of first appearance: a
/// model exported as many meshes draws in as few calls as it has materials.
fn merge_by_material(prims: Vec<Primitive>) -> Vec<Primitive> {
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
fn vertex_normals(pos: &[[f32; 3]], idx: &[u32]) -> Vec<[f32; 3]> {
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
