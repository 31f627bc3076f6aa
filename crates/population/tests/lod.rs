//! Level-of-detail selection: representations by projected size, prefix counts that grow
//! continuously, hysteresis, and far cells that cover every visible plant they replace.

use glam::{Vec2, Vec3};
use sylva_population::{
    COVERAGE_BINS, Camera, CasterLight, CullMode, FrameDraws, Lod, LodSettings, LodSpecies, PlantIndex, Population,
    PrefixCounts, Representation, SpeciesId, SpeciesInfo, Terrain, Transform,
};

fn tree() -> SpeciesInfo {
    SpeciesInfo {
        name: "tree".into(),
        sphere_center: Vec3::new(0.0, 5.0, 0.0),
        sphere_radius: 5.0,
        weight: 1.0,
        scale_range: (1.0, 1.0),
        form: Default::default(),
    }
}

fn one_plant() -> (Population, PlantIndex) {
    let mut pop = Population::new(vec![tree()]);
    pop.plant(
        SpeciesId(0),
        Transform { position: Vec3::ZERO, yaw: 0.0, scale: 1.0, shape: sylva_population::Shape::UNIFORM },
    )
    .unwrap();
    let index = PlantIndex::build(&pop);
    (pop, index)
}

fn cam_at(z: f32) -> Camera {
    Camera {
        eye: Vec3::new(0.0, 5.0, z),
        target: Vec3::new(0.0, 5.0, 0.0),
        fov_y_deg: 60.0,
        aspect: 1.5,
        near: 0.1,
        far: 2000.0,
    }
}

fn only(d: &FrameDraws) -> (Representation, sylva_population::Instance) {
    for r in Representation::ALL {
        if let Some(i) = d.species[0].list(r).first() {
            return (r, *i);
        }
    }
    panic!("plant not drawn");
}

#[test]
fn representation_and_counts_follow_distance() {
    let (pop, index) = one_plant();
    let sp = LodSpecies::new(8000, 1000, 300, 0.1);
    let settings = LodSettings { cell_distance: 1e9, hysteresis: 0.0, ..Default::default() };
    let mut lod = Lod::new(vec![sp], settings, &index, 1, 32.0);
    let mut d = FrameDraws::default();
    let mut last_rep = Representation::Points;
    let mut last_count = 0;
    for k in 0..200 {
        let z = 1000.0 * 0.975f32.powi(k) + 6.0;
        lod.select(&pop, &index, &cam_at(z), &mut d);
        let (rep, inst) = only(&d);
        assert!(rep <= last_rep, "representation got coarser while approaching: {rep:?} after {last_rep:?}");
        if rep != Representation::Polygons {
            assert!(inst.counts.organ_points >= last_count, "fewer points while approaching");
            assert!(inst.counts.organ_points <= 8000);
            let want = (8000.0 / inst.counts.organ_points as f32).sqrt();
            assert!((inst.point_scale - want).abs() < 1e-4);
            last_count = inst.counts.organ_points;
        }
        last_rep = rep;
    }
    assert_eq!(last_rep, Representation::Polygons);
}

#[test]
fn hysteresis_keeps_the_representation_near_a_bound() {
    let (pop, index) = one_plant();
    let sp = LodSpecies::new(8000, 1000, 300, 0.1);
    let mut lod = Lod::new(vec![sp], LodSettings { cell_distance: 1e9, ..Default::default() }, &index, 1, 32.0);
    let mut d = FrameDraws::default();
    // Find the distance where the representation changes from Mixed to Polygons.
    let mut z = 200.0;
    lod.select(&pop, &index, &cam_at(z), &mut d);
    let start = only(&d).0;
    while only(&d).0 == start {
        z *= 0.99;
        lod.select(&pop, &index, &cam_at(z), &mut d);
    }
    let switched = only(&d).0;
    // Backing off by 2 % does not switch back.
    lod.select(&pop, &index, &cam_at(z * 1.02), &mut d);
    assert_eq!(only(&d).0, switched, "flipped back within the hysteresis band");
    lod.select(&pop, &index, &cam_at(z * 1.6), &mut d);
    assert_ne!(only(&d).0, switched);
}

#[test]
fn far_cells_cover_the_plants_they_replace() {
    let terrain = Terrain::hills(1500.0, 5.0, 4, Vec2::ZERO);
    let info = SpeciesInfo {
        name: "s".into(),
        sphere_center: Vec3::new(0.0, 4.0, 0.0),
        sphere_radius: 5.0,
        weight: 1.0,
        scale_range: (0.8, 1.2),
        form: Default::default(),
    };
    let mut pop = Population::new(vec![info]);
    pop.scatter(&terrain, 60_000, 0.0, 8).unwrap();
    let index = PlantIndex::build(&pop);
    let mut lod =
        Lod::new(vec![LodSpecies::new(4000, 500, 200, 0.1)], LodSettings::default(), &index, index.len() as u32, 32.0);
    let cam = Camera {
        eye: Vec3::new(0.0, terrain.height(0.0, 0.0) + 1.7, 0.0),
        target: Vec3::new(30.0, 2.0, -100.0),
        fov_y_deg: 60.0,
        aspect: 1.78,
        near: 0.1,
        far: 600.0,
    };
    let mut d = FrameDraws::default();
    lod.select(&pop, &index, &cam, &mut d);
    assert!(!d.cells.is_empty() && d.instances() > 0);
    let mut covered: std::collections::HashSet<hecs::Entity> = std::collections::HashSet::new();
    for c in &d.cells {
        covered.extend(lod.cells.members(c.cell).iter().map(|&s| index.entity(s)));
        assert!(c.count >= 1 && c.point_scale >= 1.0);
    }
    let drawn = d.instances();
    let mut all = Vec::new();
    index.cull(&cam.frustum(), &mut all);
    // Every visible plant is drawn as an instance or through its cell.
    let mut brute = FrameDraws::default();
    lod.select_with(&pop, &index, &cam, &mut brute, CullMode::BruteParallel);
    assert_eq!(brute.instances(), all.len());
    let instances: std::collections::HashSet<[u32; 3]> = d.species[0]
        .polygons
        .iter()
        .chain(&d.species[0].mixed)
        .chain(&d.species[0].lines_points)
        .chain(&d.species[0].points)
        .map(|i| i.sphere.center.to_array().map(f32::to_bits))
        .collect();
    let mut missing = 0;
    for &slot in &all {
        let s = index.sphere(slot);
        let key = s.truncate().to_array().map(f32::to_bits);
        if !instances.contains(&key) && !covered.contains(&index.entity(slot)) {
            if missing < 5 {
                let c = lod.cells.cell_of_slot(slot);
                let cs = lod.cells.sphere(c);
                eprintln!(
                    "missing slot {slot} at {:?} cell {c} sphere {cs:?} dist {} in-cell-frustum {}",
                    s,
                    s.truncate().distance(cam.eye),
                    cam.frustum().intersects_sphere(cs.truncate(), cs.w)
                );
            }
            missing += 1;
        }
    }
    assert_eq!(missing, 0, "{missing} visible plants are neither instances nor in a drawn cell");
    assert!(drawn < all.len(), "cells replaced no plant");
}

/// A plant planted into a cell that had none gives the cell its sphere (a zero sphere would
/// never be drawn or culled right).
#[test]
fn planting_into_an_empty_cell_sets_its_sphere() {
    let mut pop = Population::new(vec![tree()]);
    for x in [0.0, 100.0] {
        pop.plant(
            SpeciesId(0),
            Transform {
                position: Vec3::new(x, 0.0, 0.0),
                yaw: 0.0,
                scale: 1.0,
                shape: sylva_population::Shape::UNIFORM,
            },
        )
        .unwrap();
    }
    let mut index = PlantIndex::build(&pop);
    let mut cells = sylva_population::Cells::build(&index, index.len() as u32, 32.0);
    let t = Transform {
        position: Vec3::new(50.0, 0.0, 0.0),
        yaw: 0.0,
        scale: 1.0,
        shape: sylva_population::Shape::UNIFORM,
    };
    index.plant(&mut pop, SpeciesId(0), t).unwrap();
    let slot = index.len() as u32 - 1;
    let cell = cells.cell_of_slot(slot);
    assert_eq!(cell, u32::MAX, "not in a cell before insert");
    cells.insert(&index, slot);
    let cell = cells.cell_of_slot(slot);
    assert_eq!(cells.members(cell), &[slot]);
    let sphere = cells.sphere(cell);
    assert_eq!(sphere, index.sphere(slot), "the cell's sphere is the plant's");
    assert!(sphere.w > 0.0);
    // A second plant grows it to hold both.
    let t2 = Transform {
        position: Vec3::new(52.0, 0.0, 3.0),
        yaw: 0.0,
        scale: 1.0,
        shape: sylva_population::Shape::UNIFORM,
    };
    index.plant(&mut pop, SpeciesId(0), t2).unwrap();
    let slot2 = index.len() as u32 - 1;
    cells.insert(&index, slot2);
    let grown = cells.sphere(cell);
    for s in [slot, slot2] {
        let p = index.sphere(s);
        assert!(grown.truncate().distance(p.truncate()) + p.w <= grown.w + 1e-4);
    }
}

/// Plants a trillion metres apart make a clamped grid, not an overflow or an index out of
/// bounds.
#[test]
fn cells_of_far_flung_plants_do_not_overflow() {
    let mut pop = Population::new(vec![tree()]);
    for x in [0.0, 1.0e12, -1.0e12] {
        pop.plant(
            SpeciesId(0),
            Transform { position: Vec3::new(x, 0.0, x), yaw: 0.0, scale: 1.0, shape: sylva_population::Shape::UNIFORM },
        )
        .unwrap();
    }
    let index = PlantIndex::build(&pop);
    let cells = sylva_population::Cells::build(&index, index.len() as u32, 32.0);
    assert!(cells.len() <= 4096 * 4096);
    for s in 0..3 {
        assert!((cells.cell_of_slot(s) as usize) < cells.len());
    }
}

/// A plant count no machine holds is an error from `scatter`, not an allocation abort.
#[test]
fn an_impossible_plant_count_is_an_error() {
    let mut pop = Population::new(vec![tree()]);
    let terrain = Terrain::hills(100.0, 0.0, 1, Vec2::ZERO);
    let e = pop.scatter(&terrain, usize::MAX / 4, 1.0, 1).unwrap_err();
    assert!(e.to_string().contains("do not fit in memory"), "{e}");
}

fn caster(lod: &mut Lod, pop: &Population, index: &PlantIndex, eye: Vec3, to_sun: Vec3, margin: f32) -> Representation {
    caster_draw(lod, pop, index, eye, to_sun, margin, 0.0).0
}

fn caster_draw(
    lod: &mut Lod,
    pop: &Population,
    index: &PlantIndex,
    eye: Vec3,
    to_sun: Vec3,
    margin: f32,
    texel: f32,
) -> (Representation, PrefixCounts) {
    let cam = Camera { eye, target: eye + Vec3::new(0.0, 0.0, -1.0), ..cam_at(0.0) };
    let mut d = FrameDraws::default();
    let light = Camera { eye: Vec3::new(0.0, 1000.0, 1000.0), target: Vec3::ZERO, fov_y_deg: 90.0, far: 5000.0, ..cam };
    let volume = light.frustum();
    lod.select_casters(
        pop,
        index,
        &CasterLight {
            volume: &volume,
            to_sun,
            eye_margin: margin,
            nearest: 0.0,
            texel,
            shape_texel: 0.0,
            projector: None,
            max_points: 0,
            occlusion_bins: (COVERAGE_BINS, COVERAGE_BINS),
        },
        &cam,
        &mut d,
    );
    let (rep, inst) = only(&d);
    (rep, inst.counts)
}

/// A map's texels bound a caster's points: a crown a few texels across gets no more points
/// than a plant as many pixels across on screen, however near its shadow is seen; a fine
/// map leaves the view's choice alone.
#[test]
fn caster_points_are_no_denser_than_the_map_resolves() {
    let (pop, index) = one_plant();
    let sp = LodSpecies::new(8000, 1000, 300, 0.1);
    let mut lod = Lod::new(vec![sp], LodSettings::default(), &index, 1, 32.0);
    let (to_sun, eye) = (Vec3::Y, Vec3::new(0.0, 1.7, 70.0));
    let (rep, free) = caster_draw(&mut lod, &pop, &index, eye, to_sun, 0.0, 0.0);
    assert!(rep > Representation::Polygons, "{rep:?}");
    let (_, fine) = caster_draw(&mut lod, &pop, &index, eye, to_sun, 0.0, 0.001);
    assert_eq!(fine, free);
    let (_, coarse) = caster_draw(&mut lod, &pop, &index, eye, to_sun, 0.0, 2.0);
    assert!(coarse.organ_points * 4 < free.organ_points, "{coarse:?} against {free:?}");
}

/// In a crowded map a caster's representation follows what the map resolves as well as the
/// view: a near plant whose shadow the walker sees close up keeps its polygons in a fine
/// map, and casts its points (no leaf shape to keep) where a leaf spans a texel or less;
/// without `shape_texel` (a lone plant's map) the view alone decides.
#[test]
fn crowded_casters_are_no_finer_than_the_map_shows_their_leaves() {
    let (pop, index) = one_plant();
    let sp = LodSpecies::new(8000, 1000, 300, 0.1);
    let mut lod = Lod::new(vec![sp], LodSettings::default(), &index, 1, 32.0);
    let eye = Vec3::new(0.0, 1.7, 12.0);
    let cam = Camera { eye, target: eye + Vec3::new(0.0, 0.0, -1.0), ..cam_at(0.0) };
    let light = Camera { eye: Vec3::new(0.0, 1000.0, 1000.0), target: Vec3::ZERO, fov_y_deg: 90.0, far: 5000.0, ..cam };
    let volume = light.frustum();
    let mut rep = |shape_texel: f32| {
        let mut d = FrameDraws::default();
        let light = CasterLight { texel: shape_texel, shape_texel, ..CasterLight::new(&volume, Vec3::Y) };
        lod.select_casters(&pop, &index, &light, &cam, &mut d);
        only(&d).0
    };
    assert_eq!(rep(0.0), Representation::Polygons);
    // 1 cm texels: a 10 cm leaf spans ten, its shape shows.
    assert_eq!(rep(0.01), Representation::Polygons);
    // 10 cm texels: one texel a leaf; 50 cm: a fifth.
    assert!(rep(0.1) > Representation::Polygons, "{:?}", rep(0.1));
    assert_eq!(rep(0.5), Representation::Points);
}

/// The margin makes a caster's representation finer, not its point count: the density is
/// the camera eye's.
#[test]
fn a_margin_keeps_the_point_count_of_the_camera_eye() {
    let (pop, index) = one_plant();
    let sp = LodSpecies::new(8000, 1000, 300, 0.1);
    let mut lod = Lod::new(vec![sp], LodSettings::default(), &index, 1, 32.0);
    let (to_sun, eye) = (Vec3::Y, Vec3::new(0.0, 1.7, 160.0));
    let (rep, free) = caster_draw(&mut lod, &pop, &index, eye, to_sun, 0.0, 0.0);
    let (rep_m, margin) = caster_draw(&mut lod, &pop, &index, eye, to_sun, 20.0, 0.0);
    assert!(rep > Representation::Polygons && rep_m > Representation::Polygons, "{rep:?}, {rep_m:?}");
    assert_eq!(margin.organ_points, free.organ_points);
    // Near enough for the margin to reach polygons: polygons.
    let near = Vec3::new(0.0, 1.7, 30.0);
    assert!(caster(&mut lod, &pop, &index, near, to_sun, 25.0) < caster(&mut lod, &pop, &index, near, to_sun, 0.0));
}

#[test]
fn a_far_tree_whose_shadow_reaches_the_eye_casts_with_polygons() {
    let (pop, index) = one_plant();
    let sp = LodSpecies::new(8000, 1000, 300, 0.1);
    let mut lod = Lod::new(vec![sp], LodSettings::default(), &index, 1, 32.0);
    // Sun low in the north (−Z), 20° up: the 10 m crown's shadow runs ~37 m south (+Z).
    let to_sun = Vec3::new(0.0, 20f32.to_radians().sin(), -(20f32.to_radians().cos()));
    let south = Vec3::new(0.0, 1.7, 30.0);
    let north = Vec3::new(0.0, 1.7, -30.0);
    // Standing in its shadow, 30 m away: polygons; as far on the sunny side: coarser.
    assert_eq!(caster(&mut lod, &pop, &index, south, to_sun, 0.0), Representation::Polygons);
    assert!(caster(&mut lod, &pop, &index, north, to_sun, 0.0) > Representation::Polygons);
    // A sun overhead casts no long shadow: the south eye sees it as the north one does.
    let (n, s) =
        (caster(&mut lod, &pop, &index, north, Vec3::Y, 0.0), caster(&mut lod, &pop, &index, south, Vec3::Y, 0.0));
    assert_eq!(n, s);
}

#[test]
fn casters_with_a_margin_are_as_fine_as_any_eye_within_it_needs() {
    let (pop, index) = one_plant();
    let sp = LodSpecies::new(8000, 1000, 300, 0.1);
    let mut lod = Lod::new(vec![sp], LodSettings::default(), &index, 1, 32.0);
    let to_sun = Vec3::new(0.3, 0.5, 0.2).normalize();
    let margin = 12.0;
    for k in 0..40 {
        let eye = Vec3::new(5.0, 1.7, 20.0 + k as f32 * 4.0);
        let cached = caster(&mut lod, &pop, &index, eye, to_sun, margin);
        for (dx, dz) in [(0.0, -1.0), (0.0, 1.0), (1.0, 0.0), (-0.7, -0.7)] {
            let moved = eye + Vec3::new(dx, 0.0, dz) * margin;
            let per_frame = caster(&mut lod, &pop, &index, moved, to_sun, 0.0);
            assert!(cached <= per_frame, "eye {eye}: {cached:?} with the margin, {per_frame:?} from {moved}");
        }
    }
}

/// A crowded light volume holds its casters to the map's point budget: every caster is
/// still drawn, each with the same share of its points, larger; an unlimited map keeps
/// the counts the LOD chose.
#[test]
fn a_caster_budget_thins_a_crowded_map_without_dropping_a_caster() {
    let mut pop = Population::new(vec![tree()]);
    for k in 0..400 {
        let position = Vec3::new((k % 20) as f32 * 6.0 - 60.0, 0.0, -((k / 20) as f32) * 6.0 - 20.0);
        pop.plant(SpeciesId(0), Transform { position, yaw: 0.0, scale: 1.0, shape: sylva_population::Shape::UNIFORM })
            .unwrap();
    }
    let index = PlantIndex::build(&pop);
    let sp = LodSpecies::new(8000, 1000, 300, 0.1);
    let mut lod = Lod::new(vec![sp], LodSettings::default(), &index, 1, 32.0);
    let cam = Camera { eye: Vec3::new(0.0, 1.7, 0.0), target: Vec3::new(0.0, 1.7, -1.0), ..cam_at(0.0) };
    let light = Camera { eye: Vec3::new(0.0, 1000.0, 1000.0), target: Vec3::ZERO, fov_y_deg: 90.0, far: 5000.0, ..cam };
    let volume = light.frustum();
    let mut draw = |max_points| {
        let light = CasterLight { max_points, ..CasterLight::new(&volume, Vec3::Y) };
        let mut d = FrameDraws::default();
        lod.select_casters(&pop, &index, &light, &cam, &mut d);
        d
    };
    let free = draw(0);
    assert_eq!(free.thinned, None);
    let total = free.points();
    assert!(total > 40_000, "{total}");
    let budget = total / 5;
    let thin = draw(budget);
    let share = thin.thinned.expect("over budget");
    assert!((share - 0.2).abs() < 1e-3, "{share}");
    assert!(thin.points() <= budget + 2 * 400, "{} against {budget}", thin.points());
    let (a, b) = (&free.species[0], &thin.species[0]);
    assert_eq!(a.len(), b.len(), "every caster kept");
    for r in Representation::ALL {
        for (x, y) in a.list(r).iter().zip(b.list(r)) {
            assert_eq!(x.transform.position, y.transform.position);
            assert!(y.counts.organ_points <= x.counts.organ_points);
            if y.counts.organ_points > 0 && y.counts.organ_points < x.counts.organ_points {
                let grown = y.point_scale / x.point_scale;
                let want = (x.counts.organ_points as f32 / y.counts.organ_points as f32).sqrt();
                assert!((grown - want).abs() < 1e-4, "{grown} against {want}");
            }
        }
    }
}
