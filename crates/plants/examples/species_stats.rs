//! Prints the derivation and mesh counts of every built-in species.
fn main() {
    for r in sylva_plants::species::builtin() {
        let (m, s) = r.build().expect("builtin species build");
        println!("{:12} {} parts={:?}", r.name, serde_json::to_string(&s).unwrap(), m.triangle_counts());
    }
}
