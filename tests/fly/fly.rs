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
        hdr: sylva::cli::Switch::On,
        shadow_cache: sylva::cli::Switch::On,
        occlusion: sylva::cli::Occlusion::Auto,
        aa: sylva::cli::Aa::None,
        ground: sylva::cli::Switch::On,
        video: None,
        fps: 30,
        wind: Default::default(),
        hold: false,
        stream: sylva::cli::StreamChoice::Auto,
        far: sylva::cli::Switch::On,
        date: None,
        year: None,
        atmosphere: None,
        time_lapse: None,
        range: None,
        warmup: sylva::fly::DEFAULT_WARMUP,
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

/// A scene whose GeoPackage inventory and GeoPackage stands stream by cells flies through
/// the same frames as the scene resident (same plants near the walker, same shadows).
#[test]
fn a_streamed_fly_draws_the_resident_frames() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let dir = std::env::temp_dir().join(format!("sylva-fly-stream-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("streamed.toml");
    let text = format!(
        r#"seed = 4
[terrain]
heightmap = {:?}
[camera]
clearance = 0.0
[[inventory]]
file = {:?}
columns = {{ species = "Baumart", height = "Hoehe_m", crown = "Krone_m" }}
[[area]]
file = {:?}
[[species]]
name = "Quercus robur"
builtin = "broadleaf"
[[species]]
name = "Fagus sylvatica"
builtin = "conifer"
[[species]]
name = "Corylus avellana"
builtin = "bush"
"#,
        data.join("landscape/dem_i16_lzw.tif"),
        data.join("vector/trees_25832.gpkg"),
        data.join("vector/stands_25832.gpkg")
    );
    std::fs::write(&scene, text).unwrap();
    // Streamed and resident draw the same frames with occlusion off and on (`auto` turns it
    // on for the streamed one only, so both are named).
    for occlusion in [sylva::cli::Occlusion::Off, sylva::cli::Occlusion::On] {
        let mut frames = Vec::new();
        for (name, stream) in [("resident", sylva::cli::StreamChoice::Off), ("streamed", sylva::cli::StreamChoice::On)]
        {
            let out = dir.join(format!("{name}-{occlusion:?}"));
            let mut a = args(out.clone(), Some(scene.clone()));
            a.stream = stream;
            a.occlusion = occlusion;
            // The near field compared: the resident view ends at the reach as well.
            a.far = sylva::cli::Switch::Off;
            fly(&a).unwrap();
            let report: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
            assert!(report["frames"][0]["visible_plants"].as_u64().unwrap() > 50, "{name}");
            frames.push(
                (0..4)
                    .map(|i| image::open(out.join(format!("frames/{i:04}.png"))).unwrap().to_rgba8())
                    .collect::<Vec<_>>(),
            );
        }
        for (i, (a, b)) in frames[0].iter().zip(&frames[1]).enumerate() {
            let flip = sylva::report::image_metrics::flip_mean(a, b);
            eprintln!("occlusion {occlusion:?}, frame {i}: FLIP {flip:.4} resident against streamed");
            assert!(
                flip <= 0.01,
                "occlusion {occlusion:?}, frame {i}: FLIP {flip} between the resident and the streamed fly"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A fly in a wind: its frames differ from the calm fly's from the first on (crowns and
/// grass), and the same windy fly twice gives the same bytes (without the ground, whose
/// racing compute workgroups append blades in no fixed order).
#[test]
fn a_windy_fly_moves_from_its_first_frame_and_repeats_bit_for_bit() {
    let base = std::env::temp_dir().join(format!("sylva-fly-wind-{}", std::process::id()));
    let run = |name: &str, wind: Option<(f32, f32)>, ground: sylva::cli::Switch| {
        let out = base.join(name);
        let mut a = args(out.clone(), None);
        a.frames = 2;
        a.ground = ground;
        a.wind = sylva::cli::WindArgs { wind, gustiness: None };
        fly(&a).unwrap();
        (0..2).map(|i| std::fs::read(out.join(format!("frames/{i:04}.png"))).unwrap()).collect::<Vec<_>>()
    };
    let windy = run("windy", Some((8.0, 240.0)), sylva::cli::Switch::Off);
    assert_eq!(windy, run("again", Some((8.0, 240.0)), sylva::cli::Switch::Off), "the same wind twice differs");
    let calm = run("calm", None, sylva::cli::Switch::Off);
    assert_ne!(windy[0], calm[0], "frame 0 in a wind is the calm frame");
    let decode = |b: &[u8]| image::load_from_memory(b).unwrap().to_rgba8();
    // With the meadow: the grass moves too.
    let (windy, calm) = (
        run("windy_ground", Some((8.0, 240.0)), sylva::cli::Switch::On),
        run("calm_ground", None, sylva::cli::Switch::On),
    );
    let (w, c) = (decode(&windy[0]), decode(&calm[0]));
    let h = w.height();
    // The frame's lower third is meadow at the walk's start.
    let low_diff = w
        .enumerate_pixels()
        .filter(|(_, y, _)| *y > 2 * h / 3)
        .filter(|(x, y, p)| p.0 != c.get_pixel(*x, *y).0)
        .count();
    assert!(low_diff > 100, "{low_diff} meadow pixels differ");
    std::fs::remove_dir_all(&base).ok();
}

/// A walk's memory stays what its first frames need. Lavapipe compiles a shader anew for each
/// new value of the uniform words that decide its branches and keeps them all: with the
/// frame's data in a uniform buffer, a turning, jittered (TAA) walk in a wind compiled ~15
/// shaders a frame and grew by ~10 MB a frame. The frame's data is a storage buffer now
/// (`sylva_lighting`'s layouts); this holds whatever else a frame might keep.
#[test]
fn a_long_walk_keeps_the_memory_of_a_short_one() {
    let base = std::env::temp_dir().join(format!("sylva-fly-memory-{}", std::process::id()));
    // In a process of its own: the other tests of this binary share this one's memory. A
    // small walk: the view-projection changes every frame (the walk and TAA's jitter), which
    // is what the compiles followed; the trees' shaders read the frame's data as every
    // pass's do.
    let peak = |frames: usize| {
        let out = base.join(frames.to_string());
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_sylva"))
            .args(["fly", "--plants", "300", "--ground", "off", "--aa", "taa", "--wind", "6,240"])
            .args(["--width", "160", "--height", "90", "--no-frames", "--frames"])
            .arg(frames.to_string())
            .arg("--out")
            .arg(&out)
            .status()
            .unwrap();
        assert!(status.success(), "fly --frames {frames}: {status}");
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
        report["peak_rss_mb"].as_f64().unwrap()
    };
    // The first frames still grow (buffers sized to what they first hold): 308 MB after 4,
    // 318 after 8, 322 after 24 and 40.
    let (short, long) = (peak(8), peak(24));
    assert!(short > 50.0, "a peak of {short} MB is no measurement");
    // 16 frames more: at most 1 MB a frame (the leak was 10).
    assert!(long - short < 16.0, "8 frames peak at {short:.0} MB, 24 at {long:.0} MB");
    std::fs::remove_dir_all(&base).ok();
}
