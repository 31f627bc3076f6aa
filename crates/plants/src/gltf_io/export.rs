//! Writes a [`PlantModel`] as a self-contained binary glTF (`.glb`) with embedded PNGs, and
//! the builder that scenes and tiles ([`super::scene_glb`]) assemble their GLBs with.

use std::io::Cursor;
use std::path::Path;

use serde_json::{Value, json};

use crate::error::PlantError;
use crate::model::PlantModel;

/// Material names carry the part tag so that our own files round-trip exactly.
pub const PART_PREFIX: &str = "sylva:";

/// glTF's `ARRAY_BUFFER` and `ELEMENT_ARRAY_BUFFER` targets.
const VERTICES: u32 = 34962;
const INDICES: u32 = 34963;

/// A binary buffer being filled with views and accessors over them.
pub(super) struct BinWriter {
    pub(super) bin: Vec<u8>,
    pub(super) views: Vec<Value>,
    pub(super) accessors: Vec<Value>,
}

impl BinWriter {
    pub(super) fn new() -> Self {
        Self { bin: Vec::new(), views: Vec::new(), accessors: Vec::new() }
    }

    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut v = json!({ "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len() });
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }

    /// An accessor of float vectors; `target` 34962 (ARRAY_BUFFER) for vertex attributes,
    /// none for instance attributes.
    pub(super) fn floats<const N: usize>(
        &mut self,
        data: &[[f32; N]],
        kind: &str,
        bounds: bool,
        target: Option<u32>,
    ) -> usize {
        let bytes: Vec<u8> = data.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let mut a = json!({ "bufferView": view, "componentType": 5126, "count": data.len(), "type": kind });
        if bounds && !data.is_empty() {
            let mut lo = [f32::INFINITY; N];
            let mut hi = [f32::NEG_INFINITY; N];
            for v in data {
                for k in 0..N {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            a["min"] = json!(lo.to_vec());
            a["max"] = json!(hi.to_vec());
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    /// A vertex attribute of normalised unsigned bytes, four a vertex (a colour).
    /// An accessor of unit quaternions as normalized 16-bit integers (8 B an element instead
    /// of 16: `EXT_mesh_gpu_instancing` allows them for `ROTATION`, no extension needed). A
    /// component is off by at most 1/65534, a rotation by under 0.004°.
    pub(super) fn snorm16x4(&mut self, data: &[[f32; 4]]) -> usize {
        let bytes: Vec<u8> = data.iter().flatten().flat_map(|&f| (snorm16(f)).to_le_bytes()).collect();
        let view = self.view(&bytes, None);
        self.accessors.push(json!({
            "bufferView": view, "componentType": 5122, "normalized": true, "count": data.len(), "type": "VEC4"
        }));
        self.accessors.len() - 1
    }

    pub(super) fn unorm8x4(&mut self, data: &[[u8; 4]]) -> usize {
        let view = self.view(data.as_flattened(), Some(VERTICES));
        self.accessors.push(json!({
            "bufferView": view, "componentType": 5121, "normalized": true, "count": data.len(), "type": "VEC4"
        }));
        self.accessors.len() - 1
    }

    fn indices(&mut self, data: &[u32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(INDICES));
        self.accessors
            .push(json!({ "bufferView": view, "componentType": 5125, "count": data.len(), "type": "SCALAR" }));
        self.accessors.len() - 1
    }
}

/// A value in [-1, 1] as glTF's normalized signed short (`c / 32767`, never -32768).
pub(super) fn snorm16(f: f32) -> i16 {
    (f.clamp(-1.0, 1.0) * 32767.0).round() as i16
}

/// Where a mesh's textures go: into the GLB's own buffer, or beside it as PNG files named
/// `<stem>_<material>.png` (a tileset's shared meshes), their bytes kept for the caller, or
/// only named so (files that another call wrote).
pub(super) enum Images {
    Embedded,
    Files { stem: String, written: Vec<(String, Vec<u8>)> },
    Named { stem: String },
}

/// A GLB being assembled: meshes with their materials and textures, nodes, and any buffers
/// of other files that its accessors read.
pub(super) struct GlbBuilder {
    pub(super) w: BinWriter,
    pub(super) meshes: Vec<Value>,
    pub(super) materials: Vec<Value>,
    pub(super) images: Vec<Value>,
    pub(super) nodes: Vec<Value>,
    /// Buffers after the GLB's own (buffer 0): `{"uri", "byteLength"}`.
    pub(super) external: Vec<Value>,
    pub(super) extensions: Vec<&'static str>,
    pub(super) image_mode: Images,
    /// Per image, its sampler: 0 mipmapped, 1 without mipmaps.
    pub(super) image_samplers: Vec<usize>,
    /// Whether alpha-masked textures are sampled without mipmaps: a viewer that averages a
    /// leaf texture's alpha into its mipmaps and then tests it against the cutoff erodes
    /// leaves and needles to nothing at a distance (three.js does); scenes set this, single
    /// models keep the one mipmapped sampler.
    pub(super) masks_unmipped: bool,
}

impl GlbBuilder {
    pub(super) fn new(image_mode: Images) -> Self {
        Self {
            w: BinWriter::new(),
            meshes: Vec::new(),
            materials: Vec::new(),
            images: Vec::new(),
            nodes: Vec::new(),
            external: Vec::new(),
            extensions: Vec::new(),
            image_mode,
            image_samplers: Vec::new(),
            masks_unmipped: false,
        }
    }

    /// Marks an extension as used (once).
    pub(super) fn uses(&mut self, extension: &'static str) {
        if !self.extensions.contains(&extension) {
            self.extensions.push(extension);
        }
    }

    /// Adds the model's primitives as one mesh and its materials (with their textures), in
    /// that order in the buffer (so a single model's GLB is byte for byte what it was).
    pub(super) fn mesh(&mut self, model: &PlantModel) -> Result<usize, String> {
        let first = self.materials.len();
        let mut primitives = Vec::new();
        for p in &model.primitives {
            let pos = self.w.floats(&p.positions, "VEC3", true, Some(VERTICES));
            let nrm = self.w.floats(&p.normals, "VEC3", false, Some(VERTICES));
            let uv = self.w.floats(&p.uvs, "VEC2", false, Some(VERTICES));
            let idx = self.w.indices(&p.indices);
            let mut attributes = json!({ "POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv });
            // Where each vertex hangs from, for shaping (an application attribute: other
            // readers skip it).
            if p.anchors.len() == p.positions.len() {
                attributes["_ANCHOR"] = json!(self.w.floats(&p.anchors, "VEC3", false, Some(VERTICES)));
            }
            primitives.push(json!({
                "attributes": attributes,
                "indices": idx,
                "material": first + p.material,
                "mode": 4,
            }));
        }
        for (i, m) in model.materials.iter().enumerate() {
            let png = || {
                let mut png = Vec::new();
                m.base_color
                    .write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
                    .map_err(|e| format!("encoding texture of material {i}: {e}"))
                    .map(|_| png)
            };
            let image = match &mut self.image_mode {
                Images::Embedded => json!({ "bufferView": self.w.view(&png()?, None), "mimeType": "image/png" }),
                Images::Files { stem, written } => {
                    let file = format!("{stem}_{i}.png");
                    written.push((file.clone(), png()?));
                    json!({ "uri": file, "mimeType": "image/png" })
                }
                Images::Named { stem } => json!({ "uri": format!("{stem}_{i}.png"), "mimeType": "image/png" }),
            };
            self.images.push(image);
            self.image_samplers.push(usize::from(self.masks_unmipped && m.alpha_cutoff.is_some()));
            // Tag by the part of the first primitive using this material.
            let part = model.primitives.iter().find(|p| p.material == i).map(|p| p.kind().tag()).unwrap_or("stem");
            let texture = self.images.len() - 1;
            let mut mat = json!({
                "name": format!("{PART_PREFIX}{part}"),
                "pbrMetallicRoughness": { "baseColorTexture": { "index": texture }, "metallicFactor": 0.0, "roughnessFactor": 1.0 },
                "doubleSided": m.double_sided,
            });
            if let Some(c) = m.alpha_cutoff {
                mat["alphaMode"] = json!("MASK");
                mat["alphaCutoff"] = json!(c);
            }
            self.materials.push(mat);
        }
        self.meshes.push(json!({ "name": model.name, "primitives": primitives }));
        Ok(self.meshes.len() - 1)
    }

    /// The GLB bytes, with `extras` on the asset.
    pub(super) fn finish(mut self, extras: Value) -> Result<Vec<u8>, String> {
        let textures: Vec<Value> =
            self.image_samplers.iter().enumerate().map(|(i, s)| json!({ "source": i, "sampler": s })).collect();
        while !self.w.bin.len().is_multiple_of(4) {
            self.w.bin.push(0);
        }
        let mut asset = json!({ "version": "2.0", "generator": "sylva" });
        if !extras.is_null() {
            asset["extras"] = extras;
        }
        let mut buffers = vec![json!({ "byteLength": self.w.bin.len() })];
        buffers.extend(self.external);
        let mut root = json!({
            "asset": asset,
            "scene": 0,
            "scenes": [{ "nodes": (0..self.nodes.len()).collect::<Vec<_>>() }],
            "nodes": self.nodes,
            "meshes": self.meshes,
            "accessors": self.w.accessors,
            "bufferViews": self.w.views,
            "buffers": buffers,
        });
        if !self.materials.is_empty() {
            root["materials"] = json!(self.materials);
        }
        if !textures.is_empty() {
            root["textures"] = json!(textures);
            root["images"] = json!(self.images);
            let mut samplers = vec![json!({ "magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497 })];
            if self.image_samplers.contains(&1) {
                samplers.push(json!({ "magFilter": 9729, "minFilter": 9729, "wrapS": 10497, "wrapT": 10497 }));
            }
            root["samplers"] = json!(samplers);
        }
        if !self.extensions.is_empty() {
            root["extensionsUsed"] = json!(self.extensions);
        }
        let mut json_bytes = serde_json::to_vec(&root).map_err(|e| e.to_string())?;
        while !json_bytes.len().is_multiple_of(4) {
            json_bytes.push(b' ');
        }
        let total = 12 + 8 + json_bytes.len() + 8 + self.w.bin.len();
        let total32 = u32::try_from(total).map_err(|_| "larger than 4 GiB, the most a GLB holds".to_string())?;
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&total32.to_le_bytes());
        out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json_bytes);
        out.extend_from_slice(&(self.w.bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&self.w.bin);
        Ok(out)
    }
}

/// Encodes the model as GLB bytes.
pub fn to_glb(model: &PlantModel) -> Result<Vec<u8>, PlantError> {
    let err = |why: String| PlantError::Gltf { file: model.name.clone(), why };
    let mut b = GlbBuilder::new(Images::Embedded);
    let mesh = b.mesh(model).map_err(err)?;
    b.nodes.push(json!({ "mesh": mesh, "name": model.name }));
    b.finish(Value::Null).map_err(err)
}

/// Writes the model to `path` as GLB (through a temporary file, so a crash leaves no half file).
pub fn write_glb(model: &PlantModel, path: &Path) -> Result<(), PlantError> {
    let bytes = to_glb(model)?;
    let tmp = path.with_extension("glb.tmp");
    let io = |source| PlantError::Io { file: path.display().to_string(), source };
    std::fs::write(&tmp, &bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}
