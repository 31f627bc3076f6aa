//! glTF round trip of the built-in species and loading of the Khronos validator samples.

use std::path::{Path, PathBuf};

use sylva_plants::gltf_io::{LoadLimits, load_gltf, load_gltf_slice, to_glb};
use sylva_plants::species::builtin;

#[test]
fn export_then_import_gives_the_same_mesh() {
    for recipe in builtin() {
        let (model, _) = recipe.build().unwrap();
        let glb = to_glb(&model).unwrap();
        let back = load_gltf_slice(&glb, recipe.name, &LoadLimits::default()).unwrap();
        assert_eq!(back.primitives.len(), model.primitives.len(), "{}", recipe.name);
        // Node traversal order is not part of the format: match primitives by part.
        for p in &model.primitives {
            let q = back.primitives.iter().find(|q| q.part == p.part).unwrap();
            let name = recipe.name;
            assert!(p.positions == q.positions, "{name}: positions differ");
            assert!(p.normals == q.normals, "{name}: normals differ");
            assert!(p.uvs == q.uvs, "{name}: uvs differ");
            assert!(p.indices == q.indices, "{name}: indices differ");
            let (mp, mq) = (&model.materials[p.material], &back.materials[q.material]);
            assert_eq!(mp.alpha_cutoff, mq.alpha_cutoff);
            assert_eq!(mp.double_sided, mq.double_sided);
            assert!(*mp.base_color == *mq.base_color, "texture of {name} differs");
        }
        assert_eq!(back.triangle_counts(), model.triangle_counts());
        assert_eq!(back.bounding_sphere(), model.bounding_sphere());
    }
}

fn validator_dir() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/testdata/gltf-validator");
    d.is_dir().then_some(d)
}

fn samples(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for sub in std::fs::read_dir(dir).unwrap().flatten() {
        if sub.path().is_dir() {
            for f in std::fs::read_dir(sub.path()).unwrap().flatten() {
                let p = f.path();
                if matches!(p.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")) {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

fn report_errors(p: &Path) -> Option<u64> {
    let r = std::fs::read_to_string(format!("{}.report.json", p.display())).ok()?;
    let v: serde_json::Value = serde_json::from_str(&r).ok()?;
    v["issues"]["numErrors"].as_u64()
}

#[test]
fn validator_samples_load_or_fail_cleanly() {
    let Some(dir) = validator_dir() else {
        eprintln!("shared/testdata/gltf-validator not found; skipping");
        return;
    };
    let files = samples(&dir);
    assert!(files.len() > 100, "only {} samples", files.len());
    let mut loaded = Vec::new();
    for f in &files {
        let r = std::panic::catch_unwind(|| load_gltf(f, &LoadLimits::default()));
        let r = r.unwrap_or_else(|_| panic!("loader panicked on {}", f.display()));
        match r {
            Ok(m) => loaded.push((f.clone(), m.triangles())),
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains(&*f.display().to_string()) && !msg.contains('\n'), "unclear error: {msg}");
            }
        }
    }
    // Samples the validator reports as valid that hold a triangle mesh must load.
    for m in [
        "mesh/valid.gltf",
        "mesh_data/index_buffer_degenerate_triangle.gltf",
        "mesh/primitive_generated_tangent_space.gltf",
    ] {
        let p = dir.join(m);
        assert_eq!(report_errors(&p), Some(0), "{m} is expected to be valid");
        assert!(
            loaded.iter().any(|(f, t)| f == &p && *t > 0),
            "{m} did not load: {:?}",
            load_gltf(&p, &LoadLimits::default()).err()
        );
    }
    assert!(!loaded.is_empty());
}

/// Accessor indices the loader reads: POSITION, NORMAL, TEXCOORD_n and indices.
fn used_accessors(json: &serde_json::Value) -> Vec<u64> {
    let mut out = Vec::new();
    for m in json["meshes"].as_array().into_iter().flatten() {
        for p in m["primitives"].as_array().into_iter().flatten() {
            if let Some(attrs) = p["attributes"].as_object() {
                for (k, v) in attrs {
                    if k == "POSITION" || k == "NORMAL" || k.starts_with("TEXCOORD_") {
                        out.extend(v.as_u64());
                    }
                }
            }
            out.extend(p["indices"].as_u64());
        }
    }
    out
}

/// Whether a validator error touches data the loader uses (geometry, indices, materials,
/// textures, images, buffers), rather than skins, morph targets or custom attributes.
fn affects_us(code: &str, pointer: Option<&str>, json: Option<&serde_json::Value>) -> bool {
    // Morph targets, skins and their weights are not loaded.
    if ["TARGET", "MORPH", "JOINTS", "WEIGHTS"].iter().any(|w| code.contains(w)) {
        return false;
    }
    let Some(p) = pointer else { return true }; // byte-offset errors: the container itself
    if p.contains("/targets") || p.contains("/weights") || p.contains("/skins") || p.contains("/animations") {
        return false;
    }
    if let Some(rest) = p.split("/attributes/").nth(1) {
        return rest.starts_with("POSITION") || rest.starts_with("NORMAL") || rest.starts_with("TEXCOORD_");
    }
    if let Some(rest) = p.strip_prefix("/accessors/") {
        let idx: Option<u64> = rest.split('/').next().and_then(|s| s.parse().ok());
        return match (idx, json) {
            (Some(i), Some(j)) => used_accessors(j).contains(&i),
            _ => true,
        };
    }
    true
}

#[test]
fn validator_errors_on_what_we_use_are_rejected() {
    let Some(dir) = validator_dir() else { return };
    let mut checked = 0;
    for f in samples(&dir) {
        let Ok(r) = std::fs::read_to_string(format!("{}.report.json", f.display())) else { continue };
        let report: serde_json::Value = serde_json::from_str(&r).unwrap();
        let json: Option<serde_json::Value> = std::fs::read(&f).ok().and_then(|b| serde_json::from_slice(&b).ok());
        let relevant: Vec<String> = report["issues"]["messages"]
            .as_array()
            .into_iter()
            .flatten()
            .filter(|m| {
                m["severity"] == 0 && affects_us(m["code"].as_str().unwrap_or(""), m["pointer"].as_str(), json.as_ref())
            })
            .map(|m| format!("{} at {}", m["code"], m["pointer"]))
            .collect();
        if relevant.is_empty() {
            continue;
        }
        checked += 1;
        if let Ok(m) = load_gltf(&f, &LoadLimits::default()) {
            panic!("{} loaded ({} triangles) despite {:?}", f.display(), m.triangles(), relevant);
        }
    }
    assert!(checked > 50, "only {checked} samples with relevant errors");
}

#[test]
fn uris_cannot_leave_the_model_folder() {
    let root = std::env::temp_dir().join(format!("sylva-uri-{}", std::process::id()));
    let models = root.join("models");
    std::fs::create_dir_all(&models).unwrap();
    std::fs::write(root.join("secret.bin"), [0u8; 64]).unwrap();
    std::fs::write(models.join("inside.bin"), [0u8; 64]).unwrap();
    let gltf = |uri: &str| {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"uri":"{uri}","byteLength":36}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]}}"#
        )
    };
    for uri in [
        "../secret.bin",
        "/etc/passwd",
        "file:///etc/passwd",
        "%2e%2e/secret.bin",
        "%2Fetc%2Fpasswd",
        "%FF%FE",
        "sub/../../secret.bin",
    ] {
        let f = models.join("m.gltf");
        std::fs::write(&f, gltf(uri)).unwrap();
        let e = load_gltf(&f, &LoadLimits::default()).err().unwrap_or_else(|| panic!("`{uri}` was read"));
        let msg = e.to_string();
        assert!(msg.contains("m.gltf") && msg.contains(&uri[..uri.len().min(8)]), "{msg}");
    }
    std::fs::write(models.join("m.gltf"), gltf("inside.bin")).unwrap();
    assert!(load_gltf(&models.join("m.gltf"), &LoadLimits::default()).is_ok());
    std::fs::remove_dir_all(&root).ok();
}
