//! Mutation test of the glTF loader: truncations, bit flips and huge length fields over
//! valid samples and our own models. Thousands of variants; none may panic.

use std::panic::catch_unwind;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sylva_plants::gltf_io::{LoadLimits, load_gltf_slice, to_glb};

fn bases() -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let (poppy, _) = sylva_plants::species::recipe("poppy").unwrap().build().unwrap();
    out.push(("poppy.glb".to_string(), to_glb(&poppy).unwrap()));
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/testdata/gltf-validator");
    for f in ["glb/valid.glb", "buffer/valid.glb", "image/valid.glb", "glb/two_images.glb", "mesh/valid.gltf"] {
        if let Ok(b) = std::fs::read(dir.join(f)) {
            out.push((f.to_string(), b));
        }
    }
    out
}

fn replace_numbers(bytes: &[u8], key: &str, value: &str) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes).into_owned();
    let pat = format!("\"{key}\":");
    let mut out = String::new();
    let mut rest = text.as_str();
    while let Some(i) = rest.find(&pat) {
        out.push_str(&rest[..i + pat.len()]);
        rest = &rest[i + pat.len()..];
        let digits = rest.find(|c: char| !(c.is_ascii_digit() || c == ' ')).unwrap_or(rest.len());
        out.push_str(value);
        rest = &rest[digits..];
    }
    out.push_str(rest);
    out.into_bytes()
}

#[test]
fn mutated_models_never_panic() {
    let limits = LoadLimits { max_file_bytes: 8 << 20, ..Default::default() };
    let mut rng = Pcg64Mcg::seed_from_u64(2024);
    let mut variants = 0usize;
    let mut loaded = 0usize;
    for (name, base) in bases() {
        let mut muts: Vec<Vec<u8>> = Vec::new();
        // Truncations, dense near the header.
        for k in 0..120 {
            let at = if k < 40 { k } else { base.len() * (k - 40) / 80 };
            muts.push(base[..at.min(base.len())].to_vec());
        }
        // Single and burst bit flips.
        // Enough flips that our own model alone (CI without the shared samples) gives thousands.
        for k in 0..3200 {
            let mut m = base.clone();
            for _ in 0..(1 + k % 4) {
                let i = rng.random_range(0..m.len());
                m[i] ^= 1 << rng.random_range(0..8);
            }
            muts.push(m);
        }
        // Length fields of the GLB header and chunks set to huge or wrong values.
        if base.starts_with(b"glTF") && base.len() > 20 {
            let json_len = u32::from_le_bytes([base[12], base[13], base[14], base[15]]) as usize;
            for off in [8usize, 12, 20 + json_len] {
                for v in [0u32, 1, 7, u32::MAX, i32::MAX as u32, base.len() as u32 + 1] {
                    let mut m = base.clone();
                    if off + 4 <= m.len() {
                        m[off..off + 4].copy_from_slice(&v.to_le_bytes());
                        muts.push(m);
                    }
                }
            }
        }
        // JSON length and count fields set to huge values.
        for key in ["byteLength", "count", "byteOffset", "byteStride", "bufferView", "buffer", "source", "index"] {
            for v in ["4294967295", "18446744073709551615", "99999999999999999999999", "0"] {
                muts.push(replace_numbers(&base, key, v));
            }
        }
        for m in &muts {
            variants += 1;
            let r = catch_unwind(|| load_gltf_slice(m, &name, &limits));
            match r {
                Ok(Ok(_)) => loaded += 1,
                Ok(Err(e)) => assert!(!e.to_string().is_empty()),
                Err(_) => panic!("loader panicked on a mutation of {name} ({} bytes)", m.len()),
            }
        }
    }
    eprintln!("{variants} variants, {loaded} still loaded");
    assert!(variants > 3000, "only {variants} variants");
}
