//! Error messages say where and what, once, and briefly; `scene info` reports what was read.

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
    // The wind's flags: a speed without a direction, a storm past the range, gusts past 1.
    for (args, want) in [
        (&["--wind", "6"][..], "SPEED,DIRECTION"),
        (&["--wind", "40,240"][..], "must lie in 0..32"),
        (&["--wind", "6,240", "--gustiness", "3"][..], "--gustiness 3"),
        (&["--wind", "6,240", "--time", "-1"][..], "--time -1"),
    ] {
        let mut a = vec!["render", "--plants", "1", "--out", "/tmp/sylva-never.png"];
        a.extend_from_slice(args);
        let (code, err) = sylva(&a, &[]);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    assert!(!std::path::Path::new("/tmp/sylva-never.png").exists());
}

/// `scene info` prints each inventory column's counts; a required gap names line and column.
#[test]
fn scene_info_counts_inventory_gaps_per_column() {
    let dir = std::env::temp_dir().join(format!("sylva-gaps-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dem = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/landscape/dem_i16_lzw.tif");
    std::fs::write(
        dir.join("t.csv"),
        "x;y;species;height;z\n512120.11;5400082.76;oak;12;NA\n512180.18;5400083.06;oak;-9999;\n512008.45;5400125.29;oak;9;-999\n",
    )
    .unwrap();
    let text = |extra: &str| {
        format!(
            "[terrain]\nheightmap = {:?}\n[[inventory]]\nfile = \"t.csv\"\ndelimiter = \";\"\nnodata = [-999, -9999]\n{extra}\n[[species]]\nname = \"oak\"\nbuiltin = \"broadleaf\"\n",
            dem.display().to_string()
        )
    };
    std::fs::write(dir.join("skip.toml"), text("missing = \"skip\"")).unwrap();
    std::fs::write(dir.join("error.toml"), text("")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sylva"))
        .args(["scene", "info", "--scene", &dir.join("skip.toml").display().to_string()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("column height: 2 given, 1 nodata, 1 rows skipped"), "{stdout}");
    assert!(stdout.contains("column z: 0 given, 1 empty, 2 nodata, 2 defaulted"), "{stdout}");
    assert!(stdout.contains("column crown: no such column, 2 defaulted"), "{stdout}");
    let (code, err) = sylva(&["scene", "info", "--scene", &dir.join("error.toml").display().to_string()], &[]);
    assert_eq!(code, 2);
    assert!(err.contains("t.csv: line 3: column `height` is nodata"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Standard output that fails: a closed pipe ends the command quietly (exit 141, as if by
/// SIGPIPE), a full device is one line naming standard output (exit 2); never a panic.
#[test]
fn a_closed_or_full_stdout_is_no_panic() {
    use std::io::Read;
    for args in
        [&["scene", "info"][..], &["lsystem", "--axiom", "F", "--rule", "F=F[+F]F", "--iterations", "3", "--stats"][..]]
    {
        let mut child = Command::new(env!("CARGO_BIN_EXE_sylva"))
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Read one byte and close the pipe, as `| head -c1` does.
        let mut out = child.stdout.take().unwrap();
        let mut one = [0u8; 1];
        out.read_exact(&mut one).unwrap();
        drop(out);
        let mut err = String::new();
        child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
        let code = child.wait().unwrap().code();
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(code == Some(141) || code == Some(0), "{args:?}: exit {code:?}, {err}");
    }
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sylva")).args(["scene", "info"]).stdout(full).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("standard output") && !err.contains("panicked") && err.lines().count() == 1, "{err}");
}

/// Names from files reach the terminal with their control characters escaped.
#[test]
fn control_characters_in_names_are_escaped() {
    let bad =
        scene("escape", "plants = 5\n[terrain]\nsize = 100.0\n[[species]]\nbuiltin = \"bush\\u001b[31m\\u0007\"\n");
    let (code, err) = sylva(&["scene", "info", "--scene", &bad], &[]);
    assert_eq!(code, 2);
    assert!(!err.contains('\u{1b}') && !err.contains('\u{7}'), "{err:?}");
    assert!(err.contains("\\u{1b}[31m\\u{7}"), "{err}");
}

/// `fly --out` naming a regular file says so before anything is rendered.
#[test]
fn fly_out_naming_a_file_says_so() {
    let file = scene("out-file", "not a folder");
    let (code, err) = sylva(&["fly", "--plants", "10", "--frames", "1", "--out", &file], &[]);
    assert_eq!(code, 2);
    assert!(err.contains("is a file, not a folder"), "{err}");
}

/// `scene info` lists the ground's cover types with their areas (the park: lawn, its meadow
/// stand, its thicket's forest floor), and an unknown cover is one line naming the file and
/// the name (exit 2).
#[test]
fn scene_info_lists_covers_and_bad_covers_are_named() {
    let park = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/park/park.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_sylva")).args(["scene", "info", "--scene"]).arg(&park).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let line = stdout.lines().find(|l| l.starts_with("ground cover: ")).unwrap_or_else(|| panic!("{stdout}"));
    for cover in ["lawn", "meadow", "forest_floor"] {
        assert!(line.contains(&format!("{cover} ")), "{line}");
    }
    assert!(stdout.lines().any(|l| l == "wind: calm"), "{stdout}");
    // The meadow's [wind].
    let meadow = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/meadow.toml");
    let out =
        Command::new(env!("CARGO_BIN_EXE_sylva")).args(["scene", "info", "--scene"]).arg(&meadow).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.lines().any(|l| l == "wind: 4 m/s from 240°, gustiness 0.5"), "{stdout}");
    let dir = std::env::temp_dir().join(format!("sylva-cover-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("moss.toml");
    std::fs::write(&bad, "plants = 1\n[terrain]\nsize = 50.0\nrelief = 1.0\n[[species]]\nbuiltin = \"bush\"\n[ground]\ncover = \"moss\"\n").unwrap();
    let (code, err) = sylva(&["scene", "info", "--scene", &bad.display().to_string()], &[]);
    assert_eq!(code, 2);
    assert!(err.contains("moss.toml") && err.contains("ground.cover") && err.contains("\"moss\""), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A scene that streams (past its `[stream] budget`) cannot go into one GLB: the message says
/// to tile it or raise the budget, and nothing is written.
#[test]
fn a_streamed_scene_exported_to_one_glb_says_to_tile_it() {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let text = format!(
        "seed = 4\n[terrain]\nheightmap = {:?}\n[stream]\nbudget = 10\n[[area]]\nfile = {:?}\n[[species]]\nname = \"Quercus robur\"\nbuiltin = \"broadleaf\"\n[[species]]\nname = \"Corylus avellana\"\nbuiltin = \"bush\"\n",
        data.join("landscape/dem_i16_lzw.tif").display().to_string(),
        data.join("vector/stands_25832.gpkg").display().to_string()
    );
    let file = scene("streamed-export", &text);
    let out = std::env::temp_dir().join(format!("sylva-msg-{}-never.glb", std::process::id()));
    let (code, err) = sylva(&["scene", "export", "--scene", &file, "--out", &out.display().to_string()], &[]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("--tiles") && err.contains("[stream] budget"), "{err}");
    assert!(!out.exists());
}

/// `scene pack` on a scene that streams nothing, or whose far field is off, says so in one
/// line and writes nothing; a bad `[stream] far` names the field.
#[test]
fn scene_pack_without_a_far_field_says_why() {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let base = |stream: &str| {
        format!(
            "seed = 4\n[terrain]\nheightmap = {:?}\n{stream}[[area]]\nfile = {:?}\n[[species]]\nname = \"Quercus robur\"\nbuiltin = \"broadleaf\"\n[[species]]\nname = \"Corylus avellana\"\nbuiltin = \"bush\"\n",
            data.join("landscape/dem_i16_lzw.tif").display().to_string(),
            data.join("vector/stands_25832.gpkg").display().to_string()
        )
    };
    let resident = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/meadow.toml");
    let (code, err) = sylva(&["scene", "pack", "--scene", &resident.display().to_string()], &[]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("streams nothing"), "{err}");
    let off = scene("pack-off", &base("[stream]\nfar = 0.0\n"));
    let (code, err) = sylva(&["scene", "pack", "--stream", "on", "--scene", &off], &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("far = 0"), "{err}");
    assert!(!std::path::Path::new(&off.replace(".toml", ".sylva-far")).exists());
    let bad = scene("pack-bad", &base("[stream]\nreach = 600.0\nfar = 100.0\n"));
    let (code, err) = sylva(&["scene", "pack", "--stream", "on", "--scene", &bad], &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("stream.far") && err.contains("100 m"), "{err}");
}

#[test]
fn a_bad_date_names_the_flag_on_figures_and_shade() {
    let out = std::env::temp_dir().join(format!("sylva-msg-fig-{}", std::process::id()));
    let (code, err) = sylva(&["figures", "--out", out.to_str().unwrap(), "--date", "2026-13-01"], &[]);
    assert_eq!(code, 2);
    assert!(err.contains("--date 2026-13-01") && err.lines().count() == 1, "{err}");
    assert!(!out.exists(), "nothing written");
    let (code, err) = sylva(&["shade", "--date", "2026-06-21", "--step", "5x", "--out", "/tmp/sylva-never.tif"], &[]);
    assert_eq!(code, 2);
    assert!(err.contains("--step 5x"), "{err}");
}
