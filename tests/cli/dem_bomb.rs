//! A DEM bomb: a GeoTIFF of about a megabyte (deflate) whose one strip inflates to a 16384²
//! f32 raster (1 GiB). `sylva scene info` loads it with a peak of at most 1.2× the decoded
//! raster (plus what the process holds without any DEM): the strip is decoded straight into
//! the heights, with no second copy (a strip as large as the raster is the worst case; one
//! strip every 64 rows peaks lower). The peak is the child process's own high-water mark.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// Writes a 1-band f32 deflate GeoTIFF of `side`² samples in one strip.
fn write_bomb(path: &Path, side: u32) {
    use tiff::encoder::{Compression, DeflateLevel, TiffEncoder, colortype::Gray32Float};
    use tiff::tags::Tag;
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut enc = TiffEncoder::new(file).unwrap().with_compression(Compression::Deflate(DeflateLevel::Fast));
    let mut img = enc.new_image::<Gray32Float>(side, side).unwrap();
    img.rows_per_strip(side).unwrap();
    img.encoder().write_tag(Tag::ModelPixelScaleTag, &[1.0f64, 1.0, 0.0][..]).unwrap();
    img.encoder().write_tag(Tag::ModelTiepointTag, &[0.0f64, 0.0, 0.0, 500_000.0, 5_400_000.0, 0.0][..]).unwrap();
    let keys: [u16; 16] = [1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, 25832];
    img.encoder().write_tag(Tag::GeoKeyDirectoryTag, &keys[..]).unwrap();
    let n = side as usize;
    let data: Vec<f32> = (0..n * n).map(|k| 300.0 + ((k % n / 512 + k / n / 512) % 2) as f32).collect();
    img.write_data(&data).unwrap();
}

/// Runs `sylva scene info --scene SCENE` and returns its peak resident memory, bytes.
fn peak_of_scene_info(scene: &Path) -> u64 {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sylva"))
        .args(["scene", "info", "--scene"])
        .arg(scene)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0u64;
    loop {
        // VmHWM is the high-water mark: the last reading before the exit is the peak.
        if let Ok(s) = std::fs::read_to_string(&status)
            && let Some(kb) = s.lines().find_map(|l| l.strip_prefix("VmHWM:"))
        {
            peak = peak.max(kb.trim().trim_end_matches("kB").trim().parse::<u64>().unwrap_or(0) * 1024);
        }
        if let Some(code) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
            assert!(code.success(), "{err}");
            return peak;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_deflate_bomb_dem_loads_within_1_2x_its_raster() {
    let dir = std::env::temp_dir().join(format!("sylva-bomb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let side = 16384u32;
    write_bomb(&dir.join("bomb.tif"), side);
    write_bomb(&dir.join("small.tif"), 64);
    let file = std::fs::metadata(dir.join("bomb.tif")).unwrap().len();
    assert!(file < 16 << 20, "{file} bytes: not a bomb");
    for (name, dem) in [("bomb.toml", "bomb.tif"), ("small.toml", "small.tif")] {
        let text = format!("[terrain]\nheightmap = \"{dem}\"\n[[species]]\nbuiltin = \"poppy\"\n");
        std::fs::write(dir.join(name), text).unwrap();
    }
    let base = peak_of_scene_info(&dir.join("small.toml"));
    let peak = peak_of_scene_info(&dir.join("bomb.toml"));
    let raster = side as u64 * side as u64 * 4;
    let grown = peak.saturating_sub(base);
    eprintln!(
        "{file} bytes inflate to {raster}; peak {peak} bytes, {grown} over a small DEM's ({:.2}×)",
        grown as f64 / raster as f64
    );
    assert!(grown as f64 <= 1.2 * raster as f64, "peak grew by {grown} bytes for a {raster}-byte raster");
    std::fs::remove_dir_all(&dir).ok();
}
