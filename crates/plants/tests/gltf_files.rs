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
