//! Writes a [`PlantModel`] as a self-contained binary glTF (`.glb`) with embedded PNGs.

use std::io::Cursor;
use std::path::Path;

use serde_json::{Value, json};

use crate::PlantError;
use crate::model::PlantModel;

/// Material names carry the part tag so that our own files round-trip exactly.
pub const PART_PREFIX: &str = "sylva:";

struct BinWriter {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl BinWriter {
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

    fn floats<const N: usize>(&mut self, data: &[[f32; N]], kind: &str, bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(34962));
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

    fn indices(&mut self, data: &[u32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(34963));
        self.accessors
            .push(json!({ "bufferView": view, "componentType": 5125, "count": data.len(), "type": "SCALAR" }));
        self.accessors.len() - 1
    }
}

/// Encodes the model as GLB bytes.
pub fn to_glb(model: &PlantModel) -> Result<Vec<u8>, PlantError> {
    let err = |why: String| PlantError::Gltf { file: model.name.clone(), why };
    let mut w = BinWriter { bin: Vec::new(), views: Vec::new(), accessors: Vec::new() };
    let mut primitives = Vec::new();
    for p in &model.primitives {
        let pos = w.floats(&p.positions, "VEC3", true);
        let nrm = w.floats(&p.normals, "VEC3", false);
        let uv = w.floats(&p.uvs, "VEC2", false);
        let idx = w.indices(&p.indices);
        primitives.push(json!({
            "attributes": { "POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv },
            "indices": idx,
            "material": p.material,
            "mode": 4,
        }));
    }
    let mut images = Vec::new();
    let mut materials = Vec::new();
    for (i, m) in model.materials.iter().enumerate() {
        let mut png = Vec::new();
        m.base_color
            .write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| err(format!("encoding texture of material {i}: {e}")))?;
        let view = w.view(&png, None);
        images.push(json!({ "bufferView": view, "mimeType": "image/png" }));
        // Tag by the part of the first primitive using this material.
        let part = model.primitives.iter().find(|p| p.material == i).map(|p| p.kind().tag()).unwrap_or("stem");
        let mut mat = json!({
            "name": format!("{PART_PREFIX}{part}"),
            "pbrMetallicRoughness": { "baseColorTexture": { "index": i }, "metallicFactor": 0.0, "roughnessFactor": 1.0 },
            "doubleSided": m.double_sided,
        });
        if let Some(c) = m.alpha_cutoff {
            mat["alphaMode"] = json!("MASK");
            mat["alphaCutoff"] = json!(c);
        }
        materials.push(mat);
    }
    let textures: Vec<Value> = (0..images.len()).map(|i| json!({ "source": i, "sampler": 0 })).collect();
    while !w.bin.len().is_multiple_of(4) {
        w.bin.push(0);
    }
    let root = json!({
        "asset": { "version": "2.0", "generator": "sylva" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0, "name": model.name }],
        "meshes": [{ "name": model.name, "primitives": primitives }],
        "materials": materials,
        "textures": textures,
        "images": images,
        "samplers": [{ "magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497 }],
        "accessors": w.accessors,
        "bufferViews": w.views,
        "buffers": [{ "byteLength": w.bin.len() }],
    });
    let mut json_bytes = serde_json::to_vec(&root).map_err(|e| err(e.to_string()))?;
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let total = 12 + 8 + json_bytes.len() + 8 + w.bin.len();
    let total32 = u32::try_from(total).map_err(|_| err("model is larger than 4 GiB".into()))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(w.bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&w.bin);
    Ok(out)
}

/// Writes the model to `path` as GLB (through a temporary file, so a crash leaves no half file).
pub fn write_glb(model: &PlantModel, path: &Path) -> Result<(), PlantError> {
    let bytes = to_glb(model)?;
    let tmp = path.with_extension("glb.tmp");
    let io = |source| PlantError::Io { file: path.display().to_string(), source };
    std::fs::write(&tmp, &bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}
