//! `sylva fly` end to end at a tiny size: every output exists and is well formed, and a scene
//! file drives it.

use std::path::PathBuf;

use sylva::fly::{FlyArgs, fly};

fn args(out: PathBuf, scene: Option<PathBuf>) -> FlyArgs {
    FlyArgs {
        scene,
        plants: 600,
        frames: 4,
        width: 160,
        height: 90,
        out,
        effects: "all".into(),
        quality: 1.0,
        no_frames: false,
        hdr: sylva::Switch::On,
        shadow_cache: sylva::Switch::On,
        aa: sylva::Aa::None,
        ground: sylva::Switch::On,
        video: None,
        fps: 30,
    }
}

#[test]
fn fly_writes_frames_report_plot_and_trace() {
    let out = std::env::temp_dir().join(format!("sylva-fly-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    fly(&args(out.clone(), None)).unwrap();
    for f in ["frames/0000.png", "frames/0003.png", "frame_times.csv", "report.json", "frame_times.png", "trace.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("frame_times.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4 + 4, "header, 4 frames, 4 summary rows");
    assert!(csv.lines().any(|l| l.starts_with("p95,")));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["frames_done"], 4);
    assert!(report["summary"]["total_ms"]["median"].as_f64().unwrap() > 0.0);
    assert!(report["frames"][0]["visible_plants"].as_u64().unwrap() > 0);
    // The default scene's meadow: blades drawn every frame, and the ground pass's column.
    assert!(report["frames"][3]["ground_blades"].as_u64().unwrap() > 1000);
    let header = csv.lines().next().unwrap();
    assert!(header.contains("ground_blades") && header.contains("gpu_ground_ms"), "{header}");
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("trace.json")).unwrap()).unwrap();
    assert!(trace.as_array().unwrap().iter().any(|e| e["name"] == "cull+lod"));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn fly_follows_a_scene_file() {
    let out = std::env::temp_dir().join(format!("sylva-fly-scene-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes/meadow.toml");
    fly(&args(out.clone(), Some(scene))).unwrap();
    assert!(out.join("frames/0003.png").is_file());
    std::fs::remove_dir_all(&out).ok();
}
