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
use super::resolve::{Resolver, split_glb};
use super::{LoadLimits, PART_PREFIX};
use crate::PlantError;
use crate::model::{Material, PartKind, PlantModel, Primitive};

/// Loads a `.gltf` or `.glb` file; external files must lie inside its folder.
pub fn load_gltf(path: &Path, limits: &LoadLimits) -> Result<PlantModel, PlantError> {
    let file = path.display().to_string();
    let io = |source| PlantError::Io { file: file.clone(), source };
    let bytes = crate::files::read_limited(path, limits.max_file_bytes).map_err(io)?;
    let base = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
    let base =
        base.map(|b| b.canonicalize().map_err(|source| PlantError::Io { file: file.clone(), source })).transpose()?;
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    load_inner(&bytes, Resolver { base, limits: *limits }, &name).map_err(|why| PlantError::Gltf { file, why })
}

/// Loads a model from bytes in memory; only embedded data (GLB blob, `data:` URIs) resolves.
pub fn load_gltf_slice(bytes: &[u8], name: &str, limits: &LoadLimits) -> Result<PlantModel, PlantError> {
    load_inner(bytes, Resolver { base: None, limits: *limits }, name)
        .map_err(|why| PlantError::Gltf { file: name.to_owned(), why })
}

fn load_inner(bytes: &[u8], resolver: Resolver, name: &str) -> Result<PlantModel, String> {
    let (json, blob) = if bytes.starts_with(b"glTF") {
        let chunks = split_glb(bytes)?;
        (chunks.json, chunks.bin)
    } else {
        (bytes, None)
    };
    let root: gltf::json::Root =
        gltf::json::deserialize::from_slice(json).map_err(|e| format!("invalid glTF JSON: {e}"))?;
    let raw: serde_json::Value = serde_json::from_slice(json).map_err(|e| format!("invalid glTF JSON: {e}"))?;
    check_semantics(&raw)?;
    check_refs(&root)?;
    let doc = gltf::Document::from_json_without_validation(root);
    let buffers = load_buffers(&doc, blob, &resolver)?;
    check_views(&doc, &buffers)?;
    let mut loader = Loader {
        doc: &doc,
        buffers: &buffers,
        resolver: &resolver,
        images: HashMap::new(),
        materials: Vec::new(),
        material_map: HashMap::new(),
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
    Ok(PlantModel { name: name.to_owned(), primitives, materials: loader.materials })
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
    buffers: &'a [Vec<u8>],
    resolver: &'a Resolver,
    images: HashMap<usize, Arc<RgbaImage>>,
    materials: Vec<Material>,
    material_map: HashMap<Option<usize>, (usize, PartKind)>,
}

impl Loader<'_> {
    fn primitive(&mut self, prim: &gltf::Primitive, m: Mat4, mesh: usize) -> Result<Option<Primitive>, String> {
        if prim.mode() != Mode::Triangles {
            return Ok(None); // points/lines/strips carry no surface we light
        }
        let what = format!("mesh {mesh} primitive {}", prim.index());
        let pos_acc = prim.get(&gltf::Semantic::Positions).ok_or_else(|| format!("{what} has no POSITION"))?;
        check_accessor(&pos_acc, "POSITION", &[DataType::F32], Dimensions::Vec3)?;
        let normal_acc = prim.get(&gltf::Semantic::Normals);
        if let Some(a) = &normal_acc {
            check_accessor(a, "NORMAL", &[DataType::F32], Dimensions::Vec3)?;
        }
        let uv_acc = prim.get(&gltf::Semantic::TexCoords(0));
        if let Some(a) = &uv_acc {
            check_accessor(a, "TEXCOORD_0", &[DataType::F32, DataType::U8, DataType::U16], Dimensions::Vec2)?;
        }
        if let Some(a) = prim.indices() {
            check_accessor(&a, "indices", &[DataType::U8, DataType::U16, DataType::U32], Dimensions::Scalar)?;
        }
        let material = prim.material();
        let uv_set = material.pbr_metallic_roughness().base_color_texture().map_or(0, |t| t.tex_coord());
        let uv_acc = if uv_set == 0 {
            uv_acc
        } else {
            let a = prim.get(&gltf::Semantic::TexCoords(uv_set)).ok_or_else(|| {
                format!("{what}: the base colour texture uses TEXCOORD_{uv_set}, which the primitive lacks")
            })?;
            check_accessor(&a, "TEXCOORD", &[DataType::F32, DataType::U8, DataType::U16], Dimensions::Vec2)?;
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
        let positions = read_or_zeros(&pos_acc, reader.read_positions(), [0.0f32; 3]);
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
        let mut normals = match &normal_acc {
            Some(acc) => read_or_zeros(acc, reader.read_normals(), [0.0f32; 3]),
            None => Vec::new(),
        };
        // Normals must be unit length (the spec's rule); non-finite or non-unit ones are
        // rejected, not repaired: they point at a broken exporter.
        if let Some(i) = normals.iter().position(|v| {
            let l = Vec3::from(*v).length();
            !l.is_finite() || (l - 1.0).abs() > 1e-3
        }) && normal_acc.as_ref().is_some_and(|a| a.view().is_some())
        {
            return Err(format!("{what}: NORMAL {i} is not a finite unit vector (rejected)"));
        }
        if normals.len() != n {
            normals = vertex_normals(&positions, &indices);
        }
        let mut uvs = match &uv_acc {
            Some(acc) => read_or_zeros(acc, reader.read_tex_coords(uv_set).map(|r| r.into_f32()), [0.0f32; 2]),
            None => Vec::new(),
        };
        if uvs.len() != n || uvs.iter().any(|uv| !uv.iter().all(|c| c.is_finite())) {
            uvs = vec![[0.0, 0.0]; n];
        }
        // Into model space; a mirroring transform flips the winding back.
        if m == Mat4::IDENTITY {
            let normals = normals.iter().map(|v| repair_normal(Vec3::from(*v))).collect();
            let (material, part) = self.material(material)?;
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
            .map(|t| json.textures[t.texture().index()].source.value())
            .filter(|&s| s < json.images.len());
        let image = match source {
            Some(i) => self.image(i)?,
            None => Arc::new(RgbaImage::from_pixel(1, 1, image::Rgba([255; 4]))),
        };
        let image = if factor.iter().all(|&f| f == 1.0) { image } else { Arc::new(tint(&image, factor)) };
        let cutoff = match mat.alpha_mode() {
            gltf::material::AlphaMode::Opaque => None,
            gltf::material::AlphaMode::Mask => Some(mat.alpha_cutoff().unwrap_or(0.5)),
            gltf::material::AlphaMode::Blend => Some(0.5),
        };
        let name = mat.name().unwrap_or("").to_owned();
        let part = part_of(&name, cutoff.is_some(), mat.double_sided());
        self.materials.push(Material {
            name,
            base_color: image,
            alpha_cutoff: cutoff,
            double_sided: mat.double_sided(),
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

/// Part of a material: our own `sylva:` tag, else a guess from the name and alpha mode.
fn part_of(name: &str, masked: bool, double_sided: bool) -> PartKind {
    if let Some(tag) = name.strip_prefix(PART_PREFIX)
        && let Some(k) = PartKind::ALL.into_iter().find(|k| k.tag() == tag)
    {
        return k;
    }
    let lower = name.to_ascii_lowercase();
    if ["petal", "flower", "blossom", "bloom"].iter().any(|w| lower.contains(w)) {
        PartKind::Petal
    } else if ["leaf", "leaves", "foliage", "needle", "frond"].iter().any(|w| lower.contains(w))
        || (masked && double_sided)
    {
        PartKind::Leaf
    } else {
        PartKind::Stem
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
