//! GeoPackage and Shapefile inputs, made by GDAL's ogr2ogr (scripts/make_vector_inputs.py)
//! from the landscape test data and checked against what OGR reads back (coordinates through
//! PROJ, attributes, polygon areas); hostile and broken files are one-line errors.

use std::path::{Path, PathBuf};

use sylva_population::{SpeciesId, Transform};
use sylva_scene::{LoadedScene, parse_scene};

fn vector(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/vector").join(name)
}

fn dem() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/landscape/dem_i16_lzw.tif").display().to_string()
}

fn expected() -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(vector("expected.json")).unwrap()).unwrap()
}

const SPECIES: &str = r#"
[[species]]
name = "Quercus robur"
builtin = "broadleaf"
[[species]]
name = "Fagus sylvatica"
builtin = "conifer"
[[species]]
name = "Corylus avellana"
builtin = "bush"
"#;

const COLUMNS: &str = r#"columns = { species = "Baumart", height = "Hoehe_m", crown = "Krone_m" }"#;

fn scene(sections: &str) -> anyhow::Result<LoadedScene> {
    let body =
        format!("seed = 4\n[terrain]\nheightmap = {:?}\n[camera]\nclearance = 0.0\n{sections}\n{SPECIES}", dem());
    parse_scene(&body, "test.toml", &vector(""))
}

fn inventory(file: &str, extra: &str) -> anyhow::Result<LoadedScene> {
    scene(&format!("[[inventory]]\nfile = {file:?}\n{COLUMNS}\n{extra}"))
}

fn err(r: anyhow::Result<LoadedScene>) -> String {
    let e = format!("{:#}", r.err().expect("an error"));
    assert!(!e.contains('\n'), "not one line: {e}");
    e
}

fn plants(s: &LoadedScene) -> Vec<(Transform, SpeciesId)> {
    let mut q = s.scene.population.world.query::<(&Transform, &SpeciesId)>();
    q.iter().map(|(t, id)| (*t, *id)).collect()
}

/// Every tree OGR reads from `file` stands where OGR (through PROJ) puts it, within `tol`
/// metres, with its species, height and crown.
fn check_points(file: &str, tol: f64) {
    let s = inventory(file, "").unwrap();
    let exp = &expected()[file];
    let features = exp["features"].as_array().unwrap();
    assert_eq!(s.scene.population.len(), features.len(), "{file}");
    assert_eq!(features.len(), 40);
    let all = plants(&s);
    for f in features {
        let (e, n) = (f["east"].as_f64().unwrap(), f["north"].as_f64().unwrap());
        let w = s.scene.frame.to_world(e, n);
        let (t, id) = all
            .iter()
            .min_by(|a, b| {
                let d = |t: &Transform| (t.position.x - w.x).powi(2) + (t.position.z - w.y).powi(2);
                d(&a.0).total_cmp(&d(&b.0))
            })
            .unwrap();
        let (pe, pn) = s.scene.frame.to_scene(t.position.x, t.position.z);
        assert!((pe - e).abs() < tol && (pn - n).abs() < tol, "{file}: ({pe}, {pn}) vs OGR ({e}, {n})");
        let a = &f["attributes"];
        let sp = &s.scene.species[id.0 as usize];
        assert_eq!(sp.name, a["Baumart"].as_str().unwrap(), "{file}");
        let m = sylva_scene::shaping::ModelMeasure::new(&sp.model);
        let d = m.measure(t.scale, &t.shape);
        let (h, crown) = (a["Hoehe_m"].as_f64().unwrap() as f32, a["Krone_m"].as_f64().unwrap() as f32);
        assert!((d.height - h).abs() <= 5e-3 * h, "{file}: height {} vs {h}", d.height);
        assert!((d.crown_diameter - crown).abs() <= 5e-3 * crown, "{file}: crown {} vs {crown}", d.crown_diameter);
    }
    assert_eq!(s.report.sources[0].species["Quercus robur"], 14);
}

#[test]
fn geopackage_points_in_the_scene_crs() {
    check_points("trees_25832.gpkg", 1e-3);
}

#[test]
fn geopackage_points_in_wgs84_are_reprojected() {
    assert_eq!(expected()["trees_4326.gpkg"]["epsg"], 4326);
    check_points("trees_4326.gpkg", 0.01);
}

#[test]
fn shapefile_points_with_their_prj() {
    check_points("trees.shp", 1e-3);
}

/// Stands from a GeoPackage and a Shapefile (OGR's JSON text fields for the mix, its list text
/// for the height range, a field name cut to 10 characters): areas as OGR measures them,
/// counts density × area, the same plants from both files.
#[test]
fn polygon_layers_fill_like_geojson() {
    let mut placed = Vec::new();
    for file in ["stands_25832.gpkg", "stands.shp"] {
        let s = scene(&format!("[[area]]\nfile = {file:?}\n")).unwrap();
        let exp = &expected()[file];
        let src = &s.report.sources[0];
        assert_eq!(src.stands.len(), 2, "{file}");
        for ((name, target, got, area), e) in src.stands.iter().zip(exp["features"].as_array().unwrap()) {
            let ogr = e["area_m2"].as_f64().unwrap();
            assert!((area - ogr).abs() / ogr < 1e-6, "{file} {name}: area {area} vs OGR {ogr}");
            assert_eq!(name, e["attributes"]["name"].as_str().unwrap());
            let want = (e["attributes"]["density"].as_f64().unwrap() * ogr / 10_000.0).round() as usize;
            let tol = 3.0 * (*target as f64).sqrt();
            assert!(
                target.abs_diff(want) <= 1 && (*got as f64 - *target as f64).abs() <= tol,
                "{file} {name}: {got} of {target} vs {want}"
            );
        }
        let mut p: Vec<(u32, u32, f32)> =
            plants(&s).iter().map(|(t, _)| (t.position.x.to_bits(), t.position.z.to_bits(), t.scale)).collect();
        p.sort_by_key(|q| (q.0, q.1));
        // The hazel stand's heights come from its `height` range (1.5–3 m).
        assert!(p.iter().any(|q| q.2 > 0.0));
        placed.push(p);
    }
    assert_eq!(placed[0], placed[1], "the GeoPackage and the Shapefile give different plants");
    let s = scene("[[area]]\nfile = \"stands_25832.gpkg\"\n").unwrap();
    let hazel = &s.report.sources[0].stands[1];
    assert_eq!(hazel.0, "hazel");
}

#[test]
fn layers_are_chosen_by_name() {
    let e = err(inventory("both.gpkg", ""));
    assert!(e.contains("2 feature layers") && e.contains("\"stands\"") && e.contains("\"trees\""), "{e}");
    let s = inventory("both.gpkg", "layer = \"trees\"").unwrap();
    assert_eq!(s.scene.population.len(), 40);
    let e = err(inventory("both.gpkg", "layer = \"tress\""));
    assert!(e.contains("no feature layer \"tress\"") && e.contains("\"trees\""), "{e}");
    let e = err(scene("[[area]]\nfile = \"both.gpkg\"\nlayer = \"trees\"\n"));
    assert!(e.contains("a point, not a polygon"), "{e}");
    let e = err(inventory("both.gpkg", "layer = \"stands\""));
    assert!(e.contains("no field `Baumart`"), "{e}");
    let e = err(inventory("trees_25832.gpkg", "").map(|_| ()).and_then(|_| inventory("trees.shp", "layer = \"x\"")));
    assert!(e.contains("one layer"), "{e}");
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sylva-vector-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A copy of `trees_25832.gpkg` changed by `sql`.
fn altered(name: &str, sql: &str) -> PathBuf {
    let p = scratch(name).join("trees.gpkg");
    std::fs::copy(vector("trees_25832.gpkg"), &p).unwrap();
    let c = rusqlite::Connection::open(&p).unwrap();
    // GDAL's R-tree triggers call its SQL functions (ST_IsEmpty), which plain SQLite lacks.
    let triggers: Vec<String> = {
        let mut q = c.prepare("SELECT name FROM sqlite_master WHERE type = 'trigger'").unwrap();
        q.query_map([], |r| r.get(0)).unwrap().map(Result::unwrap).collect()
    };
    for t in triggers {
        c.execute_batch(&format!("DROP TRIGGER \"{t}\";")).unwrap();
    }
    c.execute_batch(&format!("PRAGMA foreign_keys = OFF; {sql}")).unwrap();
    p
}

fn inventory_at(path: &Path, extra: &str) -> anyhow::Result<LoadedScene> {
    inventory(&path.display().to_string(), extra)
}

#[test]
fn hostile_geopackages_are_one_line_errors() {
    // Not a GeoPackage: another SQLite file, a CSV renamed, a file cut short.
    let p = altered("magic", "PRAGMA application_id = 0;");
    assert!(err(inventory_at(&p, "")).contains("not a GeoPackage"));
    let d = scratch("renamed");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/landscape/trees.csv"), d.join("t.gpkg"))
        .unwrap();
    let e = err(inventory_at(&d.join("t.gpkg"), ""));
    assert!(e.contains("not a database"), "{e}");
    let bytes = std::fs::read(vector("trees_25832.gpkg")).unwrap();
    for cut in [50, 4096, bytes.len() / 2] {
        std::fs::write(d.join("cut.gpkg"), &bytes[..cut]).unwrap();
        let e = err(inventory_at(&d.join("cut.gpkg"), ""));
        assert!(!e.is_empty());
    }
    let e = err(inventory_at(&d.join("missing.gpkg"), ""));
    assert!(e.contains("missing.gpkg"), "{e}");

    // SQL in a layer's name is a name, quoted, never run: the table is read and nothing is
    // dropped.
    let evil = "trees\"; DROP TABLE gpkg_contents; --";
    let q = evil.replace('"', "\"\"");
    let p = altered(
        "sql",
        &format!(
            "ALTER TABLE trees RENAME TO \"{q}\"; UPDATE gpkg_contents SET table_name = '{e}'; \
             UPDATE gpkg_geometry_columns SET table_name = '{e}';",
            e = evil.replace('\'', "''")
        ),
    );
    let s = inventory_at(&p, "").unwrap();
    assert_eq!(s.scene.population.len(), 40);
    let e = err(inventory_at(&p, "layer = \"x'; DROP TABLE gpkg_contents; --\""));
    assert!(e.contains("no feature layer"), "{e}");
    let c = rusqlite::Connection::open(&p).unwrap();
    let n: i64 = c.query_row("SELECT count(*) FROM gpkg_contents", [], |r| r.get(0)).unwrap();
    assert_eq!(n, 1);

    // The R-tree gone, or wrong, and a feature count of 2³¹: rows are read by a scan of the
    // table, neither trusted nor needed.
    let p = altered("rtree", "DROP TABLE rtree_trees_geom; UPDATE gpkg_ogr_contents SET feature_count = 2147483648;");
    assert_eq!(inventory_at(&p, "").unwrap().scene.population.len(), 40);
    let p = altered("rtree2", "UPDATE rtree_trees_geom SET minx = 0, maxx = 1, miny = 0, maxy = 1;");
    assert_eq!(inventory_at(&p, "").unwrap().scene.population.len(), 40);

    // A layer listed but no table; a CRS that is not EPSG; an unknown srs_id.
    let p = altered("notable", "DROP TABLE trees;");
    assert!(err(inventory_at(&p, "")).contains("no such table"));
    let p = altered(
        "crs",
        "INSERT INTO gpkg_spatial_ref_sys VALUES ('local', 99, 'MYORG', 7, 'LOCAL_CS[\"x\"]', NULL); \
         UPDATE gpkg_geometry_columns SET srs_id = 99;",
    );
    let e = err(inventory_at(&p, ""));
    assert!(e.contains("MYORG") && e.contains("crs = "), "{e}");
    assert_eq!(inventory_at(&p, "crs = \"EPSG:25832\"").unwrap().scene.population.len(), 40);
    let p = altered("srs", "UPDATE gpkg_geometry_columns SET srs_id = 12345;");
    assert!(err(inventory_at(&p, "")).contains("12345"));

    // Broken geometries: not GeoPackage binary, cut short, 2³¹ points declared, collections
    // nested 10,000 deep, a line, no geometry.
    let wkb_collections: String = {
        let mut h = String::from("47500001E6640000");
        for _ in 0..10_000 {
            h += "010700000001000000";
        }
        h
    };
    for (blob, what) in [
        ("X'00010203'", "GP"),
        ("X'4750000100000000010100'", "cannot be read"),
        ("X'47500001E66400000104000000FFFFFF7F'", "cannot be read"),
        (&format!("X'{wkb_collections}'")[..], "nested"),
        (
            "X'47500001E664000001020000000200000000000000000000000000000000000000000000000000F03F000000000000F03F'",
            "LineString",
        ),
        ("NULL", "no geometry"),
    ] {
        let p = altered("geom", &format!("UPDATE trees SET geom = {blob} WHERE fid = 3;"));
        let e = err(inventory_at(&p, ""));
        assert!(e.contains("fid 3") && e.contains(what), "{what}: {e}");
    }
    // A text where a number belongs names the fid and the field.
    let p = altered("value", "UPDATE trees SET Hoehe_m = 'hoch' WHERE fid = 5;");
    let e = err(inventory_at(&p, ""));
    assert!(e.contains("fid 5") && e.contains("Hoehe_m") && e.contains("hoch"), "{e}");
}

#[test]
fn hostile_shapefiles_are_one_line_errors() {
    let d = scratch("shp");
    let copy = |to: &str| {
        for ext in ["shp", "shx", "dbf", "prj"] {
            std::fs::copy(vector(&format!("trees.{ext}")), d.join(format!("{to}.{ext}"))).unwrap();
        }
        d.join(format!("{to}.shp"))
    };
    // An unmatched .prj asks for `crs`; with it the file reads.
    let p = copy("local");
    std::fs::write(d.join("local.prj"), "PROJCS[\"My_Local_Grid\",GEOGCS[\"x\"]]").unwrap();
    let e = err(inventory_at(&p, ""));
    assert!(e.contains("My_Local_Grid") && e.contains("crs = "), "{e}");
    assert_eq!(inventory_at(&p, "crs = \"EPSG:25832\"").unwrap().scene.population.len(), 40);
    // Without a .prj: the scene's CRS.
    let p = copy("noprj");
    std::fs::remove_file(d.join("noprj.prj")).unwrap();
    assert_eq!(inventory_at(&p, "").unwrap().scene.population.len(), 40);
    // Without a .dbf: said so.
    let p = copy("nodbf");
    std::fs::remove_file(d.join("nodbf.dbf")).unwrap();
    assert!(err(inventory_at(&p, "")).contains(".dbf"));
    // Cut short, a record longer than the file, counts past the record, not a Shapefile.
    let bytes = std::fs::read(vector("trees.shp")).unwrap();
    let p = copy("cut");
    std::fs::write(&p, &bytes[..bytes.len() - 7]).unwrap();
    assert!(err(inventory_at(&p, "")).contains("feature 39"));
    let mut long = bytes.clone();
    long[104..108].copy_from_slice(&0x7FFF_FFFFi32.to_be_bytes());
    let p = copy("long");
    std::fs::write(&p, &long).unwrap();
    assert!(err(inventory_at(&p, "")).contains("feature 0"));
    let p = copy("junk");
    std::fs::write(
        &p,
        b"not a shapefile at all, just text that goes on for a while..........................................",
    )
    .unwrap();
    assert!(err(inventory_at(&p, "")).contains("not a Shapefile"));
    // Polygon records declaring 2³¹ − 1 parts or −1 points.
    let stands = std::fs::read(vector("stands.shp")).unwrap();
    for (at, v) in [(100 + 8 + 36, i32::MAX), (100 + 8 + 40, -1)] {
        let mut b = stands.clone();
        b[at..at + 4].copy_from_slice(&v.to_le_bytes());
        for ext in ["shx", "dbf", "prj"] {
            std::fs::copy(vector(&format!("stands.{ext}")), d.join(format!("bad.{ext}"))).unwrap();
        }
        std::fs::write(d.join("bad.shp"), &b).unwrap();
        let e = err(scene(&format!("[[area]]\nfile = {:?}\n", d.join("bad.shp").display().to_string())));
        assert!(e.contains("counts do not fit"), "{e}");
    }
}
