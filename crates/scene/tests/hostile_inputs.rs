//! Landscape inputs as they arrive, hostile or broken: each case once failed quietly, stalled
//! or took gigabytes. Large ones are generated here (a million trees on one point, a stand of
//! a million vertices, 70,000 species entries, stands far outside the DEM); the DEM bomb has
//! a test binary of its own (`dem_bomb.rs`), so that its peak memory is its own.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use sylva_scene::{LoadedScene, parse_scene};

mod common;
use common::write_f32_tiff;

fn dem() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/landscape/dem_i16_lzw.tif").display().to_string()
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sylva-hostile-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const OAK: &str = "[[species]]\nname = \"oak\"\nbuiltin = \"broadleaf\"\n";

/// A scene of the test DEM with `sections` and one species, files written into its folder.
fn load(name: &str, files: &[(&str, &str)], sections: &str) -> anyhow::Result<LoadedScene> {
    let d = dir(name);
    for (f, text) in files {
        std::fs::write(d.join(f), text).unwrap();
    }
    let body = format!("[terrain]\nheightmap = {:?}\n{sections}\n{OAK}", dem());
    parse_scene(&body, "hostile.toml", &d)
}

fn err(r: anyhow::Result<LoadedScene>) -> String {
    format!("{:#}", r.err().expect("an error"))
}

const INV: &str = "[[inventory]]\nfile = \"t.csv\"\ndelimiter = \";\"\n";

#[test]
fn a_million_trees_on_one_point_load_index_and_are_warned_of() {
    let mut csv = String::from("x;y;species;height\n");
    for _ in 0..1_000_000 {
        csv.push_str("512100;5400100;oak;10\n");
    }
    let s = load("one-point", &[("t.csv", &csv)], INV).unwrap();
    assert_eq!(s.scene.population.len(), 1_000_000);
    let (n, e, north) = s.report.sources[0].on_one_point.expect("a warning");
    assert_eq!(n, 1_000_000);
    assert!((e - 512100.0).abs() < 0.01 && (north - 5400100.0).abs() < 0.01, "{e}, {north}");
    let index = sylva_population::PlantIndex::build(&s.scene.population);
    assert_eq!(index.len(), 1_000_000);
}

/// A square stand of `side` metres at (east, north) in the scene's CRS.
fn square(east: f64, north: f64, side: f64, density: f64) -> String {
    let h = side / 2.0;
    format!(
        r#"{{"type":"FeatureCollection","crs":{{"type":"name","properties":{{"name":"urn:ogc:def:crs:EPSG::25832"}}}},"features":[{{"type":"Feature","geometry":{{"type":"Polygon","coordinates":[[[{},{}],[{},{}],[{},{}],[{},{}],[{},{}]]]}},"properties":{{"name":"far","density":{density},"species":{{"oak":1}}}}}}]}}"#,
        east - h,
        north - h,
        east + h,
        north - h,
        east + h,
        north + h,
        east - h,
        north + h,
        east - h,
        north - h
    )
}

#[test]
fn stands_are_clipped_to_the_dem_before_they_are_sampled() {
    let area = "[[area]]\nfile = \"a.geojson\"\n";
    // 40 ha at a million plants a hectare, 5 km away: nothing to place, nothing sampled.
    let s = load("far-stand", &[("a.geojson", &square(517_000.0, 5_400_100.0, 632.5, 1e6))], area).unwrap();
    assert_eq!(s.scene.population.len(), 0);
    assert_eq!(s.report.sources[0].stands[0].1, 0, "plants asked for outside the DEM");
    // Half over the DEM's west edge (512001): only the inside half is filled.
    let s = load("half-stand", &[("a.geojson", &square(512_001.0, 5_400_100.0, 40.0, 100.0))], area).unwrap();
    let (_, target, placed, area_m2) = s.report.sources[0].stands[0].clone();
    assert!((area_m2 - 800.0).abs() < 1.0, "{area_m2} m² inside");
    assert_eq!(target, 8);
    assert_eq!(placed, 8);
    // Across the antimeridian in WGS84 (reprojected to a huge UTM shape): clipped to nothing.
    let wgs = r#"{"type":"FeatureCollection","features":[{"type":"Feature","geometry":{"type":"Polygon","coordinates":[[[179.9,10.0],[-179.9,10.0],[-179.9,10.2],[179.9,10.2],[179.9,10.0]]]},"properties":{"density":1000,"species":{"oak":1}}}]}"#;
    let s = load("antimeridian", &[("a.geojson", wgs)], area).unwrap();
    assert_eq!(s.scene.population.len(), 0);
}

#[test]
fn a_million_vertex_stand_is_checked_and_filled() {
    let n = 1_000_000;
    let mut ring = String::new();
    for i in 0..=n {
        let a = (i % n) as f64 / n as f64 * std::f64::consts::TAU;
        let r = 60.0 + 2.0 * (a * 30.0).sin();
        let _ = write!(
            ring,
            "{}[{:.4},{:.4}]",
            if i > 0 { "," } else { "" },
            512097.0 + r * a.cos(),
            5400119.0 + r * a.sin()
        );
    }
    let gj = format!(
        r#"{{"type":"FeatureCollection","crs":{{"type":"name","properties":{{"name":"urn:ogc:def:crs:EPSG::25832"}}}},"features":[{{"type":"Feature","geometry":{{"type":"Polygon","coordinates":[[{ring}]]}},"properties":{{"name":"round","density":200,"species":{{"oak":1}}}}}}]}}"#
    );
    let s = load("million-vertices", &[("a.geojson", &gj)], "[[area]]\nfile = \"a.geojson\"\n").unwrap();
    let (_, target, placed, area) = s.report.sources[0].stands[0].clone();
    assert!((area - std::f64::consts::PI * (60.0f64.powi(2) + 2.0)).abs() < 10.0, "{area}");
    // About all of them (each kept by its own key), less those kept out of the default
    // walk's corridor.
    let all = (placed + s.report.sources[0].in_corridor) as f64;
    assert!((all - target as f64).abs() <= 3.0 * (target as f64).sqrt(), "{all} of {target}");
}

#[test]
fn invalid_polygons_are_named_not_silently_empty() {
    let feature = |rings: &str| {
        format!(
            r#"{{"type":"FeatureCollection","crs":{{"type":"name","properties":{{"name":"urn:ogc:def:crs:EPSG::25832"}}}},"features":[{{"type":"Feature","geometry":{{"type":"Polygon","coordinates":{rings}}},"properties":{{"name":"bad","density":100,"species":{{"oak":1}}}}}}]}}"#
        )
    };
    let area = "[[area]]\nfile = \"a.geojson\"\n";
    let bow_tie = feature("[[[512050,5400080],[512150,5400180],[512150,5400080],[512050,5400180],[512050,5400080]]]");
    let e = err(load("bow-tie", &[("a.geojson", &bow_tie)], area));
    assert!(e.contains("feature 0") && e.contains("crosses itself"), "{e}");
    let big_hole = feature(
        "[[[512090,5400110],[512100,5400110],[512100,5400120],[512090,5400120],[512090,5400110]],[[512050,5400080],[512150,5400080],[512150,5400180],[512050,5400180],[512050,5400080]]]",
    );
    let e = err(load("big-hole", &[("a.geojson", &big_hole)], area));
    assert!(e.contains("feature 0") && e.contains("hole 1"), "{e}");
    // A density that is not a number says so (not "missing").
    let lots = square(512097.0, 5400119.0, 20.0, 1.0).replace("\"density\":1", "\"density\":\"lots\"");
    let e = err(load("lots", &[("a.geojson", &lots)], area));
    assert!(e.contains("must be a number") && e.contains("\"lots\""), "{e}");
}

#[test]
fn seventy_thousand_species_are_refused_before_any_model_is_built() {
    let mut text = format!("[terrain]\nheightmap = {:?}\n", dem());
    for i in 0..70_000 {
        let _ = write!(text, "[[species]]\nname = \"t{i}\"\nbuiltin = \"poppy\"\n");
    }
    let t = std::time::Instant::now();
    let e = format!("{:#}", parse_scene(&text, "many.toml", &dir("species")).err().unwrap());
    assert!(e.contains("70000 entries") && e.contains("1024"), "{e}");
    // Refused before building 70,000 models (which took minutes and gigabytes).
    assert!(t.elapsed().as_secs() < 60);
    assert!(sylva_population::SpeciesId::from_index(65_536).is_err());
    assert_eq!(sylva_population::SpeciesId::from_index(65_535).unwrap().0, 65_535);
}

#[test]
fn csv_messages_have_one_line_number_short_numbers_and_the_reason_first() {
    let e = err(load("fields", &[("t.csv", "x;y;species;height\n512100;5400100;oak;10\n512100;5400100;oak\n")], INV));
    assert!(e.contains("line 3: 3 fields where the header has 4") && !e.contains("line:"), "{e}");
    // Valid UTF-8 (here a replacement character) is a name like any other.
    let e = err(load("utf8", &[("t.csv", "x;y;species;height\n512100;5400100;o\u{fffd}k;10\n")], INV));
    assert!(e.contains("species `o\u{fffd}k`"), "{e}");
    let d = dir("bad-utf8");
    std::fs::write(d.join("t.csv"), b"x;y;species;height\n512100;5400100;o\xffk;10\n").unwrap();
    let body = format!("[terrain]\nheightmap = {:?}\n{INV}{OAK}", dem());
    let e = format!("{:#}", parse_scene(&body, "u.toml", &d).err().unwrap());
    assert!(e.contains("line 2: field 3 is not UTF-8 text") && !e.contains("line:"), "{e}");
    let e = err(load("huge", &[("t.csv", "x;y;species;height\n1e308;5400100;oak;10\n")], INV));
    assert!(e.contains("outside the terrain: (1e308, 5400100)") && e.len() < 300, "{e}");
    let e = err(load("z", &[("t.csv", "x;y;species;height;z\n512100;5400100;oak;10;1e30\n")], INV));
    assert!(e.contains("elevations must lie in -12000..9000 m: z is 1e30 m"), "{e}");
    let e = err(load("dup", &[("t.csv", "x;y;species;height;height\n512100;5400100;oak;10;12\n")], INV));
    assert!(e.contains("columns 4 and 5") && e.contains("`height`"), "{e}");
}

#[test]
fn european_exports_with_decimal_commas_load() {
    let csv = "x;y;species;height;crown\n512094,50;5400100,25;oak;18,5;9,0\n";
    let s = load("decimal", &[("t.csv", csv)], &format!("{INV}decimal = \",\"\n")).unwrap();
    let mut q = s.scene.population.world.query::<&sylva_population::Transform>();
    let t = *q.iter().next().unwrap();
    let (e, n) = s.scene.frame.to_scene(t.position.x, t.position.z);
    assert!((e - 512094.5).abs() < 1e-3 && (n - 5400100.25).abs() < 1e-3, "{e}, {n}");
    // Without it, the comma is named as not a number.
    let e = err(load("decimal-none", &[("t.csv", csv)], INV));
    assert!(e.contains("`512094,50` is not a number"), "{e}");
    let e = err(load("decimal-clash", &[("t.csv", csv)], "[[inventory]]\nfile = \"t.csv\"\ndecimal = \",\"\n"));
    assert!(e.contains("both `,`"), "{e}");
}

#[test]
fn extreme_samples_are_nodata_and_implausible_elevations_are_refused() {
    let d = dir("extreme");
    let p = d.join("dem.tif");
    // f32::MIN (GDAL's usual nodata) in a corner without a GDAL_NODATA tag.
    write_f32_tiff(&p, (64, 64), |x, y| if x < 4 && y < 4 { f32::MIN } else { 300.0 + x as f32 * 0.1 });
    let loaded = sylva_scene::load_dem(&p, None).unwrap();
    assert_eq!((loaded.nodata_filled, loaded.extreme_as_nodata), (16, 16));
    let (lo, hi) = loaded.heights.range();
    assert!(lo >= 300.0 && hi < 310.0, "{lo}..{hi}");
    // 3e38 is a number, but no elevation.
    write_f32_tiff(&p, (64, 64), |x, _| if x == 10 { 3e38 } else { 300.0 });
    let e = format!("{:#}", sylva_scene::load_dem(&p, None).err().unwrap());
    assert!(e.contains("elevations must lie in -12000..9000 m: sample (10, 0) is 3e38 m"), "{e}");
    // A GDAL file cut short (its directory comes first): the strip and the file's size.
    let full = std::fs::read(dem()).unwrap();
    let cut = d.join("cut.tif");
    std::fs::write(&cut, &full[..full.len() / 2]).unwrap();
    let e = format!("{:#}", sylva_scene::load_dem(&cut, None).err().unwrap());
    assert!(e.contains("past the end of the file") && e.contains(&format!("({} bytes)", full.len() / 2)), "{e}");
    assert!(e.contains("strip ") || e.contains("tile "), "{e}");
}
