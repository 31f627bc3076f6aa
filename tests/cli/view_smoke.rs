//! `sylva view` opens a real window, renders a few frames and closes, under Xvfb. The test
//! needs `xvfb-run`: under CI (`CI` set) its absence fails the test, since CI installs it;
//! elsewhere the test says why it skips.

use std::process::Command;

#[test]
fn viewer_renders_frames_under_xvfb() {
    if Command::new("xvfb-run").arg("--help").output().is_err() {
        let msg = "xvfb-run not installed (apt-get install xvfb xauth)";
        assert!(
            std::env::var_os("CI").is_none_or(|v| v.is_empty() || v == "false"),
            "{msg}: CI must run the window test"
        );
        eprintln!("{msg}: skipping the window smoke test");
        return;
    }
    let out = Command::new("xvfb-run")
        .args([
            "-a",
            "-s",
            "-screen 0 1024x640x24",
            env!("CARGO_BIN_EXE_sylva"),
            "view",
            "--frames",
            "4",
            "--scene",
            concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/meadow.toml"),
        ])
        .output()
        .expect("running xvfb-run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "sylva view failed: {stderr}");
    assert!(stderr.contains("4 frames shown"), "unexpected output: {stderr}");
}
