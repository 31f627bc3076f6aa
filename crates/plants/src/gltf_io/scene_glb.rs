//! Scenes as binary glTF: models placed by nodes and instanced (`EXT_mesh_gpu_instancing`),
//! point clouds (`POINTS` primitives with colours and sizes), and meshes shared between many
//! GLBs (a tileset's tiles) through a buffer and textures written once beside them.

use serde_json::{Value, json};

use super::export::{BinWriter, GlbBuilder, Images};
use crate::error::PlantError;
use crate::model::PlantModel;

/// Per-instance transforms of a mesh (glTF `EXT_mesh_gpu_instancing`): one row per instance,
/// applied as translation · rotation · scale, in the node's frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Instances {
    /// Translations, metres.
    pub translation: Vec<[f32; 3]>,
    /// Unit quaternions (x, y, z, w).
    pub rotation: Vec<[f32; 4]>,
    /// Scales per axis.
    pub scale: Vec<[f32; 3]>,
}

impl Instances {
    /// Number of instances.
    pub fn len(&self) -> usize {
        self.translation.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.translation.is_empty()
    }
}

/// Points drawn as a glTF `POINTS` primitive: position, colour (`COLOR_0`, linear) and the
/// side of the square each point stands for (`_SIZE`, metres: an application attribute that
/// viewers without it skip), unlit (`KHR_materials_unlit`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointCloud {
    /// Positions in the node's frame, metres.
    pub positions: Vec<[f32; 3]>,
    /// Linear RGBA.
    pub colors: Vec<[u8; 4]>,
    /// Point sides, metres.
    pub sizes: Vec<f32>,
}

impl PointCloud {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Adds a point whose colour is in sRGB (as textures and point samples hold it).
    pub fn push_srgb(&mut self, position: [f32; 3], srgb: [u8; 3], size: f32) {
        let linear = |c: u8| (crate::texture::srgb_to_linear(c as f32 / 255.0) * 255.0).round() as u8;
        self.positions.push(position);
        self.colors.push([linear(srgb[0]), linear(srgb[1]), linear(srgb[2]), 255]);
        self.sizes.push(size);
    }
}

/// A model written once beside many GLBs that use it: its buffer (`bin`, to be written as
/// the file the GLBs name) and its textures (`files`: name and PNG bytes), with the glTF
/// JSON that references them.
#[derive(Debug, Clone)]
pub struct SharedMesh {
    /// The model's vertex and index data.
    pub bin: Vec<u8>,
    /// Texture files: name (`<stem>_<material>.png`) and PNG bytes.
    pub files: Vec<(String, Vec<u8>)>,
    views: Vec<Value>,
    accessors: Vec<Value>,
    mesh: Value,
    materials: Vec<Value>,
    images: Vec<Value>,
    image_samplers: Vec<usize>,
}

impl SharedMesh {
    /// The model's mesh with its textures named after `stem`.
    pub fn new(model: &PlantModel, stem: &str) -> Result<Self, PlantError> {
        let err = |why: String| PlantError::Gltf { file: model.name.clone(), why };
        let mut b = GlbBuilder::new(Images::Files { stem: stem.to_string(), written: Vec::new() });
        b.masks_unmipped = true;
        b.mesh(model).map_err(err)?;
        let Images::Files { written, .. } = b.image_mode else { unreachable!("built with files") };
        Ok(Self {
            bin: b.w.bin,
            files: written,
            views: b.w.views,
            accessors: b.w.accessors,
            mesh: b.meshes.pop().unwrap_or(Value::Null),
            materials: b.materials,
            images: b.images,
            image_samplers: b.image_samplers,
        })
    }
}

/// What a node of a scene shows.
pub enum MeshSource<'a> {
    /// A model, its data and textures embedded in the GLB.
    Model(&'a PlantModel),
    /// A shared model, read from `uri` (its [`SharedMesh::bin`]; textures beside it).
    Shared(&'a SharedMesh, &'a str),
    /// A model embedded but for its textures, read from `<stem>_<material>.png` beside the
    /// GLB (written once by whoever writes many such GLBs: a tileset's ground).
    ModelTexturesBeside(&'a PlantModel, &'a str),
    /// Points.
    Points(&'a PointCloud),
}

/// One mesh of an exported scene: what it shows, where its node stands, and its instances
/// (none: shown once, at the node).
pub struct SceneMesh<'a> {
    /// The node's name (a species' name: what an inventory reading the file back calls it).
    pub name: &'a str,
    /// The mesh.
    pub mesh: MeshSource<'a>,
    /// The node's translation.
    pub translation: [f32; 3],
    /// The instances, if instanced.
    pub instances: Option<&'a Instances>,
    /// What the node is when it is no plant: `"ground"` (the terrain) or `"crown"` (the
    /// crown part of a plant whose bole node is the plant), written as `"extras": {"sylva":
    /// role}`, so that reading the file back as an inventory leaves it out.
    pub role: Option<&'static str>,
}

/// Offsets a JSON index by `base`.
fn shift(v: &mut Value, base: usize) {
    if let Some(i) = v.as_u64() {
        *v = json!(i as usize + base);
    }
}

/// Instance attribute arrays written into one GLB so far: the attribute, its rows, the
/// accessor. Nodes whose rows are equal share one accessor: a shaped plant's parts share
/// their rotations, its crown and the trunk through it their translations.
type Written = Vec<(&'static str, Vec<f32>, usize)>;

/// Bytes of instance attributes [`scene_glb`] writes for these sets in one GLB: each set's
/// translation (12 B a row), rotation (8 B: normalized shorts) and scale (12 B), an array
/// equal to an earlier one's of the same attribute written once.
pub fn instance_bytes(sets: &[&Instances]) -> u64 {
    let mut bytes = 0u64;
    for (k, i) in sets.iter().enumerate() {
        let before = &sets[..k];
        let n = i.len() as u64;
        bytes += 12 * n * u64::from(!before.iter().any(|b| b.translation == i.translation));
        bytes += 8 * n * u64::from(!before.iter().any(|b| b.rotation == i.rotation));
        bytes += 12 * n * u64::from(!before.iter().any(|b| b.scale == i.scale));
    }
    bytes
}

impl GlbBuilder {
    /// Adds a shared mesh read from `uri`: its views on a buffer of their own, its
    /// accessors, materials and images renumbered after this GLB's.
    fn shared(&mut self, m: &SharedMesh, uri: &str) -> usize {
        self.external.push(json!({ "uri": uri, "byteLength": m.bin.len() }));
        let buffer = self.external.len();
        let (views, accessors) = (self.w.views.len(), self.w.accessors.len());
        let (materials, images) = (self.materials.len(), self.images.len());
        for v in &m.views {
            let mut v = v.clone();
            v["buffer"] = json!(buffer);
            self.w.views.push(v);
        }
        for a in &m.accessors {
            let mut a = a.clone();
            shift(&mut a["bufferView"], views);
            self.w.accessors.push(a);
        }
        self.images.extend(m.images.iter().cloned());
        self.image_samplers.extend(&m.image_samplers);
        for mat in &m.materials {
            let mut mat = mat.clone();
            shift(&mut mat["pbrMetallicRoughness"]["baseColorTexture"]["index"], images);
            self.materials.push(mat);
        }
        let mut mesh = m.mesh.clone();
        if let Some(prims) = mesh["primitives"].as_array_mut() {
            for p in prims {
                if let Some(attrs) = p["attributes"].as_object_mut() {
                    attrs.values_mut().for_each(|a| shift(a, accessors));
                }
                shift(&mut p["indices"], accessors);
                shift(&mut p["material"], materials);
            }
        }
        self.meshes.push(mesh);
        self.meshes.len() - 1
    }

    /// Adds a point cloud as a `POINTS` mesh with one unlit white material.
    fn points(&mut self, name: &str, p: &PointCloud) -> Result<usize, String> {
        if p.is_empty() || p.colors.len() != p.len() || p.sizes.len() != p.len() {
            return Err(format!("{name}: point attributes differ in length or are none"));
        }
        let pos = self.w.floats(&p.positions, "VEC3", true, Some(34962));
        let color = self.w.unorm8x4(&p.colors);
        let sizes: Vec<[f32; 1]> = p.sizes.iter().map(|&s| [s]).collect();
        let size = self.w.floats(&sizes, "SCALAR", false, Some(34962));
        self.uses("KHR_materials_unlit");
        self.materials.push(json!({
            "name": "points",
            "pbrMetallicRoughness": { "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
            "extensions": { "KHR_materials_unlit": {} },
        }));
        let material = self.materials.len() - 1;
        self.meshes.push(json!({
            "name": name,
            "primitives": [{ "attributes": { "POSITION": pos, "COLOR_0": color, "_SIZE": size }, "material": material, "mode": 0 }],
        }));
        Ok(self.meshes.len() - 1)
    }

    /// An instance attribute's accessor: the one already written when an earlier node of
    /// this GLB had the same rows of the same attribute (`written`), else a new one that
    /// `write` encodes.
    fn instance_accessor<const N: usize>(
        &mut self,
        written: &mut Written,
        data: &[[f32; N]],
        attribute: &'static str,
        write: impl FnOnce(&mut BinWriter, &[[f32; N]]) -> usize,
    ) -> usize {
        let flat = data.as_flattened();
        if let Some(&(_, _, a)) = written.iter().find(|(k, d, _)| *k == attribute && d.as_slice() == flat) {
            return a;
        }
        let a = write(&mut self.w, data);
        written.push((attribute, flat.to_vec(), a));
        a
    }

    /// A node showing `mesh` at `translation`, instanced when `instances` are given.
    fn node(&mut self, mesh: usize, m: &SceneMesh, written: &mut Written) -> Result<(), String> {
        let mut node = json!({ "mesh": mesh, "name": m.name });
        if m.translation != [0.0; 3] {
            node["translation"] = json!(m.translation.to_vec());
        }
        if let Some(i) = m.instances {
            let n = i.translation.len();
            if i.rotation.len() != n || i.scale.len() != n || n == 0 {
                return Err(format!("{}: instance rows differ in length or are none", m.name));
            }
            let t =
                self.instance_accessor(written, &i.translation, "TRANSLATION", |w, d| w.floats(d, "VEC3", true, None));
            let r = self.instance_accessor(written, &i.rotation, "ROTATION", |w, d| w.snorm16x4(d));
            let s = self.instance_accessor(written, &i.scale, "SCALE", |w, d| w.floats(d, "VEC3", false, None));
            node["extensions"] =
                json!({ "EXT_mesh_gpu_instancing": { "attributes": { "TRANSLATION": t, "ROTATION": r, "SCALE": s } } });
            self.uses("EXT_mesh_gpu_instancing");
        }
        if let Some(role) = m.role {
            node["extras"] = json!({ "sylva": role });
        }
        self.nodes.push(node);
        Ok(())
    }
}

/// Encodes a scene as one GLB: each mesh once (embedded, shared from a file beside it, or
/// points), placed by its node and, where it has instances, drawn once per instance
/// (`EXT_mesh_gpu_instancing`, listed as used, not required); `extras` (the CRS and origin,
/// say) go on the asset. `name` labels errors.
pub fn scene_glb(meshes: &[SceneMesh], extras: Value, name: &str) -> Result<Vec<u8>, PlantError> {
    let err = |why: String| PlantError::Gltf { file: name.to_string(), why };
    let mut b = GlbBuilder::new(Images::Embedded);
    b.masks_unmipped = true;
    let mut written = Vec::new();
    for m in meshes {
        let mesh = match m.mesh {
            MeshSource::Model(model) => b.mesh(model).map_err(err)?,
            MeshSource::Shared(shared, uri) => b.shared(shared, uri),
            MeshSource::ModelTexturesBeside(model, stem) => {
                b.image_mode = Images::Named { stem: stem.to_string() };
                let mesh = b.mesh(model).map_err(err)?;
                b.image_mode = Images::Embedded;
                mesh
            }
            MeshSource::Points(points) => b.points(m.name, points).map_err(err)?,
        };
        b.node(mesh, m, &mut written).map_err(err)?;
    }
    b.finish(extras).map_err(err)
}
