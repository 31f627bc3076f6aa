//! The binary finds its shipped models wherever it runs: embedded by default (an empty
//! working directory far from the checkout renders the built-in scene), or in the data
//! directory `SYLVA_DATA` names, which must then hold them.

use std::process::Command;

fn empty_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sylva-data-anywhere-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn renders_from_an_empty_directory_with_the_embedded_models() {
    let dir = empty_dir("embedded");
    let out = Command::new(env!("CARGO_BIN_EXE_sylva"))
        .args(["render", "--plants", "40", "--width", "64", "--height", "36", "--aa", "none", "--out", "f.png"])
        .env_remove("SYLVA_DATA")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = image::open(dir.join("f.png")).unwrap();
    assert_eq!((img.width(), img.height()), (64, 36));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_data_directory_without_the_models_is_named_in_one_line() {
    let dir = empty_dir("missing");
    let out = Command::new(env!("CARGO_BIN_EXE_sylva"))
        .args(["render", "--plants", "40", "--width", "64", "--height", "36", "--out", "f.png"])
        .env("SYLVA_DATA", &dir)
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("plants/") && err.contains(".glb") && err.contains("SYLVA_DATA"), "{err}");
    assert!(!dir.join("f.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_data_directory_with_the_models_renders_the_same_frame() {
    let dir = empty_dir("exported");
    let sylva = |env: Option<&std::path::Path>, args: &[&str]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_sylva"));
        c.args(args).current_dir(&dir).env_remove("SYLVA_DATA");
        if let Some(d) = env {
            c.env("SYLVA_DATA", d);
        }
        let out = c.output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    };
    let data = dir.join("data");
    sylva(None, &["species", "export", "--out", data.join("plants").to_str().unwrap()]);
    std::fs::copy(concat!(env!("CARGO_MANIFEST_DIR"), "/data/plants/optics.toml"), data.join("plants/optics.toml"))
        .unwrap();
    let frame = ["render", "--plants", "40", "--width", "64", "--height", "36", "--aa", "none", "--out"];
    sylva(None, &[&frame[..], &["embedded.png"]].concat());
    sylva(Some(&data), &[&frame[..], &["from_dir.png"]].concat());
    let (a, b) = (image::open(dir.join("embedded.png")).unwrap(), image::open(dir.join("from_dir.png")).unwrap());
    assert!(a.to_rgba8() == b.to_rgba8(), "the exported models render differently from the embedded ones");
    std::fs::remove_dir_all(&dir).unwrap();
}
