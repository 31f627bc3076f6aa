//! `fly --video`: the walk encoded while rendering by the system's ffmpeg (installed by
//! .ci/run), checked with ffprobe; a missing ffmpeg or an odd frame size fails before anything
//! is rendered or written.

use std::path::PathBuf;
use std::process::Command;

fn out(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sylva-video-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn fly(dir: &std::path::Path, video: &std::path::Path, size: (&str, &str)) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sylva"));
    c.args([
        "fly",
        "--plants",
        "300",
        "--frames",
        "12",
        "--fps",
        "24",
        "--no-frames",
        "--width",
        size.0,
        "--height",
        size.1,
    ]);
    c.arg("--out").arg(dir).arg("--video").arg(video);
    c
}

#[test]
fn the_walk_becomes_an_h264_video() {
    let dir = out("ok");
    std::fs::create_dir_all(&dir).unwrap();
    let video = dir.join("walk.mp4");
    let o = fly(&dir.join("run"), &video, ("96", "54")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0", "-of", "json"])
        .args(["-show_entries", "stream=nb_read_frames,width,height,codec_name,pix_fmt,duration"])
        .arg(&video)
        .output()
        .expect("ffprobe (apt-get install ffmpeg)");
    let j: serde_json::Value = serde_json::from_slice(&probe.stdout).unwrap();
    let s = &j["streams"][0];
    assert_eq!(s["codec_name"], "h264");
    assert_eq!(s["pix_fmt"], "yuv420p");
    assert_eq!((s["width"].as_u64(), s["height"].as_u64()), (Some(96), Some(54)));
    assert_eq!(s["nb_read_frames"].as_str(), Some("12"));
    let duration: f64 = s["duration"].as_str().unwrap().parse().unwrap();
    assert!((duration - 0.5).abs() < 0.01, "duration {duration}");
    // No temporary file is left beside it; no PNG frames with --no-frames.
    let names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.contains("tmp")), "{names:?}");
    assert!(!dir.join("run/frames/0000.png").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn no_ffmpeg_or_an_odd_size_fails_before_rendering() {
    let dir = out("fail");
    std::fs::create_dir_all(&dir).unwrap();
    let empty = dir.join("empty-path");
    std::fs::create_dir_all(&empty).unwrap();
    let o = fly(&dir.join("run"), &dir.join("walk.mp4"), ("96", "54")).env("PATH", &empty).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("ffmpeg") && err.contains("apt-get install ffmpeg"), "{err}");
    assert!(!dir.join("run").exists(), "the output folder was created");
    let o = fly(&dir.join("run"), &dir.join("walk.mp4"), ("95", "54")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("even"), "{err}");
    assert!(!dir.join("walk.mp4").exists() && !dir.join("run").exists());
    std::fs::remove_dir_all(&dir).ok();
}
