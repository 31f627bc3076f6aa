//! DEMs made by GDAL (scripts/make_landscapes.py) read as GDAL reads them: the sample-centre
//! georeference, EPSG code, nodata and sample values recorded in expected.json by GDAL itself.

use std::path::{Path, PathBuf};

use sylva_scene::{PngGeoref, load_dem};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/landscape").join(name)
}

fn expected() -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(data("expected.json")).unwrap()).unwrap()
}

#[test]
fn geotiffs_match_gdal() {
    let exp = expected();
    for (name, e) in exp["dems"].as_object().unwrap() {
        let dem = load_dem(&data(name), None).unwrap_or_else(|err| panic!("{name}: {err:#}"));
        let f = |v: &serde_json::Value| v.as_f64().unwrap();
        assert_eq!(dem.heights.cols() as u64, e["cols"].as_u64().unwrap(), "{name}");
        assert_eq!(dem.heights.rows() as u64, e["rows"].as_u64().unwrap(), "{name}");
        assert_eq!(
            dem.georef.first,
            (f(&e["first"][0]), f(&e["first"][1])),
            "{name} (PixelIs{})",
            if e["point"].as_bool().unwrap() { "Point" } else { "Area" }
        );
        assert_eq!(dem.georef.spacing, (f(&e["spacing"][0]), f(&e["spacing"][1])), "{name}");
        assert_eq!(dem.epsg.map(u64::from), e["epsg"].as_u64(), "{name}");
        assert_eq!(dem.nodata_filled as u64, e["nodata_count"].as_u64().unwrap(), "{name}");
        for s in e["samples"].as_array().unwrap() {
            let (i, j, v) = (s[0].as_i64().unwrap(), s[1].as_i64().unwrap(), f(&s[2]));
            assert!(
                (dem.heights.sample(i, j) as f64 - v).abs() < 1e-3,
                "{name} ({i}, {j}): {} vs GDAL {v}",
                dem.heights.sample(i, j)
            );
        }
    }
}

/// The nodata hole is filled with heights between its neighbours', not −9999.
#[test]
fn nodata_is_filled_plausibly() {
    let dem = load_dem(&data("dem_f32_deflate_tiled.tif"), None).unwrap();
    let (lo, hi) = dem.heights.range();
    assert!(lo > 250.0 && hi < 400.0, "{lo}..{hi}");
    let around = [dem.heights.sample(39, 30), dem.heights.sample(43, 31)];
    let filled = dem.heights.sample(41, 30);
    assert!((filled - around[0]).abs() < 5.0 && (filled - around[1]).abs() < 5.0, "{filled} vs {around:?}");
}

#[test]
fn png_heightmap_uses_the_scene_georeference() {
    let exp = &expected()["png"];
    let g = PngGeoref { origin: (512000.0, 5400200.0), pixel_size: 2.0, height_scale: 0.01, height_offset: 250.0 };
    let dem = load_dem(&data("heightmap.png"), Some(g)).unwrap();
    assert_eq!(dem.georef.first, (512001.0, 5400199.0));
    for s in exp["samples"].as_array().unwrap() {
        let (i, j, v) = (s[0].as_i64().unwrap(), s[1].as_i64().unwrap(), s[2].as_f64().unwrap());
        assert!((dem.heights.sample(i, j) as f64 - v).abs() < 1e-3);
    }
    let e = format!("{:#}", load_dem(&data("heightmap.png"), None).unwrap_err());
    assert!(e.contains("origin") && e.contains("heightmap.png"), "{e}");
}

#[test]
fn bad_dems_are_refused_with_a_reason() {
    let e = format!("{:#}", load_dem(&data("dem_geographic.tif"), None).unwrap_err());
    assert!(e.contains("geographic") && e.contains("EPSG:4326"), "{e}");
    let e = format!("{:#}", load_dem(&data("trees.csv"), None).unwrap_err());
    assert!(e.contains("not a GeoTIFF or PNG"), "{e}");
    let e = format!("{:#}", load_dem(Path::new("/dev/zero"), None).unwrap_err());
    assert!(e.contains("not a regular file"), "{e}");
    // Truncated: every prefix of a real file fails cleanly (no panic).
    let bytes = std::fs::read(data("dem_f32_deflate_tiled.tif")).unwrap();
    let dir = std::env::temp_dir().join(format!("sylva-dem-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for cut in [8, 100, 1000, bytes.len() / 2, bytes.len() * 3 / 4] {
        let p = dir.join("cut.tif");
        std::fs::write(&p, &bytes[..cut]).unwrap();
        assert!(load_dem(&p, None).is_err(), "accepted a file cut at {cut}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
