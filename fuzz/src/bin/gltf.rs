//! AFL target: the safe glTF loader must return Ok or Err for any bytes, never panic,
//! hang or allocate without bound.

use sylva_plants::gltf_io::{LoadLimits, load_gltf_slice};

fn main() {
    let limits = LoadLimits {
        max_file_bytes: 1 << 20,
        max_image_side: 512,
        max_image_bytes: 4 << 20,
        max_triangles: 100_000,
        max_node_depth: 32,
        max_node_visits: 10_000,
    };
    afl::fuzz!(|data: &[u8]| {
        let _ = load_gltf_slice(data, "fuzz", &limits);
    });
}
