//! Models made by the tools users have (tests/data/models/: Blender 3.4's glTF exporter, then
//! gltf-transform; each file passes the Khronos validator, see VALIDATION.txt), read as a
//! conforming loader must: required extensions implemented or refused, the node hierarchy
//! applied, parts mapped by name, BLEND cards masked, quantized data dequantized.

use std::path::{Path, PathBuf};

use sylva_plants::gltf_io::{LoadLimits, PartMap, load_gltf, load_gltf_slice, load_gltf_with};
use sylva_plants::{PartKind, PlantModel};

fn model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/models").join(name)
}

fn load(name: &str) -> PlantModel {
    load_gltf(&model(name), &LoadLimits::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn bounds(m: &PlantModel) -> ([f32; 3], [f32; 3]) {
    let mut b = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in m.primitives.iter().flat_map(|p| p.positions.iter()) {
        b.0 = std::array::from_fn(|k| b.0[k].min(p[k]));
        b.1 = std::array::from_fn(|k| b.1[k].max(p[k]));
    }
    b
}

#[test]
fn unsupported_required_extensions_are_refused_by_name() {
    for (file, ext) in
        [("flower_draco.glb", "KHR_draco_mesh_compression"), ("flower_meshopt.glb", "EXT_meshopt_compression")]
    {
        let e = load_gltf(&model(file), &LoadLimits::default()).unwrap_err().to_string();
        assert!(e.contains(ext) && e.contains("gltf-transform"), "{file}: {e}");
    }
    // asset.version 3.0 (the flower with its version edited) is not glTF 2.
    let mut bytes = std::fs::read(model("flower.glb")).unwrap();
    let at = bytes.windows(15).position(|w| w == b"\"version\":\"2.0\"").expect("asset.version");
    bytes[at + 11] = b'3';
    let e = load_gltf_slice(&bytes, "v3", &LoadLimits::default()).unwrap_err().to_string();
    assert!(e.contains("asset.version `3.0`"), "{e}");
}

/// Blender's flower: the parent empty's rotation and 1.5× scale and each child's TRS place
/// the parts where Blender has them (its world-space bounds, recorded by the script in glTF
/// axes); a camera is noted, the light extension listed as ignored.
#[test]
fn the_node_hierarchy_places_every_mesh() {
    let (m, report) = load_gltf_with(&model("flower.glb"), &LoadLimits::default(), &PartMap::new()).unwrap();
    let (lo, hi) = bounds(&m);
    let exp: serde_json::Value = serde_json::from_slice(&std::fs::read(model("flower.bounds.json")).unwrap()).unwrap();
    for k in 0..3 {
        let (el, eh) = (exp["min"][k].as_f64().unwrap() as f32, exp["max"][k].as_f64().unwrap() as f32);
        assert!(
            (lo[k] - el).abs() < 1e-4 && (hi[k] - eh).abs() < 1e-4,
            "axis {k}: {}..{} vs Blender {el}..{eh}",
            lo[k],
            hi[k]
        );
    }
    assert_eq!(m.triangle_counts().total(), 44);
    // Nine meshes with three materials become three primitives.
    assert_eq!(m.primitives.len(), 3);
    assert!(
        report.notes.iter().any(|n| n.contains("camera")) && report.notes.iter().any(|n| n.contains("1 light")),
        "{:?}",
        report.notes
    );
    assert_eq!(report.extensions.ignored, vec!["KHR_lights_punctual".to_string()]);
}

/// "Blatt" (German, opaque, double-sided) is taken for a stem until the scene maps it.
#[test]
fn materials_are_mapped_to_parts_by_name() {
    let plain = load("flower.glb");
    assert_eq!((plain.triangle_counts().leaf, plain.triangle_counts().petal), (0, 0));
    let map: PartMap = [("Blatt".to_string(), PartKind::Leaf), ("blue".to_string(), PartKind::Petal)].into();
    let (m, report) = load_gltf_with(&model("flower.glb"), &LoadLimits::default(), &map).unwrap();
    let c = m.triangle_counts();
    assert_eq!((c.stem, c.leaf, c.petal), (28, 6, 10));
    let blatt = report.materials.iter().find(|r| r.name == "Blatt").unwrap();
    assert_eq!(blatt.part, PartKind::Leaf);
    assert!(blatt.why.contains("mapped"), "{}", blatt.why);
}

/// Alpha-BLENDed cards are masked foliage (cutoff 0.5), two-sided leaves; the tiled card's
/// KHR_texture_transform (Blender: offset (0.25, −1.5), scale 2) is applied to its UVs.
#[test]
fn blend_cards_are_masked_and_texture_transforms_applied() {
    let m = load("card.glb");
    assert!(m.materials.iter().all(|mat| mat.alpha_cutoff == Some(0.5) && mat.double_sided));
    assert_eq!(m.triangle_counts().leaf, 4);
    let uv_range = |p: &sylva_plants::Primitive| {
        let (mut lo, mut hi) = ([f32::MAX; 2], [f32::MIN; 2]);
        for uv in &p.uvs {
            lo = std::array::from_fn(|k| lo[k].min(uv[k]));
            hi = std::array::from_fn(|k| hi[k].max(uv[k]));
        }
        (lo, hi)
    };
    let plain = m.primitives.iter().find(|p| m.materials[p.material].name == "grass card").unwrap();
    let tiled = m.primitives.iter().find(|p| m.materials[p.material].name == "grass card tiled").unwrap();
    let (a, b) = (uv_range(plain), uv_range(tiled));
    // Tiled past 0..1 under glTF's default REPEAT sampler: the texture repeats; the plain card's
    // stays clamped (no bleeding across its edges).
    assert!(m.materials[tiled.material].repeat && !m.materials[plain.material].repeat);
    for k in 0..2 {
        let offset = [0.25, -1.5][k];
        assert!(
            (b.0[k] - (2.0 * a.0[k] + offset)).abs() < 1e-4 && (b.1[k] - (2.0 * a.1[k] + offset)).abs() < 1e-4,
            "{a:?} → {b:?}"
        );
    }
}

/// gltf-transform's WebP card carries its texture (not a white 1×1 stand-in), with the
/// card's transparent border.
#[test]
fn webp_textures_are_decoded() {
    let png = load("card.glb");
    let webp = load("card_webp.glb");
    let (a, b) = (&png.materials[0].base_color, &webp.materials[0].base_color);
    assert_eq!((b.width(), b.height()), (a.width(), a.height()));
    let transparent = b.pixels().filter(|p| p.0[3] < 128).count();
    assert!(transparent > 100, "{transparent} transparent pixels");
    let diff: f64 = a.pixels().zip(b.pixels()).map(|(x, y)| (x.0[3] as f64 - y.0[3] as f64).abs()).sum::<f64>()
        / (a.width() * a.height()) as f64;
    assert!(diff < 8.0, "alpha differs by {diff} on average");
}

/// KHR_mesh_quantization (gltf-transform quantize): integer positions, normals and UVs with
/// a dequantizing node transform give back the float model to within their precision.
#[test]
fn quantized_models_match_their_float_originals() {
    let (f, q) = (load("flower.glb"), load("flower_quantized.glb"));
    assert_eq!(f.triangle_counts(), q.triangle_counts());
    let (fb, qb) = (bounds(&f), bounds(&q));
    for k in 0..3 {
        assert!((fb.0[k] - qb.0[k]).abs() < 2e-3 && (fb.1[k] - qb.1[k]).abs() < 2e-3, "{fb:?} vs {qb:?}");
    }
    let normals =
        |m: &PlantModel| -> Vec<[f32; 3]> { m.primitives.iter().flat_map(|p| p.normals.iter().copied()).collect() };
    assert!(normals(&q).iter().all(|n| ((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-3));
}
