//! Camera and sun values on the command line: negative coordinates are accepted in both
//! spellings, and values that would render nonsense (a zero or non-finite field of view, a
//! sun at 1000° elevation, an exposure the 8-bit path ignores) are refused with one line
//! naming the option and exit code 2, before anything is written.

use std::process::Command;

fn sylva(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sylva")).args(args).output().expect("running sylva");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn tmp(name: &str) -> String {
    std::env::temp_dir().join(format!("sylva-cli-{}-{name}", std::process::id())).display().to_string()
}

#[test]
fn negative_coordinates_are_accepted_in_both_spellings() {
    let json = tmp("cull.json");
    for eye in [vec!["--eye", "-10,1.7,5"], vec!["--eye=-10,1.7,5"]] {
        let mut args = vec!["cull", "--plants", "50"];
        args.extend(eye);
        args.extend(["--target", "-20,1,-30", "--json", &json]);
        let (code, err) = sylva(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
    }
    let _ = std::fs::remove_file(&json);
    let png = tmp("neg.png");
    let (code, err) = sylva(&[
        "render",
        "--plants",
        "20",
        "--width",
        "32",
        "--height",
        "18",
        "--eye",
        "-10,2,5",
        "--target",
        "-12,1,-20",
        "--sun",
        "-30,20",
        "--out",
        &png,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(std::path::Path::new(&png).is_file());
    let _ = std::fs::remove_file(&png);
}

#[test]
fn nonsense_camera_and_sun_values_are_refused() {
    let png = tmp("bad.png");
    for (args, needle) in [
        (vec!["--fov", "0"], "--fov"),
        (vec!["--fov", "NaN"], "--fov"),
        (vec!["--fov", "1e-30"], "--fov"),
        (vec!["--fov", "360"], "--fov"),
        (vec!["--fov=-5"], "--fov"),
        (vec!["--sun", "0,1000"], "--sun"),
        (vec!["--hdr", "off", "--exposure", "5"], "--exposure"),
        (vec!["--eye", "1,2,3", "--target", "1,2,3"], "--target"),
    ] {
        let mut all = vec!["render", "--plants", "10", "--width", "32", "--height", "18", "--out", &png];
        all.extend(args.iter().copied());
        let (code, err) = sylva(&all);
        assert_eq!(code, 2, "{args:?} was accepted: {err}");
        assert!(err.contains(needle) && err.lines().count() == 1, "{args:?}: {err}");
        assert!(!std::path::Path::new(&png).exists(), "{args:?} wrote the output");
    }
}

/// Models and scenes must be regular files: a device is refused at once (not read until
/// memory runs out), and so is a FIFO (not waited on forever for a writer).
#[test]
fn device_and_fifo_inputs_are_refused_at_once() {
    let fifo = tmp("fifo.glb");
    let made = Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success());
    let mut cases = vec![
        vec!["check-model", "/dev/zero"],
        vec!["check-model", "/dev/urandom"],
        vec!["fly", "--scene", "/dev/zero", "--frames", "1", "--out", "/tmp/sylva-never"],
    ];
    if made {
        cases.push(vec!["check-model", fifo.as_str()]);
    }
    for args in cases {
        let mut child =
            Command::new(env!("CARGO_BIN_EXE_sylva")).args(&args).stderr(std::process::Stdio::piped()).spawn().unwrap();
        let start = std::time::Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if start.elapsed().as_secs() > 20 {
                let _ = child.kill();
                panic!("{args:?} hung");
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert_eq!(status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("not a regular file"), "{args:?}: {err}");
    }
    let _ = std::fs::remove_file(&fifo);
    assert!(!std::path::Path::new("/tmp/sylva-never").exists());
}

/// Plant counts beyond the shared limit are refused by every command before anything is
/// allocated (never an abort such as "memory allocation of 160000000000 bytes failed").
#[test]
fn huge_plant_counts_are_refused_everywhere() {
    let json = tmp("never.json");
    for args in [
        vec!["fly", "--plants", "4000000000", "--frames", "1", "--out", "/tmp/sylva-never-fly"],
        vec!["scene", "dump", "--plants", "4000000000", "--json", &json],
        vec!["cull", "--plants", "4000000000", "--eye", "0,2,5", "--target", "0,1,0", "--json", &json],
        vec!["bench", "cull", "--plants", "4000000000", "--frames", "1", "--json", &json],
        vec!["render", "--plants", "4000000000", "--out", &json],
    ] {
        let (code, err) = sylva(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains("--plants 4000000000: at most 50000000 plants"), "{args:?}: {err}");
    }
    let (code, err) = sylva(&["bench", "cull", "--plants", "100", "--frames", "0", "--json", &json]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--frames 0"), "{err}");
    assert!(!std::path::Path::new(&json).exists() && !std::path::Path::new("/tmp/sylva-never-fly").exists());
}

/// `sylva sun`'s `sun_rgb` is the beam through the atmosphere: red over blue at a 5° sun
/// (06:05 on 21 June at Konstanz) at least 1.3× that at 60° (12:00).
#[test]
fn the_sun_reddens_toward_the_horizon() {
    let ratio = |time: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_sylva"))
            .args(["sun", "--date", &format!("2026-06-21T{time}"), "--json", "-"])
            .output()
            .expect("running sylva");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let rgb: Vec<f64> = v["sun_rgb"].as_array().unwrap().iter().map(|c| c.as_f64().unwrap()).collect();
        (v["elevation_deg"].as_f64().unwrap(), rgb[0] / rgb[2])
    };
    let (low_el, low) = ratio("06:05");
    let (high_el, high) = ratio("12:00");
    assert!((4.5..5.5).contains(&low_el) && (59.5..61.5).contains(&high_el), "{low_el}°, {high_el}°");
    assert!(low >= 1.3 * high, "red/blue {low} at {low_el}°, {high} at {high_el}°");
}
