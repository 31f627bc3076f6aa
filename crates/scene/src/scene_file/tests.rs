//! Scene-file errors name their field (the wind's too); survey-offset models are placed by their base; a
//! date gives the sun of the scene's place.

use std::path::{Path, PathBuf};

use super::load_scene_file;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const GOOD: &str = r#"
seed = 3
plants = 50
[terrain]
size = 120.0
relief = 3.0
[sun]
azimuth = 200.0
elevation = 25.0
[[species]]
builtin = "bush"
density = 1.0
scale = [0.8, 1.2]
falloff = "sqrt"
"#;

#[test]
fn errors_name_the_field() {
    let dir = std::env::temp_dir().join(format!("sylva-scene-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ok = write(&dir, "ok.toml", GOOD);
    let s = load_scene_file(&ok).unwrap();
    assert_eq!(s.scene.population.len(), 50);
    let with = write(&dir, "shadows.toml", &(GOOD.to_string() + "[shadows]\ncascades = 3\nmax_distance = 400.0\n"));
    let sh = load_scene_file(&with).unwrap().shadows;
    assert_eq!((sh.cascades, sh.max_distance, sh.first_far), (Some(3), Some(400.0), None));
    assert_eq!(s.air, super::Air::default());
    let hazy = write(&dir, "air.toml", &(GOOD.to_string() + "[atmosphere]\nvisibility = 12.5\nground_albedo = 0.3\n"));
    let air = load_scene_file(&hazy).unwrap().air;
    assert_eq!((air.enabled, air.visibility_km, air.turbidity, air.ground_albedo), (true, Some(12.5), None, Some(0.3)));
    let off = write(&dir, "off.toml", &(GOOD.to_string() + "[atmosphere]\nenabled = false\n"));
    assert!(!load_scene_file(&off).unwrap().air.enabled);
    assert!(s.wind.is_calm());
    let windy = write(&dir, "wind.toml", &(GOOD.to_string() + "[wind]\nspeed = 4.0\ndirection = 270\n"));
    let w = load_scene_file(&windy).unwrap().wind;
    assert_eq!((w.speed, w.direction_deg, w.gustiness), (4.0, 270.0, 0.5));
    let cases = [
        (GOOD.replace("relief = 3.0", "relief = 3.0\nhills = 2"), "hills"),
        (GOOD.replace("size = 120.0", "size = nan"), "terrain.size"),
        (GOOD.replace("size = 120.0", "size = -5.0"), "terrain.size"),
        (GOOD.replace("density = 1.0", "density = 0.0"), "species[0].density"),
        (GOOD.replace("elevation = 25.0", "elevation = inf"), "sun.elevation"),
        (GOOD.replace("builtin = \"bush\"", "model = \"missing.glb\""), "species[0].model"),
        (GOOD.replace("builtin = \"bush\"", "builtin = \"baobab\""), "species[0].builtin"),
        (GOOD.replace("falloff = \"sqrt\"", "falloff = \"cubic\""), "falloff"),
        (GOOD.replace("scale = [0.8, 1.2]", "scale = [1.2, 0.8]"), "species[0].scale"),
        // Extra elements, silent clamps, absurd heights and sizes.
        (GOOD.replace("scale = [0.8, 1.2]", "scale = [0.8, 1.2, 3.0]"), "species[0].scale"),
        (GOOD.to_string() + "[camera]\nkeys = [[0.0, 0.0, 5.0]]\n", "camera.keys[0]"),
        (GOOD.to_string() + "[cells]\nsize = 0.001\n", "cells.size"),
        (GOOD.replace("relief = 3.0", "relief = 1e9"), "terrain.relief"),
        (GOOD.to_string() + "[camera]\neye_height = 1e9\nkeys = [[0.0, 0.0]]\n", "camera.eye_height"),
        (GOOD.replace("scale = [0.8, 1.2]", "scale = [1e12, 1e12]"), "species[0].scale"),
        (GOOD.to_string() + "[shadows]\ncascades = 6\n", "shadows.cascades"),
        (GOOD.to_string() + "[shadows]\noverlap = 0.9\n", "shadows.overlap"),
        (GOOD.to_string() + "[shadows]\nfirst_far = 50.0\nmax_distance = 20.0\n", "shadows.max_distance"),
        (GOOD.to_string() + "[shadows]\nmap_size = 100000\n", "shadows.map_size"),
        (GOOD.to_string() + "[atmosphere]\nvisibility = 20.0\nturbidity = 0.1\n", "atmosphere"),
        (GOOD.to_string() + "[atmosphere]\nvisibility = 0.0\n", "atmosphere.visibility"),
        (GOOD.to_string() + "[atmosphere]\nturbidity = -1.0\n", "atmosphere.turbidity"),
        (GOOD.to_string() + "[atmosphere]\nground_albedo = 1.5\n", "atmosphere.ground_albedo"),
        (GOOD.to_string() + "[atmosphere]\nhaze = 1.0\n", "haze"),
        (GOOD.to_string() + "[shadows]\nfirst_far = nan\n", "shadows.first_far"),
        (GOOD.to_string() + "[wind]\nspeed = 40.0\n", "wind.speed"),
        (GOOD.to_string() + "[wind]\nspeed = -1.0\n", "wind.speed"),
        (GOOD.to_string() + "[wind]\nspeed = 3.0\ndirection = nan\n", "wind.direction"),
        (GOOD.to_string() + "[wind]\nspeed = 3.0\ngustiness = 2.0\n", "wind.gustiness"),
        (GOOD.to_string() + "[wind]\ndirection = 90.0\n", "speed"),
    ];
    for (text, field) in cases {
        let p = write(&dir, "bad.toml", &text);
        let e = format!("{:#}", load_scene_file(&p).err().unwrap_or_else(|| panic!("accepted bad {field}")));
        assert!(e.contains(field) && e.contains("bad.toml"), "error `{e}` does not name {field}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A model exported 5,000 km from its origin (survey coordinates) is placed by its base:
/// its plants stand on the terrain, not 5e6 m away.
#[test]
fn survey_offset_models_are_placed_by_their_base() {
    let dir = std::env::temp_dir().join(format!("sylva-survey-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mut model, _) = sylva_plants::species::recipe("bush").unwrap().build().unwrap();
    for p in model.primitives.iter_mut().flat_map(|p| p.positions.iter_mut()) {
        p[0] += 5.0e6;
        p[2] -= 3.0e6;
    }
    sylva_plants::gltf_io::write_glb(&model, &dir.join("far.glb")).unwrap();
    let text = GOOD.replace("builtin = \"bush\"", "model = \"far.glb\"");
    let s = load_scene_file(&write(&dir, "survey.toml", &text)).unwrap();
    let b = s.scene.species[0].model.bounding_sphere();
    assert!(b.center.iter().all(|c| c.abs() < 10.0), "{:?}", b.center);
    let mut q = s.scene.population.world.query::<&sylva_population::WorldSphere>();
    for w in q.iter() {
        assert!(s.scene.terrain.contains(glam::Vec2::new(w.center.x, w.center.z)), "{:?}", w.center);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ground_covers_are_named_checked_and_placed() {
    let dir = std::env::temp_dir().join(format!("sylva-cover-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let with = |extra: &str| GOOD.to_string() + extra;
    // No [ground]: bare ground, as before.
    assert!(load_scene_file(&write(&dir, "bare.toml", GOOD)).unwrap().scene.ground_cover.is_none());
    let own = with(
        "[ground]\ncover = \"sward\"\n[[cover]]\nname = \"sward\"\nbase = \"lawn\"\ndensity = 800.0\nheight = [0.1, 0.2]\nbase_color = [20, 40, 10]\n",
    );
    let g = load_scene_file(&write(&dir, "own.toml", &own)).unwrap().scene.ground_cover.unwrap();
    assert_eq!(g.covers.len(), 2);
    let sward = &g.covers[1];
    assert_eq!((sward.name.as_str(), sward.density, sward.height), ("sward", 800.0, (0.1, 0.2)));
    assert_eq!(g.field.cover_at(glam::Vec2::new(3.0, -7.0)), 1);
    let cases = [
        (with("[ground]\ncover = \"moss\"\n"), "ground.cover", "\"moss\""),
        (with("[[cover]]\nname = \"x\"\ndensity = 0.0\n[ground]\ncover = \"x\"\n"), "cover[0]", "density"),
        (with("[[cover]]\nname = \"lawn\"\n"), "cover[0].name", "\"lawn\""),
        (with("[[cover]]\nname = \"y\"\nbase = \"moss\"\n"), "cover[0].base", "\"moss\""),
        (with("[[cover]]\nname = \"y\"\ntip_color = [300, 0, 0]\n"), "cover[0].tip_color", "300"),
        (
            with("[ground]\ncover = \"meadow\"\n[camera]\nkeys = [[0.0, 0.0], [10.0, 0.0]]\npath_cover = \"gravel\"\n"),
            "camera.path_cover",
            "\"gravel\"",
        ),
    ];
    for (k, (text, field, value)) in cases.iter().enumerate() {
        let p = write(&dir, &format!("bad{k}.toml"), text);
        let msg = format!("{:#}", load_scene_file(&p).err().unwrap_or_else(|| panic!("case {k} loaded")));
        assert!(
            msg.contains(field) && msg.contains(value) && msg.contains(&p.display().to_string()),
            "case {k}: {msg}"
        );
    }
    // A mown strip along the walk: lawn on the path, meadow a few metres off it.
    let strip = with(
        "[ground]\ncover = \"meadow\"\n[camera]\nkeys = [[-40.0, 0.0], [40.0, 0.0]]\nclosed = false\npath_cover = \"lawn\"\npath_cover_width = 2.0\n",
    );
    let l = load_scene_file(&write(&dir, "strip.toml", &strip)).unwrap();
    let g = l.scene.ground_cover.unwrap();
    let on = l.path.ground(0.5);
    let name = |p: glam::Vec2| g.covers[g.field.cover_at(p) as usize].name.clone();
    assert_eq!(name(on), "lawn");
    assert_eq!(name(on + glam::Vec2::new(0.0, 4.0)), "meadow");
}

/// `[sun] date` gives the sun of SPA at the scene's place, local to its zone; a date with
/// the two angles, a date without a zone or offset at a named place, and a bad zone are
/// errors naming their field.
#[test]
fn a_date_gives_the_sun_of_the_place() {
    use crate::solar::{Observer, sun_position, when};
    let dir = std::env::temp_dir().join(format!("sylva-scene-sun-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sun = "[sun]\nazimuth = 200.0\nelevation = 25.0\n";
    let dated = "[sun]\ndate = \"2026-06-21T17:00\"\ntimezone = \"Europe/Berlin\"\nlatitude = 52.5\nlongitude = 13.4\n";
    let s = load_scene_file(&write(&dir, "dated.toml", &GOOD.replace(sun, dated))).unwrap();
    let p = sun_position(when::unix_utc(2026, 6, 21, 15, 0, 0.0).unwrap(), &Observer::at(52.5, 13.4));
    assert!((s.sun.0 - p.azimuth as f32).abs() < 1e-4 && (s.sun.1 - p.elevation as f32).abs() < 1e-4, "{:?}", s.sun);
    assert_eq!(s.place.sun_at("2026-06-21T17:00", None).unwrap(), s.sun);
    // Without a place the built-in scene's (Konstanz, Europe/Berlin) is taken.
    let s =
        load_scene_file(&write(&dir, "noplace.toml", &GOOD.replace(sun, "[sun]\ndate = \"2026-06-21\"\n"))).unwrap();
    assert_eq!(s.place.source, super::PlaceSource::BuiltIn);
    let cases = [
        (dated.replace("[sun]\n", "[sun]\nazimuth = 10.0\n"), "sun: give a date"),
        (dated.replace("timezone = \"Europe/Berlin\"\n", ""), "no [sun] timezone"),
        (dated.replace("Europe/Berlin", "Mars/Olympus"), "sun.timezone"),
        (dated.replace("latitude = 52.5", "latitude = 95.0"), "sun.latitude"),
        (dated.replace("longitude = 13.4\n", ""), "latitude and longitude go together"),
        (dated.replace("2026-06-21T17:00", "2026-02-30"), "sun.date"),
    ];
    for (text, want) in cases {
        let e = format!("{:#}", load_scene_file(&write(&dir, "bad.toml", &GOOD.replace(sun, &text))).err().unwrap());
        assert!(e.contains(want), "{want}: {e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
