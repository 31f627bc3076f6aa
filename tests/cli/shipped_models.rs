//! The shipped `data/plants/*.glb` files, and the copies embedded in the binary, are
//! exactly what the built-in recipes generate.

use std::path::Path;

use sylva_plants::gltf_io::to_glb;
use sylva_plants::species::builtin;

#[test]
fn shipped_models_match_their_recipes() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/plants");
    for r in builtin() {
        let (model, _) = r.build().unwrap();
        let want = to_glb(&model).unwrap();
        let path = dir.join(format!("{}.glb", r.name));
        let have = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(have == want, "{} is stale: run `cargo run --release -- species export`", path.display());
        let (embedded, from) = sylva_scene::model_bytes(r.name).unwrap();
        assert!(*embedded == *want, "{from}: the embedded copy differs from the recipe");
    }
}
