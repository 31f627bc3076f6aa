//! Output files are written through devices, FIFOs, symlinks and stdout, replaced atomically
//! only where they are regular files, and a failed write leaves the old content and no
//! temporary file.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

use sylva::output::{write_bytes, write_png};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sylva-out-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn leftovers(d: &Path) -> Vec<String> {
    std::fs::read_dir(d)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

#[test]
fn devices_stay_devices_and_full_disks_are_reported() {
    let img = image::RgbaImage::from_pixel(4, 4, image::Rgba([1, 2, 3, 255]));
    write_png(&img, Path::new("/dev/null")).unwrap();
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device(), "/dev/null was replaced");
    if Path::new("/dev/full").exists() {
        let e = write_bytes(&[0u8; 64 << 10], Path::new("/dev/full")).unwrap_err();
        let msg = format!("{e:#}");
        assert!(msg.contains("/dev/full") && msg.contains("No space"), "{msg}");
        assert!(std::fs::metadata("/dev/full").unwrap().file_type().is_char_device());
    }
}

#[test]
fn symlinks_are_followed_and_regular_files_replaced_without_leftovers() {
    let d = dir("links");
    let target = d.join("real.json");
    std::fs::write(&target, b"old").unwrap();
    let link = d.join("link.json");
    std::os::unix::fs::symlink("real.json", &link).unwrap();
    write_bytes(b"new", &link).unwrap();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the symlink was replaced");
    assert_eq!(std::fs::read(&target).unwrap(), b"new");
    write_bytes(b"newer", &target).unwrap();
    assert_eq!(std::fs::read(&target).unwrap(), b"newer");
    // A new file in a new folder.
    write_bytes(b"x", &d.join("sub/deeper/file.csv")).unwrap();
    assert!(d.join("sub/deeper/file.csv").is_file());
    assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn directories_are_refused_and_leave_nothing_behind() {
    let d = dir("dirs");
    let sub = d.join("out");
    std::fs::create_dir_all(&sub).unwrap();
    let e = write_bytes(b"x", &sub).unwrap_err();
    assert!(format!("{e:#}").contains("is a directory"), "{e:#}");
    let e = write_bytes(b"x", &d.join("trailing/")).err();
    assert!(e.is_none() || leftovers(&d).is_empty());
    assert!(leftovers(&d).is_empty() && leftovers(&sub).is_empty());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_dash_writes_to_stdout() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sylva"))
        .args(["cull", "--plants", "30", "--eye", "0,2,50", "--target", "0,1,0", "--json", "-"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert!(v.is_object() || v.is_array());
    assert!(!Path::new("-").exists());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sylva"))
        .args(["cull", "--plants", "30", "--eye", "0,2,50", "--target", "0,1,0", "--json", "/dev/stdout"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let _: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON through /dev/stdout");
}
