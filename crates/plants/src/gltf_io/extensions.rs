//! glTF extensions: which are implemented, which change nothing in Sylva's lighting model and
//! are ignored, and which a file may not require (a conforming loader refuses those).

use serde::Serialize;

/// Extensions the loader implements.
pub const SUPPORTED: [&str; 3] = ["EXT_texture_webp", "KHR_texture_transform", "KHR_mesh_quantization"];

/// Extensions that change nothing Sylva draws: PBR material layers (the lighting model has its
/// own specular and translucency), variants, lights, and texture formats with a fallback.
pub const IGNORED: [&str; 17] = [
    "KHR_materials_specular",
    "KHR_materials_ior",
    "KHR_materials_emissive_strength",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_iridescence",
    "KHR_materials_anisotropy",
    "KHR_materials_dispersion",
    "KHR_materials_unlit",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_materials_variants",
    "KHR_lights_punctual",
    "KHR_xmp_json_ld",
    "KHR_animation_pointer",
    "KHR_materials_diffuse_transmission",
];

/// What to do about an extension a file requires but Sylva does not implement.
fn advice(ext: &str) -> &'static str {
    match ext {
        "KHR_draco_mesh_compression" => {
            "decompress it, e.g. `gltf-transform copy in.glb out.glb` (writes plain buffers)"
        }
        "EXT_meshopt_compression" => {
            "decompress it, e.g. `gltf-transform copy in.glb out.glb` or `gltfpack -i in.glb -o out.glb -noq`"
        }
        "KHR_texture_basisu" => "re-encode the textures, e.g. `gltf-transform png in.glb out.glb`",
        "EXT_texture_avif" => "re-encode the textures, e.g. `gltf-transform webp in.glb out.glb`",
        _ => "export without it",
    }
}

/// The extensions of a file.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Extensions {
    /// `extensionsUsed`.
    pub used: Vec<String>,
    /// `extensionsRequired`.
    pub required: Vec<String>,
    /// Used ones that change nothing here (or whose data has a core fallback) and are skipped.
    pub ignored: Vec<String>,
}

impl Extensions {
    /// Whether the file uses an extension.
    pub fn uses(&self, name: &str) -> bool {
        self.used.iter().any(|u| u == name)
    }
}

fn names(v: &serde_json::Value) -> Result<Vec<String>, String> {
    match v {
        serde_json::Value::Null => Ok(Vec::new()),
        serde_json::Value::Array(a) => a
            .iter()
            .map(|s| s.as_str().map(str::to_owned).ok_or_else(|| "extension names must be strings".to_string()))
            .collect(),
        _ => Err("extensionsUsed/extensionsRequired must be arrays".into()),
    }
}

/// Checks `asset.version` (2.x) and `extensionsRequired` (each implemented or harmless to skip).
pub(super) fn check_extensions(raw: &serde_json::Value) -> Result<Extensions, String> {
    let version = raw["asset"]["version"].as_str().ok_or("asset.version is missing")?;
    let major = version.split('.').next().unwrap_or("");
    if major != "2" {
        return Err(format!("asset.version `{version}`: Sylva reads glTF 2.x"));
    }
    if let Some(min) = raw["asset"]["minVersion"].as_str()
        && min.split('.').next() != Some("2")
    {
        return Err(format!("asset.minVersion `{min}`: Sylva reads glTF 2.x"));
    }
    let used = names(&raw["extensionsUsed"])?;
    let required = names(&raw["extensionsRequired"])?;
    for r in &required {
        if !SUPPORTED.contains(&r.as_str()) && !IGNORED.contains(&r.as_str()) {
            return Err(format!("requires the extension {r}, which Sylva does not implement: {}", advice(r)));
        }
    }
    let ignored = used.iter().filter(|u| !SUPPORTED.contains(&u.as_str())).cloned().collect();
    Ok(Extensions { used, required, ignored })
}

/// KHR_texture_transform of a texture reference: `uv' = T · R · S · uv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct UvTransform {
    offset: [f32; 2],
    rotation: f32,
    scale: [f32; 2],
    /// A texture coordinate set overriding the reference's own.
    pub(super) tex_coord: Option<u32>,
}

impl UvTransform {
    /// Reads the extension object of a texture info, if any.
    pub(super) fn of(info: &serde_json::Value) -> Result<Option<Self>, String> {
        let t = &info["extensions"]["KHR_texture_transform"];
        if t.is_null() {
            return Ok(None);
        }
        let pair = |k: &str, d: [f32; 2]| -> Result<[f32; 2], String> {
            match &t[k] {
                serde_json::Value::Null => Ok(d),
                v => {
                    let a = v
                        .as_array()
                        .filter(|a| a.len() == 2)
                        .ok_or(format!("KHR_texture_transform.{k} must be two numbers"))?;
                    let f = |x: &serde_json::Value| x.as_f64().map(|x| x as f32).filter(|x| x.is_finite());
                    Ok([f(&a[0]).ok_or("not a finite number")?, f(&a[1]).ok_or("not a finite number")?])
                }
            }
        };
        let rotation = match &t["rotation"] {
            serde_json::Value::Null => 0.0,
            v => v.as_f64().filter(|r| r.is_finite()).ok_or("KHR_texture_transform.rotation must be a number")? as f32,
        };
        let tex_coord = match &t["texCoord"] {
            serde_json::Value::Null => None,
            v => {
                Some(v.as_u64().filter(|&n| n < 8).ok_or("KHR_texture_transform.texCoord must be a small integer")?
                    as u32)
            }
        };
        Ok(Some(Self { offset: pair("offset", [0.0, 0.0])?, rotation, scale: pair("scale", [1.0, 1.0])?, tex_coord }))
    }

    /// Applies the transform (rotation counter-clockwise in UV space, as the extension defines).
    pub(super) fn apply(&self, uv: [f32; 2]) -> [f32; 2] {
        let (s, c) = self.rotation.sin_cos();
        let (x, y) = (uv[0] * self.scale[0], uv[1] * self.scale[1]);
        [c * x + s * y + self.offset[0], -s * x + c * y + self.offset[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn required_extensions_are_refused_unless_implemented() {
        let f = |req: &str| {
            let raw: serde_json::Value = serde_json::from_str(&format!(
                r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": [{req}], "extensionsRequired": [{req}]}}"#
            ))
            .unwrap();
            check_extensions(&raw)
        };
        let e = f(r#""KHR_draco_mesh_compression""#).unwrap_err();
        assert!(e.contains("KHR_draco_mesh_compression") && e.contains("gltf-transform"), "{e}");
        assert!(f(r#""KHR_texture_basisu""#).is_err());
        assert!(f(r#""EXT_meshopt_compression""#).is_err());
        let ok = f(r#""KHR_mesh_quantization""#).unwrap();
        assert!(ok.ignored.is_empty() && ok.uses("KHR_mesh_quantization"));
        let ign = f(r#""KHR_materials_specular""#).unwrap();
        assert_eq!(ign.ignored, vec!["KHR_materials_specular".to_string()]);
        let v3: serde_json::Value = serde_json::from_str(r#"{"asset": {"version": "3.0"}}"#).unwrap();
        assert!(check_extensions(&v3).unwrap_err().contains("3.0"));
    }

    /// The extension's own example: offset (0.5, 0), rotation π/2, scale (2, 2).
    #[test]
    fn texture_transform_follows_the_spec() {
        let info: serde_json::Value = serde_json::from_str(
            r#"{"index": 0, "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.0], "rotation": 1.5707963, "scale": [2.0, 2.0]}}}"#,
        )
        .unwrap();
        let t = UvTransform::of(&info).unwrap().unwrap();
        let p = t.apply([1.0, 0.0]);
        // S: (2, 0); R (counter-clockwise in UV, v down): (0, −2); T: (0.5, −2).
        assert!((p[0] - 0.5).abs() < 1e-5 && (p[1] + 2.0).abs() < 1e-5, "{p:?}");
    }
}
