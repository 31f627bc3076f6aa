//! The far-field cache of a streamed scene: built from every streamed plant once, the same
//! whichever run builds it, kept while the scene, its sources and species are unchanged,
//! built again when one changes or the file is damaged, and drawn beyond the reach.

use std::path::{Path, PathBuf};

use glam::Vec3;
use sylva_frames::far_pack::{FarPack, open_or_build, pack_key, pack_path};
use sylva_frames::{Frames, FramesConfig, render_frame};
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::is_far_node;
use sylva_scene::{LoadedScene, StreamMode};

/// A scene whose GeoPackage inventory and stands stream by 16 m cells within 40 m, with a
/// far field to 1 km, in `dir` with its own copy of the DEM.
fn scene_in(dir: &Path, comment: &str) -> PathBuf {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    std::fs::create_dir_all(dir).unwrap();
    let dem = dir.join("dem.tif");
    if !dem.exists() {
        std::fs::copy(data.join("landscape/dem_i16_lzw.tif"), &dem).unwrap();
    }
    let scene = dir.join("far.toml");
    // The park fixture's scene with its sources named from here, cells of 16 m loaded within
    // 40 m and a far field to 1 km.
    let name = |f: &str| format!("{:?}", data.join("vector").join(f));
    let park = std::fs::read_to_string(data.join("vector/park_streamed.toml")).unwrap();
    let text = park
        .replace("\"../landscape/dem_i16_lzw.tif\"", "\"dem.tif\"")
        .replace("\"trees_25832.gpkg\"", &name("trees_25832.gpkg"))
        .replace("\"stands_25832.gpkg\"", &name("stands_25832.gpkg"));
    let text = format!("# {comment}\n{text}\n[stream]\ncell = 16.0\nreach = 40.0\nfar = 1000.0\n");
    std::fs::write(&scene, text).unwrap();
    scene
}

fn load(scene: &Path) -> LoadedScene {
    LoadedScene::load_with(Some(scene), 0, StreamMode::On).unwrap()
}

/// The cache's key as written in its header (bytes 16..48).
fn stored_key(scene: &Path) -> Vec<u8> {
    std::fs::read(pack_path(scene)).unwrap()[16..48].to_vec()
}

/// Every node's level, square and points (positions to the millimetre), in a fixed order.
fn contents(pack: &FarPack, field: &sylva_population::FarField) -> Vec<(u8, [i64; 4], Vec<[i64; 3]>)> {
    let mut out: Vec<_> = field
        .nodes()
        .iter()
        .enumerate()
        .map(|(k, n)| {
            let (o, pts) = pack.points(k).unwrap();
            let mm = |v: f32| (v * 1000.0).round() as i64;
            let mut p: Vec<[i64; 3]> =
                pts.iter().map(|p| Vec3::from(p.position) + o).map(|p| [mm(p.x), mm(p.y), mm(p.z)]).collect();
            p.sort_unstable();
            let (a, b) = n.footprint;
            (n.level, [mm(a.x), mm(a.y), mm(b.x), mm(b.y)], p)
        })
        .collect();
    out.sort();
    out
}

/// Built once from every streamed plant: the root holds them all, each node's points lie in
/// its box and its children's boxes in its own, and a second build (another folder, another
/// run of the threads) makes the same nodes and points.
#[test]
fn the_cache_holds_every_streamed_plant_the_same_whoever_builds_it() {
    let base = std::env::temp_dir().join(format!("sylva-far-same-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (a, b) = (scene_in(&base.join("a"), "a"), scene_in(&base.join("b"), "a"));
    let resident = LoadedScene::load_with(Some(&a), 0, StreamMode::Off).unwrap().scene.population.len();
    let (pack, field) = open_or_build(&a, &load(&a)).unwrap().expect("a far field");
    assert_eq!(pack.plants(), resident as u64, "the cache holds every plant the resident scene places");
    assert!(field.nodes().iter().any(|n| n.level >= 3), "a quadtree over the cells");
    for (k, n) in field.nodes().iter().enumerate() {
        let (o, pts) = pack.points(k).unwrap();
        assert!(!pts.is_empty() && pts.len() <= sylva_frames::far_pack::NODE_POINTS);
        for p in &pts {
            let w = Vec3::from(p.position) + o;
            let slack = (n.bounds.1 - n.bounds.0) / 65535.0 + 1e-3;
            assert!((n.bounds.0 - slack).cmple(w).all() && w.cmple(n.bounds.1 + slack).all(), "node {k}: {w}");
            assert!(p.size > 0.0 && p.size.is_finite());
        }
    }
    let (pack_b, field_b) = open_or_build(&b, &load(&b)).unwrap().unwrap();
    assert_eq!(contents(&pack, &field), contents(&pack_b, &field_b));
    std::fs::remove_dir_all(&base).ok();
}

/// Kept while nothing changed (a touched DEM with the same bytes included); built again when
/// the scene or a source's content changes.
#[test]
fn the_cache_is_built_again_when_the_scene_or_a_source_changes() {
    let dir = std::env::temp_dir().join(format!("sylva-far-stale-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scene = scene_in(&dir, "first");
    open_or_build(&scene, &load(&scene)).unwrap().unwrap();
    // A build puts a new file in place (a new inode); a kept cache is the same file.
    let inode = || std::os::unix::fs::MetadataExt::ino(&std::fs::metadata(pack_path(&scene)).unwrap());
    let (key, built) = (stored_key(&scene), inode());
    // Opened again: the same file.
    open_or_build(&scene, &load(&scene)).unwrap().unwrap();
    assert_eq!(inode(), built, "rebuilt unchanged");
    // The DEM touched, its bytes the same: hashed again, the same key, kept.
    let dem = dir.join("dem.tif");
    let later = std::time::SystemTime::now() + std::time::Duration::from_secs(5);
    std::fs::File::options().write(true).open(&dem).unwrap().set_modified(later).unwrap();
    open_or_build(&scene, &load(&scene)).unwrap().unwrap();
    assert_eq!(inode(), built, "rebuilt for a touch");
    let kept = std::fs::read(pack_path(&scene)).unwrap();
    assert_eq!(kept[16..48].to_vec(), key);
    // Its memo now holds the DEM's new time: the next start does not hash it again.
    let ns = later.duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos().to_string();
    assert!(kept.windows(ns.len()).any(|w| w == ns.as_bytes()), "the memo was not brought up to date");
    // The DEM's bytes changed (the same heights written tiled): a new key, built again.
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/landscape");
    std::fs::copy(data.join("dem_i16_lzw_tiled_predictor.tif"), &dem).unwrap();
    let loaded = load(&scene);
    let (new_key, _) = pack_key(&scene, &loaded, &[]).unwrap();
    assert_ne!(new_key.to_vec(), key);
    open_or_build(&scene, &loaded).unwrap().unwrap();
    assert_eq!(stored_key(&scene), new_key.to_vec());
    assert_ne!(inode(), built, "not rebuilt for new bytes");
    // The scene file changed: built again.
    let scene = scene_in(&dir, "second");
    open_or_build(&scene, &load(&scene)).unwrap().unwrap();
    assert_ne!(stored_key(&scene), new_key.to_vec());
    std::fs::remove_dir_all(&dir).ok();
}

/// A damaged cache (cut short, an index past the file, 2⁴⁰ nodes declared, garbage in the
/// index) is an error to `FarPack::open` and built again by a start, never a panic.
#[test]
fn a_damaged_cache_is_built_again() {
    let dir = std::env::temp_dir().join(format!("sylva-far-damaged-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scene = scene_in(&dir, "damaged");
    let loaded = load(&scene);
    open_or_build(&scene, &loaded).unwrap().unwrap();
    let path = pack_path(&scene);
    let good = std::fs::read(&path).unwrap();
    let (key, _) = pack_key(&scene, &loaded, &[]).unwrap();
    let nodes_at = 48;
    let index_at = u64::from_le_bytes(good[56..64].try_into().unwrap()) as usize;
    let mut cases: Vec<(&str, Vec<u8>)> = vec![("cut short", good[..good.len() / 2].to_vec())];
    let mut many = good.clone();
    many[nodes_at..nodes_at + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
    cases.push(("2^40 nodes", many));
    let mut past = good.clone();
    past[56..64].copy_from_slice(&(u64::MAX - 8).to_le_bytes());
    cases.push(("index past the end", past));
    let mut garbage = good.clone();
    for (k, b) in garbage[index_at..index_at + 64 * 4].iter_mut().enumerate() {
        *b = (k as u8).wrapping_mul(151).wrapping_add(7);
    }
    cases.push(("garbage in the index", garbage));
    for (what, bytes) in cases {
        std::fs::write(&path, &bytes).unwrap();
        let opened = FarPack::open(&path, &key);
        assert!(!matches!(opened, Ok(Some(_))), "{what}: a damaged cache opened");
        let (pack, _) = open_or_build(&scene, &loaded).unwrap().unwrap_or_else(|| panic!("{what}: no far field"));
        assert_eq!(pack.plants(), FarPack::open(&path, &key).unwrap().unwrap().plants(), "{what}");
        assert_eq!(std::fs::read(&path).unwrap().len(), good.len(), "{what}: built again whole");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A streamed view draws far-field nodes beyond the reach (none within it); off, none, and the
/// frame ends at the reach.
#[test]
fn the_far_field_is_drawn_beyond_the_reach() {
    let dir = std::env::temp_dir().join(format!("sylva-far-draw-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scene = scene_in(&dir, "draw");
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let mut images = Vec::new();
    for far in [true, false] {
        let mut loaded = load(&scene);
        let cfg = FramesConfig::new(320, 180).cell_size(loaded.cell_size);
        let mut frames = Frames::new(&gpu, &loaded.scene, &cfg).unwrap();
        let mut s = sylva_frames::stream::start_stream(&loaded, &mut frames, Some(&scene), far).unwrap().unwrap();
        assert_eq!(frames.far_field().is_some(), far);
        // From the terrain's south-west corner, 30 m up, across it.
        let (c, h) = (loaded.scene.terrain.center, loaded.scene.terrain.half_extent());
        let ground = loaded.scene.terrain.height(c.x - h.x + 5.0, c.y + h.y - 5.0);
        let cam = sylva_population::Camera {
            eye: Vec3::new(c.x - h.x + 5.0, ground + 30.0, c.y + h.y - 5.0),
            target: Vec3::new(c.x + h.x, ground, c.y - h.y),
            fov_y_deg: 50.0,
            aspect: 16.0 / 9.0,
            near: 0.3,
            far: 600.0,
        };
        let cam = sylva_frames::stream::stream_camera(&loaded, far, cam);
        s.fill(&mut frames, &mut loaded.scene.population, glam::Vec2::new(cam.eye.x, cam.eye.z)).unwrap();
        let settings = FrameSettings::daylight(cam, FrameSettings::sun_direction(200.0, 35.0));
        let (img, _) = render_frame(&gpu, &mut frames, &loaded.scene, &settings).unwrap();
        let far_cells: Vec<_> = frames.visible().cells.iter().filter(|c| is_far_node(c.cell)).collect();
        if far {
            assert!(far_cells.len() >= 4, "{} far-field nodes drawn", far_cells.len());
            let field = frames.far_field().unwrap();
            for c in &far_cells {
                let n = field.node(c.cell).unwrap();
                let p = glam::Vec2::new(cam.eye.x, cam.eye.z);
                let d = (n.footprint.0 - p).max(p - n.footprint.1).max(glam::Vec2::ZERO).length();
                assert!(d > 40.0, "a far-field node {d} m from the eye, within the reach");
            }
        } else {
            assert!(far_cells.is_empty());
        }
        images.push(img);
    }
    let flip = sylva::report::image_metrics::flip_mean(&images[0], &images[1]);
    eprintln!("FLIP {flip:.4} between the frames with and without the far field");
    assert!(flip > 0.01, "the far field changes nothing in the frame (FLIP {flip})");
    let side = sylva::report::image_metrics::side_by_side(&images[0], &images[1]);
    side.save(std::env::temp_dir().join("sylva-far-field-on-off.png")).ok();
    std::fs::remove_dir_all(&dir).ok();
}
