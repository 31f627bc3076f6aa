//! Occlusion by coverage: a plant behind a dense stand is left out of the view and of the
//! sun's casters, one beside it is drawn, a plant partly outside the frame gets the points
//! of its part inside, and with chunked leaf points draws only the chunks inside and not
//! hidden, at its whole density.

use glam::{Mat4, Vec3};
use sylva_population::{
    Camera, CasterLight, FrameDraws, Frustum, Instance, Lod, LodSettings, LodSpecies, PlantIndex, Population,
    Projector, Representation, Shape, SpeciesId, SpeciesInfo, Transform, all_chunks, chunk_points,
};

/// A 10 m tree: bole to 2 m, crown 4 m across, trunk 0.3 m thick.
fn tree(height: f32, width: f32) -> SpeciesInfo {
    SpeciesInfo {
        name: "tree".into(),
        sphere_center: Vec3::new(0.0, height * 0.5, 0.0),
        sphere_radius: height * 0.5 + 0.5,
        weight: 1.0,
        scale_range: (1.0, 1.0),
        form: sylva_population::Form {
            knee: height * 0.2,
            lo: Vec3::new(-width * 0.5, 0.0, -width * 0.5),
            hi: Vec3::new(width * 0.5, height, width * 0.5),
            reach: 0.1,
            fill: 1.0,
            trunk: 0.15,
        },
    }
}

fn plant(pop: &mut Population, s: u16, x: f32, z: f32) -> hecs::Entity {
    pop.plant(SpeciesId(s), Transform { position: Vec3::new(x, 0.0, z), yaw: 0.0, scale: 1.0, shape: Shape::UNIFORM })
        .unwrap()
}

fn camera(target: Vec3) -> Camera {
    Camera { eye: Vec3::new(0.0, 5.0, 0.0), target, fov_y_deg: 60.0, aspect: 1.5, near: 0.1, far: 2000.0 }
}

fn settings(occlusion: bool) -> LodSettings {
    LodSettings { cell_distance: 1e9, viewport_height: 180.0, occlusion, ..Default::default() }
}

/// Every drawn instance's position.
fn drawn(d: &FrameDraws) -> Vec<Vec3> {
    d.species
        .iter()
        .flat_map(|s| Representation::ALL.into_iter().flat_map(move |r| s.list(r)))
        .map(|i| i.transform.position)
        .collect()
}

#[test]
fn a_plant_behind_a_dense_stand_is_left_out_and_one_beside_it_drawn() {
    let mut pop = Population::new(vec![tree(10.0, 4.0)]);
    // Ten rows of 21 trees a metre apart, 20 to 29 m ahead: crowns and trunks overlap.
    for row in 0..10 {
        for k in -10..=10 {
            plant(&mut pop, 0, k as f32, -20.0 - row as f32);
        }
    }
    let behind = Vec3::new(0.0, 0.0, -100.0);
    let beside = Vec3::new(75.0, 0.0, -100.0);
    plant(&mut pop, 0, behind.x, behind.z);
    plant(&mut pop, 0, beside.x, beside.z);
    let index = PlantIndex::build(&pop);
    let sp = LodSpecies::new(4000, 500, 100, 0.1);
    let cam = camera(Vec3::new(0.0, 5.0, -100.0));
    for occlusion in [true, false] {
        let mut lod = Lod::new(vec![sp], settings(occlusion), &index, index.len() as u32, 32.0);
        let mut d = FrameDraws::default();
        lod.select(&pop, &index, &cam, &mut d);
        let seen = drawn(&d);
        assert!(seen.contains(&beside), "the plant beside the stand must be drawn");
        assert_eq!(seen.contains(&behind), !occlusion, "occlusion {occlusion}: the plant behind the stand");
        // The stand's first row is never hidden.
        assert!(seen.contains(&Vec3::new(0.0, 0.0, -20.0)));
        assert_eq!(d.hidden > 0, occlusion);
        assert_eq!(seen.len() + d.hidden, 212);
    }
}

#[test]
fn a_plant_partly_outside_the_frame_gets_the_points_of_its_part_inside() {
    let mut pop = Population::new(vec![tree(10.0, 4.0)]);
    plant(&mut pop, 0, 0.0, -40.0);
    let index = PlantIndex::build(&pop);
    let sp = LodSpecies::new(100_000, 500, 100, 0.1);
    // Looking at the plant, then turned so that it stands at the frame's edge.
    let centred = camera(Vec3::new(0.0, 5.0, -40.0));
    let edge = camera(Vec3::new(40.0 * (42f32.to_radians()).tan(), 5.0, -40.0));
    let count = |cam: &Camera, occlusion: bool| {
        let mut lod = Lod::new(vec![sp], settings(occlusion), &index, 1, 32.0);
        let mut d = FrameDraws::default();
        lod.select(&pop, &index, cam, &mut d);
        let i = d.species[0].points.first().or(d.species[0].lines_points.first()).expect("drawn with points");
        (i.counts.organ_points, i.point_scale)
    };
    let (full, _) = count(&centred, true);
    assert_eq!(full, count(&centred, false).0, "a plant wholly inside keeps its count");
    let (part, scale) = count(&edge, true);
    assert!(part * 10 < full * 9 && part * 2 + 2 >= full, "{part} of {full} points at the frame's edge");
    assert!((scale - (100_000.0 / part as f32).sqrt()).abs() < 1e-3, "larger points cover the same area");
    assert_eq!(count(&edge, false).0, full, "without occlusion the count follows the size alone");
}

/// A crown of `n` leaf points filling the tree's box above its crown base, in no spatial order.
fn crown_points(n: usize, height: f32, width: f32) -> Vec<Vec3> {
    let f = |i: usize, k: u64| {
        let h = (i as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(k.wrapping_mul(0xbf58_476d_1ce4_e5b9));
        ((h >> 40) % 100_000) as f32 / 100_000.0
    };
    (0..n)
        .map(|i| Vec3::new((f(i, 1) - 0.5) * width, height * (0.2 + 0.8 * f(i, 2)), (f(i, 3) - 0.5) * width))
        .collect()
}

fn first_instance(d: &FrameDraws) -> Instance {
    *Representation::ALL.into_iter().find_map(|r| d.species[0].list(r).first()).expect("drawn")
}

#[test]
fn a_crown_above_the_frame_draws_only_its_chunks_in_view_at_its_whole_density() {
    let mut pop = Population::new(vec![tree(30.0, 8.0), tree(30.0, 8.0)]);
    // A 30 m tree 25 m ahead of a walker looking level: the frame's top reaches about 19 m.
    pop.plant(
        SpeciesId(0),
        Transform { position: Vec3::new(0.0, 0.0, -25.0), yaw: 0.4, scale: 1.0, shape: Shape::UNIFORM },
    )
    .unwrap();
    let index = PlantIndex::build(&pop);
    let sp = LodSpecies::new(20_000, 500, 100, 0.1);
    let (_, chunks) = chunk_points(&crown_points(20_000, 30.0, 8.0));
    assert_eq!(chunks.len(), 16);
    let walker = Camera { eye: Vec3::new(0.0, 1.7, 0.0), ..camera(Vec3::new(0.0, 1.7, -25.0)) };
    let select = |cam: &Camera, with_chunks: bool, occlusion: bool| {
        let mut lod = Lod::new(vec![sp, sp], settings(occlusion), &index, 1, 32.0);
        if with_chunks {
            lod.chunks = vec![chunks.clone(), Vec::new()];
        }
        let mut d = FrameDraws::default();
        lod.select(&pop, &index, cam, &mut d);
        first_instance(&d)
    };
    let whole = select(&walker, false, false);
    let cut = select(&walker, true, true);
    // Only chunks low enough to reach into the frame, and not all of them.
    assert!(cut.chunks != 0 && cut.chunks != all_chunks(&chunks), "mask {:#x}", cut.chunks);
    for (k, c) in chunks.iter().enumerate() {
        if c.lo.y > 20.0 {
            assert_eq!(cut.chunks & (1 << k), 0, "chunk {k} from {} m up lies above the frame", c.lo.y);
        }
        if c.hi.y < 13.0 {
            assert_ne!(cut.chunks & (1 << k), 0, "chunk {k} up to {} m lies in the frame", c.hi.y);
        }
    }
    // The chunks drawn keep the whole plant's density and point size.
    assert_eq!((cut.counts.organ_points, cut.point_scale), (whole.counts.organ_points, whole.point_scale));
    // Without chunks the count follows the crown's share inside (at least half).
    let thinned = select(&walker, false, true);
    assert_eq!(thinned.chunks, 0);
    assert!(thinned.counts.organ_points < whole.counts.organ_points);
    // Looking up at the crown, every chunk is in view: the whole set, unmasked.
    let up = Camera { target: Vec3::new(0.0, 18.0, -25.0), ..walker };
    assert_eq!(select(&up, true, true).chunks, 0);
    // A species without chunks, or occlusion off, never masks.
    assert_eq!(select(&walker, true, false).chunks, 0);
}

#[test]
fn a_caster_under_a_canopy_is_left_out_of_the_sun_map() {
    let mut pop = Population::new(vec![tree(20.0, 8.0), tree(1.5, 1.0)]);
    // A shrub under five crowns, the sun straight above; another shrub in the open.
    for _ in 0..5 {
        plant(&mut pop, 0, 0.0, 0.0);
    }
    let (under, open) = (Vec3::new(0.5, 0.0, 0.0), Vec3::new(30.0, 0.0, 0.0));
    plant(&mut pop, 1, under.x, under.z);
    plant(&mut pop, 1, open.x, open.z);
    let index = PlantIndex::build(&pop);
    let sps = vec![LodSpecies::new(4000, 500, 100, 0.1), LodSpecies::new(400, 50, 10, 0.02)];
    let origin = Vec3::new(0.0, 0.0, 0.0);
    let cam = camera(Vec3::new(0.0, 5.0, -10.0));
    // (the map's projection given, casters occluded, the map's depth range starting this far
    // below the sun's eye at 100 m, the shrub under the crowns hidden): a map reaching only
    // 10 m up clips the 20 m crowns, which then hide nothing.
    for (with, casters, near, hidden) in
        [(true, true, 0.0, true), (false, true, 0.0, false), (true, false, 0.0, false), (true, true, 90.0, false)]
    {
        let clip: Mat4 = glam::camera::rh::proj::directx::orthographic(-50.0, 50.0, -50.0, 50.0, near, 200.0)
            * glam::camera::rh::view::look_at_mat4(Vec3::new(0.0, 100.0, 0.0), Vec3::ZERO, Vec3::NEG_Z);
        let volume = Frustum::from_view_projection(clip);
        let lod_settings = LodSettings { caster_occlusion: casters, ..settings(true) };
        let mut lod = Lod::new(sps.clone(), lod_settings, &index, index.len() as u32, 32.0);
        let projector = with.then_some(Projector { clip, origin, ortho: true });
        let light = CasterLight { projector, ..CasterLight::new(&volume, Vec3::Y) };
        let mut d = FrameDraws::default();
        lod.select_casters(&pop, &index, &light, &cam, &mut d);
        let cast = drawn(&d);
        assert!(cast.contains(&open));
        let case = format!("projection {with}, casters occluded {casters}, depth from {near} m");
        assert_eq!(cast.contains(&under), !hidden, "{case}: the shrub under the crowns");
        assert_eq!(
            cast.iter().filter(|p| **p == Vec3::ZERO).count(),
            5,
            "{case}: the crowns are never hidden by themselves"
        );
    }
}
