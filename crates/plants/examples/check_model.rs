//! Loads each model given on the command line and prints its summary or error.
fn main() {
    for a in std::env::args().skip(1) {
        match sylva_plants::gltf_io::load_gltf(std::path::Path::new(&a), &Default::default()) {
            Ok(m) => println!("OK {a}: {:?}", m.triangle_counts()),
            Err(e) => println!("ERR {e}"),
        }
    }
}
