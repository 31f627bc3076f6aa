//! The shipped `data/plants/*.glb` files are exactly what the built-in recipes generate.

use sylva_plants::gltf_io::to_glb;
use sylva_plants::species::builtin;

#[test]
fn shipped_models_match_their_recipes() {
    let dir = sylva_scene::plants_dir();
    for r in builtin() {
        let (model, _) = r.build().unwrap();
        let want = to_glb(&model).unwrap();
        let path = dir.join(format!("{}.glb", r.name));
        let have = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(have == want, "{} is stale: run `cargo run --release -- species export`", path.display());
    }
}
