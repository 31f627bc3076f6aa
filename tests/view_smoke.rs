//! `sylva view` opens a real window, renders a few frames and closes, under Xvfb. The test
//! needs `xvfb-run` (CI installs it); without it the test says so and checks nothing else.

use std::process::Command;

#[test]
fn viewer_renders_frames_under_xvfb() {
    if Command::new("xvfb-run").arg("--help").output().is_err() {
        eprintln!("xvfb-run not installed: skipping the window smoke test (apt-get install xvfb xauth)");
        return;
    }
    let out = Command::new("xvfb-run")
        .args([
            "-a",
            "-s",
            "-screen 0 1024x640x24",
            env!("CARGO_BIN_EXE_sylva"),
            "view",
            "--plants",
            "300",
            "--frames",
            "4",
        ])
        .output()
        .expect("running xvfb-run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "sylva view failed: {stderr}");
    assert!(stderr.contains("4 frames shown"), "unexpected output: {stderr}");
}
