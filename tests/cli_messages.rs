//! Error messages say where and what, once, and briefly (issue 12 item 8).

use std::process::Command;

fn sylva(args: &[&str], env: &[(&str, &str)]) -> (i32, String) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sylva"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    let out = c.output().expect("running sylva");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn scene(name: &str, text: &str) -> String {
    let p = std::env::temp_dir().join(format!("sylva-msg-{}-{name}.toml", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn toml_errors_have_line_and_column_and_long_values_are_cut() {
    let bad = scene("syntax", "plants = 5\n[terrain\nsize = 3\n");
    let (code, err) = sylva(&["fly", "--scene", &bad, "--out", "/tmp/sylva-never-msg"], &[]);
    assert_eq!(code, 2);
    assert!(err.contains(&format!("{bad}:2:9:")), "{err}");
    let long = scene("long", &format!("plants = 5\n[terrain]\nsize = \"{}\"\n", "x".repeat(1 << 20)));
    let (code, err) = sylva(&["fly", "--scene", &long, "--out", "/tmp/sylva-never-msg"], &[]);
    assert_eq!(code, 2);
    assert!(err.contains(":3:8:") && err.contains("terrain.size"), "{}", &err[..err.len().min(300)]);
    assert!(err.len() < 1000, "a {}-byte message", err.len());
    assert!(!std::path::Path::new("/tmp/sylva-never-msg").exists());
}

#[test]
fn messages_name_the_mistake_once() {
    let (_, err) = sylva(&["check-model", "/nonexistent-model.glb"], &[]);
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
    let (_, err) = sylva(&["lsystem", "--axiom", "F]]]"], &[]);
    assert!(err.contains("axiom `F]]]`"), "{err}");
    let (code, err) = sylva(&["render", "--effects", "all,none", "--out", "/tmp/sylva-never.png"], &[]);
    assert_eq!(code, 2);
    assert!(err.contains("`all` stands alone"), "{err}");
    let (code, err) =
        sylva(&["render", "--plants", "1", "--out", "/tmp/sylva-never.png"], &[("WGPU_BACKEND", "bogus")]);
    assert_eq!(code, 2);
    assert!(err.contains("WGPU_BACKEND=bogus") && err.contains("vulkan, gl"), "{err}");
    let (code, err) =
        sylva(&["render", "--plants", "1", "--out", "/tmp/sylva-never.png"], &[("WGPU_ADAPTER_NAME", "no-such-gpu")]);
    assert_eq!(code, 2);
    assert!(err.contains("WGPU_ADAPTER_NAME=no-such-gpu") && err.contains("adapters here:"), "{err}");
    assert!(!std::path::Path::new("/tmp/sylva-never.png").exists());
}
