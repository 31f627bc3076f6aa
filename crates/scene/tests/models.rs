//! Scene files over third-party models: materials mapped to parts (then drawn as leaves and
//! petals, with LOD leaf points), translucency per part, and the model's anchor.

use std::path::Path;

use sylva_scene::parse_scene;

fn scene(species: &str) -> anyhow::Result<sylva_scene::LoadedScene> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/models");
    parse_scene(&format!("plants = 5\n[terrain]\nsize = 40.0\n{species}"), "models.toml", &dir)
}

#[test]
fn mapped_materials_become_leaves_and_petals_with_their_translucency() {
    let plain = scene("[[species]]\nmodel = \"flower.glb\"\n").unwrap();
    assert_eq!(plain.scene.species[0].model.triangle_counts().leaf, 0);
    assert!(plain.scene.lod_sets[0].organ_points.is_empty());
    let s = scene(
        "[[species]]\nmodel = \"flower.glb\"\nanchor = \"base\"\n[species.parts]\nBlatt = \"leaf\"\nblue = \"petal\"\n[species.part_translucency]\nleaf = 0.35\npetal = 0.1\n",
    )
    .unwrap();
    let m = &s.scene.species[0].model;
    let c = m.triangle_counts();
    assert_eq!((c.leaf, c.petal), (6, 10));
    assert!(!s.scene.lod_sets[0].organ_points.is_empty(), "mapped leaves give LOD leaf points");
    let t = |name: &str| m.materials.iter().find(|x| x.name == name).unwrap().transmission;
    assert_eq!((t("Blatt"), t("blue"), t("stem")), (Some(0.35), Some(0.1), None));
    // anchor = "base": the bounding box's lowest face is centred on the origin.
    let ps = m.primitives.iter().flat_map(|p| p.positions.iter());
    let (lo, hi) = ps.fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), p| {
        (std::array::from_fn(|k| lo[k].min(p[k])), std::array::from_fn(|k| hi[k].max(p[k])))
    });
    assert!(lo[1].abs() < 1e-5 && (lo[0] + hi[0]).abs() < 1e-4 && (lo[2] + hi[2]).abs() < 1e-4, "{lo:?} {hi:?}");
}

#[test]
fn part_mappings_are_checked() {
    let err = |species: &str| format!("{:#}", scene(species).err().expect("accepted"));
    let e = err("[[species]]\nmodel = \"flower.glb\"\n[species.parts]\nleef = \"leaf\"\n");
    assert!(e.contains("leef") && e.contains("Blatt") && e.contains("species[0].parts"), "{e}");
    let e = err("[[species]]\nmodel = \"flower.glb\"\n[species.parts]\nBlatt = \"branch\"\n");
    assert!(e.contains("branch") && e.contains("stem, leaf or petal"), "{e}");
    let e = err("[[species]]\nbuiltin = \"bush\"\n[species.parts]\nleaf = \"leaf\"\n");
    assert!(e.contains("model files"), "{e}");
    let e = err("[[species]]\nmodel = \"flower.glb\"\nanchor = \"top\"\n");
    assert!(e.contains("anchor"), "{e}");
    let e = err("[[species]]\nmodel = \"flower.glb\"\n[species.part_translucency]\nleaf = 2.0\n");
    assert!(e.contains("part_translucency.leaf"), "{e}");
    let e = err("[[species]]\nmodel = \"flower_draco.glb\"\n");
    assert!(e.contains("KHR_draco_mesh_compression"), "{e}");
}
