//! The BVH cull returns exactly the brute-force set, on random scenes and hard cases.

use glam::{Vec2, Vec3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sylva_population::{Camera, PlantIndex, Population, SpeciesId, SpeciesInfo, Terrain, Transform, WorldSphere};

fn pop_of(spheres: &[(Vec3, f32)]) -> Population {
    let info = SpeciesInfo {
        name: "s".into(),
        sphere_center: Vec3::ZERO,
        sphere_radius: 1.0,
        weight: 1.0,
        scale_range: (1.0, 1.0),
        form: Default::default(),
    };
    let mut p = Population::new(vec![info]);
    p.world.spawn_batch(spheres.iter().map(|&(c, r)| {
        (
            Transform { position: c, yaw: 0.0, scale: r.max(1e-6), shape: sylva_population::Shape::UNIFORM },
            SpeciesId(0),
            WorldSphere { center: c, radius: r },
        )
    }));
    p
}

fn check(index: &PlantIndex, cam: &Camera, what: &str) -> usize {
    let f = cam.frustum();
    let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
    index.cull(&f, &mut a);
    index.cull_brute(&f, &mut b);
    index.cull_brute_parallel(&f, &mut c);
    a.sort_unstable();
    assert_eq!(b, c, "{what}: parallel brute force differs");
    assert!(a == b, "{what}: BVH gives {} plants, brute force {}", a.len(), b.len());
    a.len()
}

/// `n` plants of one species scattered over 400 m of hills.
fn scattered(n: usize, seed: u64) -> Population {
    let terrain = Terrain::hills(400.0, 4.0, 2, Vec2::ZERO);
    let info = SpeciesInfo {
        name: "s".into(),
        sphere_center: Vec3::new(0.0, 3.0, 0.0),
        sphere_radius: 4.0,
        weight: 1.0,
        scale_range: (0.5, 1.5),
        form: Default::default(),
    };
    let mut pop = Population::new(vec![info]);
    pop.scatter(&terrain, n, 0.0, seed).unwrap();
    pop
}

/// A plant anywhere within 200 m of the origin, unshaped.
fn anywhere(rng: &mut Pcg64Mcg) -> Transform {
    Transform {
        position: Vec3::new(rng.random_range(-200.0..200.0), 0.0, rng.random_range(-200.0..200.0)),
        yaw: 0.0,
        scale: 1.0,
        shape: sylva_population::Shape::UNIFORM,
    }
}

fn cam(eye: Vec3, target: Vec3) -> Camera {
    Camera { eye, target, fov_y_deg: 60.0, aspect: 16.0 / 9.0, near: 0.5, far: 300.0 }
}

#[test]
fn random_scenes_and_cameras() {
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    for scene in 0..6 {
        let n = [10, 100, 1000, 5000, 20_000, 50_000][scene];
        let spheres: Vec<(Vec3, f32)> = (0..n)
            .map(|_| {
                let p = Vec3::new(
                    rng.random_range(-400.0..400.0),
                    rng.random_range(-5.0..30.0),
                    rng.random_range(-400.0..400.0),
                );
                (p, rng.random_range(0.0..12.0))
            })
            .collect();
        let index = PlantIndex::build(&pop_of(&spheres));
        for k in 0..30 {
            let eye = Vec3::new(
                rng.random_range(-300.0..300.0),
                rng.random_range(0.5..40.0),
                rng.random_range(-300.0..300.0),
            );
            let dir = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-0.5..0.5), rng.random_range(-1.0..1.0));
            check(&index, &cam(eye, eye + dir), &format!("scene {scene} camera {k}"));
        }
    }
}

#[test]
fn hard_cases() {
    let c = cam(Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.0, 2.0, -10.0));
    let f = c.frustum();
    let mut s = Vec::new();
    // Tangent to every plane, from inside and outside, at several radii.
    for p in f.planes {
        let n = p.truncate();
        for r in [0.0, 0.5, 3.0] {
            // A point on the plane, near the view axis at 20 m.
            let q = Vec3::new(0.0, 2.0, -20.0);
            let on = q - n * (n.dot(q) + p.w);
            s.push((on - n * r, r));
            s.push((on + n * r, r));
            s.push((on - n * (r + 1e-3), r));
        }
    }
    // Camera inside a sphere; straddling near and far planes; behind the eye.
    s.push((c.eye, 5.0));
    s.push((c.eye + Vec3::new(0.0, 0.0, -0.5), 0.2));
    s.push((c.eye + Vec3::new(0.0, 0.0, -300.0), 1.0));
    s.push((c.eye + Vec3::new(0.0, 0.0, -301.5), 1.0));
    s.push((c.eye + Vec3::new(0.0, 0.0, 3.0), 1.0));
    let n = check(&PlantIndex::build(&pop_of(&s)), &c, "tangent and straddling");
    assert!(n > 10 && n < s.len());

    // 0 and 1 plant.
    assert_eq!(check(&PlantIndex::build(&pop_of(&[])), &c, "empty"), 0);
    assert_eq!(check(&PlantIndex::build(&pop_of(&[(Vec3::new(0.0, 2.0, -10.0), 1.0)])), &c, "one"), 1);
    // All plants at one point, inside and outside the view.
    assert_eq!(check(&PlantIndex::build(&pop_of(&vec![(Vec3::new(0.0, 2.0, -10.0), 1.0); 500])), &c, "one point"), 500);
    assert_eq!(
        check(&PlantIndex::build(&pop_of(&vec![(Vec3::new(0.0, 2.0, 10.0), 1.0); 500])), &c, "one point behind"),
        0
    );

    // 100 km from the origin.
    let far = Vec3::new(100_000.0, 0.0, -100_000.0);
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let s: Vec<_> = (0..20_000)
        .map(|_| {
            (
                far + Vec3::new(rng.random_range(-300.0..300.0), 0.0, rng.random_range(-300.0..300.0)),
                rng.random_range(0.1..8.0),
            )
        })
        .collect();
    let index = PlantIndex::build(&pop_of(&s));
    for k in 0..10 {
        let eye = far + Vec3::new(k as f32 * 13.0 - 60.0, 1.7, 20.0);
        let n = check(&index, &cam(eye, eye + Vec3::new((k as f32).sin(), 0.0, -1.0)), "100 km");
        assert!(n > 100);
    }
}

#[test]
fn a_million_plants() {
    let terrain = Terrain::hills(5000.0, 10.0, 2, Vec2::ZERO);
    let info = SpeciesInfo {
        name: "s".into(),
        sphere_center: Vec3::new(0.0, 4.0, 0.0),
        sphere_radius: 5.0,
        weight: 1.0,
        scale_range: (0.5, 1.5),
        form: Default::default(),
    };
    let mut pop = Population::new(vec![info]);
    pop.scatter(&terrain, 1_000_000, 0.0, 3).unwrap();
    let index = PlantIndex::build(&pop);
    assert_eq!(index.len(), 1_000_000);
    for k in 0..4 {
        let eye = Vec3::new(k as f32 * 100.0, terrain.height(k as f32 * 100.0, 0.0) + 1.7, 0.0);
        let n = check(&index, &cam(eye, eye + Vec3::new(1.0, 0.0, -(k as f32))), "million");
        assert!(n > 1000, "{n}");
    }
}

#[test]
fn planting_and_felling_keep_the_index_exact() {
    let mut pop = scattered(5000, 3);
    let mut index = PlantIndex::build(&pop);
    let mut rng = Pcg64Mcg::seed_from_u64(9);
    let c = cam(Vec3::new(0.0, 3.0, 150.0), Vec3::new(0.0, 3.0, 0.0));
    let mut planted = Vec::new();
    for round in 0..20 {
        for _ in 0..50 {
            planted.push(index.plant(&mut pop, SpeciesId(0), anywhere(&mut rng)).unwrap());
        }
        for _ in 0..40 {
            let i = rng.random_range(0..planted.len());
            let e = planted.swap_remove(i);
            assert!(index.fell(&mut pop, e));
            assert!(!index.fell(&mut pop, e), "felled twice");
        }
        assert_eq!(index.len(), pop.len());
        check(&index, &c, &format!("edit round {round}"));
    }
    assert!(
        index
            .plant(
                &mut pop,
                SpeciesId(7),
                Transform { position: Vec3::ZERO, yaw: 0.0, scale: 1.0, shape: sylva_population::Shape::UNIFORM }
            )
            .is_err()
    );
}

/// A stream's batches: many plants felled (their slots free), then a batch large enough to
/// build the BVH again over the live slots alone, then single plants and fells into that
/// BVH (which read its map from slots to leaves): the cull stays exact throughout.
#[test]
fn a_batch_after_many_fells_rebuilds_the_index_exactly() {
    let mut pop = scattered(6000, 4);
    let mut index = PlantIndex::build(&pop);
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    let c = cam(Vec3::new(0.0, 3.0, 150.0), Vec3::new(0.0, 3.0, 0.0));
    let mut all: Vec<_> = pop.world.iter().map(|e| e.entity()).collect();
    // Felled behind the walker: 4,000 free slots.
    for e in all.drain(..4000) {
        assert!(index.fell(&mut pop, e));
    }
    // More than a sixteenth of those indexed: the BVH is built again.
    let batch: Vec<_> = (0..1500).map(|_| (SpeciesId(0), anywhere(&mut rng))).collect();
    let mut planted = index.plant_many(&mut pop, &batch, true).unwrap();
    assert_eq!(index.len(), pop.len());
    check(&index, &c, "after the rebuild");
    for round in 0..5 {
        for _ in 0..30 {
            planted.push(index.plant(&mut pop, SpeciesId(0), anywhere(&mut rng)).unwrap());
        }
        for _ in 0..40 {
            let e = planted.swap_remove(rng.random_range(0..planted.len()));
            assert!(index.fell(&mut pop, e));
        }
        assert_eq!(index.len(), pop.len());
        check(&index, &c, &format!("edits after the rebuild, round {round}"));
    }
}

/// Plants on one point (an export that replaced missing coordinates by a default) cost the
/// BVH build what spread plants cost: before the build spread its boxes, 30,000 took 16–22 s
/// and 1,000,000 over two minutes. The cull stays exact.
#[test]
fn many_plants_on_one_point_build_and_cull_exactly() {
    let mut spheres = vec![(Vec3::new(10.0, 5.0, 10.0), 5.0); 300_000];
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    for _ in 0..1000 {
        spheres.push((Vec3::new(rng.random_range(-100.0..100.0), 5.0, rng.random_range(-100.0..100.0)), 5.0));
    }
    // Near-coincident ones too: a millimetre apart.
    spheres.extend((0..100_000).map(|i| (Vec3::new(-20.0 + (i % 100) as f32 * 1e-3, 3.0, 40.0), 2.0)));
    let pop = pop_of(&spheres);
    let index = PlantIndex::build(&pop);
    let seen = check(&index, &cam(Vec3::new(0.0, 2.0, 80.0), Vec3::new(10.0, 5.0, 10.0)), "one point");
    assert!(seen > 300_000, "{seen}");
    let away = check(&index, &cam(Vec3::new(0.0, 2.0, 80.0), Vec3::new(0.0, 2.0, 200.0)), "looking away");
    assert!(away < 1000, "{away}");
}
