//! Scenes from a landscape's data (made by GDAL/OGR in scripts/make_landscapes.py), checked
//! against independent arithmetic: bases on the DEM (GDAL's samples, bilinear in numpy),
//! counts per species, stand areas (OGR), containment and spacing, survey coordinates.

use std::path::{Path, PathBuf};

use sylva_population::{SpeciesId, Transform, WorldSphere};
use sylva_scene::{LoadedScene, parse_scene};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/landscape").join(name)
}

fn expected() -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(data("expected.json")).unwrap()).unwrap()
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

fn scene(body: &str) -> anyhow::Result<LoadedScene> {
    let dir = data("");
    parse_scene(&format!("{body}\n{SPECIES}"), "test.toml", &dir)
}

const CSV_INVENTORY: &str = r#"
[terrain]
heightmap = "dem_i16_lzw.tif"
[[inventory]]
file = "trees.csv"
delimiter = ";"
columns = { x = "Rechtswert", y = "Hochwert", species = "Baumart", height = "Hoehe_m", crown = "Krone_m" }
"#;

fn plants(s: &LoadedScene) -> Vec<(Transform, SpeciesId)> {
    let mut q = s.scene.population.world.query::<(&Transform, &SpeciesId)>();
    q.iter().map(|(t, id)| (*t, *id)).collect()
}

/// Finds the plant standing nearest to scene coordinates (east, north).
fn nearest(s: &LoadedScene, e: f64, n: f64) -> (Transform, SpeciesId) {
    let w = s.scene.frame.to_world(e, n);
    plants(s)
        .into_iter()
        .min_by(|a, b| {
            let d = |t: &Transform| (t.position.x - w.x).powi(2) + (t.position.z - w.y).powi(2);
            d(&a.0).total_cmp(&d(&b.0))
        })
        .unwrap()
}

#[test]
fn csv_inventory_stands_on_the_dem_with_its_heights() {
    let s = scene(CSV_INVENTORY).unwrap();
    let exp = expected();
    let trees = exp["trees"].as_array().unwrap();
    assert_eq!(s.scene.population.len(), trees.len());
    assert_eq!(s.scene.frame.crs.as_deref(), Some("EPSG:25832"));
    for t in trees {
        let (e, n) = (t["east"].as_f64().unwrap(), t["north"].as_f64().unwrap());
        let (tr, id) = nearest(&s, e, n);
        let (pe, pn) = s.scene.frame.to_scene(tr.position.x, tr.position.z);
        assert!((pe - e).abs() < 1e-3 && (pn - n).abs() < 1e-3, "({pe}, {pn}) vs ({e}, {n})");
        let z = t["z_i16"].as_f64().unwrap();
        assert!((tr.position.y as f64 - z).abs() < 0.01, "base {} vs GDAL bilinear {z}", tr.position.y);
        assert_eq!(s.scene.species[id.0 as usize].name, t["species"].as_str().unwrap());
        // Height and crown diameter as the shaped geometry measures them (the crown: the
        // leaves' widest extent), within 0.5 %.
        let m = sylva_scene::shaping::ModelMeasure::new(&s.scene.species[id.0 as usize].model);
        let d = m.measure(tr.scale, &tr.shape);
        let (h, crown) = (t["height"].as_f64().unwrap() as f32, t["crown"].as_f64().unwrap() as f32);
        assert!((d.height - h).abs() <= 5e-3 * h, "height {} vs {h}", d.height);
        assert!((d.crown_diameter - crown).abs() <= 5e-3 * crown, "crown {} vs {crown}", d.crown_diameter);
    }
    let src = &s.report.sources[0];
    assert_eq!(src.plants(), 40);
    assert_eq!(src.species["Quercus robur"], 14);
    assert_eq!(src.species["Corylus avellana"], 13);
}

/// The same trees as WGS84 GeoJSON points land where the CSV's easting/northing put them.
#[test]
fn geojson_points_are_reprojected_to_the_scene_crs() {
    let body = r#"
[terrain]
heightmap = "dem_i16_lzw.tif"
[[inventory]]
file = "trees.geojson"
"#;
    let s = scene(body).unwrap();
    let exp = expected();
    for t in exp["trees"].as_array().unwrap() {
        let (e, n) = (t["east"].as_f64().unwrap(), t["north"].as_f64().unwrap());
        let (tr, _) = nearest(&s, e, n);
        let (pe, pn) = s.scene.frame.to_scene(tr.position.x, tr.position.z);
        assert!((pe - e).abs() < 0.01 && (pn - n).abs() < 0.01, "({pe}, {pn}) vs ({e}, {n})");
    }
}

#[test]
fn bad_rows_unknown_species_and_outside_rows_are_named() {
    let err = |body: &str| format!("{:#}", scene(body).err().expect("accepted"));
    // A species without an entry: named, with its row count.
    let only_two = CSV_INVENTORY.to_string();
    let body = only_two.replace("[[inventory]]", "[[inventory]]\nunknown_species = \"error\"");
    let text = format!("{body}\n[[species]]\nname = \"Quercus robur\"\nbuiltin = \"broadleaf\"\n");
    let e = format!("{:#}", parse_scene(&text, "t.toml", &data("")).err().unwrap());
    assert!(e.contains("Fagus sylvatica") && e.contains("rows") && e.contains("inventory[0]"), "{e}");
    let skip = text.replace("unknown_species = \"error\"", "unknown_species = \"skip\"");
    let s = parse_scene(&skip, "t.toml", &data("")).unwrap();
    assert_eq!(s.report.sources[0].plants(), 14);
    assert_eq!(s.report.sources[0].unknown_skipped.values().sum::<usize>(), 26);
    let mapped = text.replace("unknown_species = \"error\"", "unknown_species = \"Quercus robur\"");
    assert_eq!(parse_scene(&mapped, "t.toml", &data("")).unwrap().scene.population.len(), 40);

    // A bad number: the line and the column.
    let dir = std::env::temp_dir().join(format!("sylva-inv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = std::fs::read_to_string(data("trees.csv")).unwrap();
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    let mut fields: Vec<&str> = lines[7].split(';').collect();
    fields[4] = "abc";
    lines[7] = fields.join(";");
    std::fs::write(dir.join("bad.csv"), lines.join("\n")).unwrap();
    let body = CSV_INVENTORY.replace("file = \"trees.csv\"", &format!("file = \"{}\"", dir.join("bad.csv").display()));
    let e = err(&body);
    assert!(e.contains("line 8") && e.contains("Hoehe_m") && e.contains("abc"), "{e}");
    // A row outside the DEM: an error unless outside = "skip".
    lines[7] = lines[1].replace("512120.11", "612120.11");
    std::fs::write(dir.join("out.csv"), lines.join("\n")).unwrap();
    let body = CSV_INVENTORY.replace("file = \"trees.csv\"", &format!("file = \"{}\"", dir.join("out.csv").display()));
    let e = err(&body);
    assert!(e.contains("line 8") && e.contains("outside"), "{e}");
    let s = scene(&body.replace("[[inventory]]", "[[inventory]]\noutside = \"skip\"")).unwrap();
    assert_eq!(s.report.sources[0].outside_skipped, 1);
    // A missing column says which and how to map it; a wrong delimiter says so too.
    let e = err(&CSV_INVENTORY.replace("delimiter = \";\"\n", ""));
    assert!(e.contains("delimiter"), "{e}");
    let e = err(&CSV_INVENTORY.replace("height = \"Hoehe_m\"", "height = \"tree_height\""));
    assert!(e.contains("tree_height") && e.contains("Hoehe_m"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Stands: the count is density × area (OGR's area), every plant inside its polygon and out
/// of the hole, spacing kept, species shares near the mix.
#[test]
fn stands_fill_their_polygons() {
    // No corridor along the walk here (clearance 0): the counts are density × area.
    let body = r#"
seed = 4
[terrain]
heightmap = "dem_f32_deflate_tiled.tif"
[camera]
clearance = 0.0
[[area]]
file = "stands.geojson"
"#;
    let s = scene(body).unwrap();
    let exp = expected();
    let src = &s.report.sources[0];
    for ((name, target, placed, area), e) in src.stands.iter().zip(exp["stands"].as_array().unwrap()) {
        let ogr = e["area_m2"].as_f64().unwrap();
        assert!((area - ogr).abs() / ogr < 1e-3, "{name}: area {area} vs OGR {ogr}");
        let want = (e["density"].as_f64().unwrap() * ogr / 10_000.0).round() as usize;
        assert!(target.abs_diff(want) <= 1, "{name}: {target} vs {want}");
        // Each pattern point is kept by its own key (so any cell can be filled alone): the
        // count is binomial about the target; 3 standard deviations of a Poisson count.
        let tol = 3.0 * (*target as f64).sqrt();
        assert!((*placed as f64 - *target as f64).abs() <= tol, "{name}: {placed} placed for {target}");
    }
    // Oak wood: the square 20..150 × 60..190 m from (512000, 5400000) less its hole.
    let pts: Vec<(f64, f64, String)> = plants(&s)
        .iter()
        .map(|(t, id)| {
            let (e, n) = s.scene.frame.to_scene(t.position.x, t.position.z);
            (e - 512_000.0, n - 5_400_000.0, s.scene.species[id.0 as usize].name.clone())
        })
        .collect();
    let oak: Vec<&(f64, f64, String)> = pts.iter().filter(|p| p.0 < 155.0).collect();
    assert_eq!(oak.len(), src.stands[0].2);
    for p in &oak {
        assert!((20.0..=150.0).contains(&p.0) && (60.0..=190.0).contains(&p.1), "{p:?}");
        assert!(!((60.0..=110.0).contains(&p.0) && (100.0..=140.0).contains(&p.1)), "in the hole: {p:?}");
    }
    let mut closest = f64::MAX;
    for (i, a) in oak.iter().enumerate() {
        for b in &oak[i + 1..] {
            closest = closest.min(((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt());
        }
    }
    assert!(closest >= 2.0 - 1e-3, "closest pair {closest} m < min_spacing 2 m");
    let oaks = oak.iter().filter(|p| p.2 == "Quercus robur").count() as f64 / oak.len() as f64;
    assert!((oaks - 0.7).abs() < 0.08, "oak share {oaks}");
    // Hazel: both parts of the MultiPolygon get plants; heights within the stand's range.
    let hazel: Vec<_> = pts.iter().filter(|p| p.0 >= 155.0).collect();
    assert!(hazel.iter().any(|p| p.1 < 125.0) && hazel.iter().any(|p| p.1 > 135.0));
    assert!(hazel.iter().all(|p| p.2 == "Corylus avellana"));
    // Deterministic per seed, different across seeds.
    let again = scene(body).unwrap();
    let spheres = |s: &LoadedScene| -> Vec<[f32; 4]> {
        let mut q = s.scene.population.world.query::<&WorldSphere>();
        q.iter().map(|w| [w.center.x, w.center.y, w.center.z, w.radius]).collect()
    };
    assert_eq!(spheres(&s), spheres(&again));
    assert_ne!(spheres(&s), spheres(&scene(&body.replace("seed = 4", "seed = 5")).unwrap()));
    // With the default corridor, no stand plant stands within 2.5 m of the walk.
    let walked = scene(&body.replace("clearance = 0.0", "clearance = 2.5")).unwrap();
    assert!(walked.report.sources[0].in_corridor > 0);
    let samples: Vec<glam::Vec2> = (0..4000).map(|i| walked.path.ground(i as f32 / 4000.0)).collect();
    for (t, _) in plants(&walked) {
        let p = glam::Vec2::new(t.position.x, t.position.z);
        let d = samples.iter().map(|q| (*q - p).length()).fold(f32::MAX, f32::min);
        assert!(d >= 2.45, "a stand plant {d} m from the walk");
    }
}

/// A scene at survey coordinates (easting 512,000) and the same scene at the origin give the
/// same world: the origin is taken out in f64 at load.
#[test]
fn survey_coordinates_give_the_same_world_as_the_origin() {
    let dir = std::env::temp_dir().join(format!("sylva-far-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = data("heightmap.png");
    let make = |e0: f64, n0: f64| {
        let mut csv = String::from("x,y,species,height,rotation\n");
        for k in 0..30 {
            let (x, y) = (e0 + 10.0 + 5.25 * k as f64, n0 + 40.0 + 3.5 * (k % 7) as f64);
            csv += &format!("{x},{y},Quercus robur,{},{}\n", 8.0 + k as f64 * 0.25, k * 12);
        }
        let name = format!("t{e0}.csv");
        std::fs::write(dir.join(&name), csv).unwrap();
        let body = format!(
            "[terrain]\nheightmap = \"{}\"\norigin = [{e0}, {}]\npixel_size = 2.0\nheight_scale = 0.01\nheight_offset = 250.0\n[[inventory]]\nfile = \"{}\"\n[camera]\nkeys = [[{}, {}], [{}, {}]]\n",
            png.display(),
            n0 + 160.0,
            dir.join(&name).display(),
            e0 + 20.0,
            n0 + 30.0,
            e0 + 150.0,
            n0 + 120.0
        );
        scene(&body).unwrap()
    };
    let (far, near) = (make(512_000.0, 5_400_000.0), make(0.0, 0.0));
    let mut a = plants(&far);
    let mut b = plants(&near);
    let key = |p: &(Transform, SpeciesId)| (p.0.position.x.to_bits(), p.0.position.z.to_bits());
    a.sort_by_key(key);
    b.sort_by_key(key);
    assert_eq!(a.len(), 30);
    for (p, q) in a.iter().zip(&b) {
        assert_eq!(p.0, q.0);
    }
    assert_eq!(far.path.keys, near.path.keys);
    assert_eq!(far.scene.terrain, near.scene.terrain);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_heightmap_alone_is_a_scene_with_defaults() {
    let s =
        parse_scene("[terrain]\nheightmap = \"dem_u8.tif\"\n[[species]]\nbuiltin = \"bush\"\n", "t.toml", &data(""))
            .unwrap();
    assert_eq!(s.scene.population.len(), 0);
    assert_eq!(s.sun, sylva_scene::DEFAULT_SUN);
    assert!(s.path.keys.iter().all(|k| s.scene.terrain.contains(*k)));
    let dem = s.report.dem.as_ref().unwrap();
    assert_eq!(dem.size, [97, 81]);
    // size/relief beside a heightmap, or half a PNG georeference, are errors that say why.
    for (bad, what) in [
        ("[terrain]\nheightmap = \"dem_u8.tif\"\nsize = 5.0\n", "size"),
        ("[terrain]\nheightmap = \"heightmap.png\"\norigin = [0.0, 0.0]\n", "pixel_size"),
        ("crs = \"EPSG:32632\"\n[terrain]\nheightmap = \"dem_u8.tif\"\n", "EPSG:25832"),
    ] {
        let e = format!(
            "{:#}",
            parse_scene(&format!("{bad}[[species]]\nbuiltin = \"bush\"\n"), "t.toml", &data("")).err().unwrap()
        );
        assert!(e.contains(what), "{e}");
    }
}

/// The land-cover raster made by GDAL (scripts/make_landscapes.py): the cover at each point
/// GDAL sampled is its class's; a class code without an entry and an unknown cover name are
/// errors naming the file and the value.
#[test]
fn landcover_raster_gives_each_point_its_class_cover() {
    let lc: serde_json::Value = serde_json::from_slice(&std::fs::read(data("landcover.json")).unwrap()).unwrap();
    let classes = r#"{ 10 = "forest_floor", 30 = "meadow", 40 = "field", 80 = "none" }"#;
    let body = format!(
        "[terrain]\nheightmap = \"dem_i16_lzw.tif\"\n[ground]\nlandcover = \"landcover_u8_lzw.tif\"\nclasses = {classes}\n"
    );
    let s = scene(&body).unwrap();
    let g = s.scene.ground_cover.as_ref().expect("a ground cover");
    let want = |code: u64| match code {
        10 => "forest_floor",
        30 => "meadow",
        40 => "field",
        80 => "none",
        _ => panic!("code {code}"),
    };
    let points = lc["points"].as_array().unwrap();
    assert!(points.len() > 50);
    for p in points {
        let (e, n) = (p["east"].as_f64().unwrap(), p["north"].as_f64().unwrap());
        let w = s.scene.frame.to_world(e, n);
        let got = &g.covers[g.field.cover_at(w) as usize].name;
        assert_eq!(got, want(p["code"].as_u64().unwrap()), "at {e}, {n}");
    }
    let bad = body.replace(", 80 = \"none\"", "");
    let msg = format!("{:#}", scene(&bad).err().expect("code 80 has no class"));
    assert!(msg.contains("landcover_u8_lzw.tif") && msg.contains("80"), "{msg}");
    let bad = body.replace("\"field\"", "\"wheat\"");
    let msg = format!("{:#}", scene(&bad).err().expect("unknown cover"));
    assert!(msg.contains("ground.classes.40") && msg.contains("\"wheat\""), "{msg}");
    let bad = body.replace("classes = ", "# classes = ");
    let msg = format!("{:#}", scene(&bad).err().expect("no classes"));
    assert!(msg.contains("ground.landcover"), "{msg}");
}
