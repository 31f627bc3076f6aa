//! End-to-end frames of the default scene on whatever adapter the machine has (lavapipe in CI).

use sylva_frames::{Frames, FramesConfig, render_frame};
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::Camera;
use sylva_scene::{STILL_SUN, Scene};

const W: u32 = 320;
const H: u32 = 180;

fn settings(scene: &Scene) -> FrameSettings {
    let camera = scene.default_view(W as f32 / H as f32);
    // A fixed exposure, so that frames are compared pixel for pixel without adaptation.
    let sun = FrameSettings::sun_direction(STILL_SUN.0, STILL_SUN.1);
    FrameSettings { exposure: Some(sylva::bench::BENCH_EXPOSURE), ..FrameSettings::daylight(camera, sun) }
}

fn frame(plants: usize, seed: u64) -> image::RgbaImage {
    let scene = Scene::default_scene(plants, seed).unwrap();
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let mut r = Frames::new(&gpu, &scene, &FramesConfig::new(W, H)).unwrap();
    render_frame(&gpu, &mut r, &scene, &settings(&scene)).unwrap().0
}

#[test]
fn default_frame_shows_sky_ground_and_plants() {
    let empty = frame(0, 1);
    let full = frame(1500, 1);
    let n = (W * H) as f32;
    let sky = empty.pixels().filter(|p| p.0[2] > p.0[1] && p.0[2] > p.0[0]).count() as f32 / n;
    let ground = empty.pixels().filter(|p| p.0[1] >= p.0[2]).count() as f32 / n;
    let plants = empty
        .pixels()
        .zip(full.pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0.iter()).map(|(x, y)| x.abs_diff(*y) as u32).sum::<u32>() > 24)
        .count() as f32
        / n;
    eprintln!("sky {sky:.3} ground {ground:.3} plants {plants:.3}");
    assert!((0.2..0.7).contains(&sky), "sky covers {sky}");
    assert!((0.3..0.8).contains(&ground), "ground covers {ground}");
    assert!((0.1..0.95).contains(&plants), "plants cover {plants}");
    // Not blank: many distinct colours.
    let colours: std::collections::HashSet<[u8; 4]> = full.pixels().map(|p| p.0).collect();
    assert!(colours.len() > 2000, "only {} colours", colours.len());
}

#[test]
fn frames_are_deterministic_for_a_seed() {
    let a = frame(400, 7);
    let b = frame(400, 7);
    assert!(a == b, "two renders of seed 7 differ");
    let c = frame(400, 8);
    assert!(a != c, "seeds 7 and 8 render the same");
}

#[test]
fn lod_frame_stays_close_to_full_polygons_with_far_fewer_triangles() {
    let scene = Scene::default_scene(1500, 1).unwrap();
    let gpu = Gpu::headless().unwrap();
    let s = settings(&scene);
    let full = sylva_population::LodSettings { enabled: false, ..Default::default() };
    // The 8-bit path: LOD fidelity, not tone mapping (HDR's contrast roughly doubles the
    // per-pixel difference of point clouds against leaves).
    let lod = sylva_population::LodSettings { viewport_height: H as f32, ..Default::default() };
    let mut a = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).lod(full).hdr(false)).unwrap();
    let mut b = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).lod(lod).hdr(false)).unwrap();
    let (ref_img, ref_stats) = render_frame(&gpu, &mut a, &scene, &s).unwrap();
    let (lod_img, lod_stats) = render_frame(&gpu, &mut b, &scene, &s).unwrap();
    let n = (W * H) as f64;
    let mean = ref_img
        .pixels()
        .zip(lod_img.pixels())
        .map(|(p, q)| (0..3).map(|k| p.0[k].abs_diff(q.0[k]) as f64).sum::<f64>() / 3.0)
        .sum::<f64>()
        / n;
    eprintln!(
        "triangles {} → {}, points {}, lines {}, mean abs diff {mean:.2}",
        ref_stats.triangles, lod_stats.triangles, lod_stats.points, lod_stats.lines
    );
    assert!(lod_stats.points > 0 && lod_stats.lines > 0, "LOD drew no points or lines");
    assert!(lod_stats.triangles * 5 < ref_stats.triangles);
    assert!(mean < 12.0, "LOD frame differs from the reference by {mean:.2} levels on average");
}

#[test]
fn instance_runs_split_across_small_buffers_render_the_same() {
    let scene = Scene::default_scene(1500, 3).unwrap();
    let gpu = Gpu::headless().unwrap();
    let s = settings(&scene);
    let full = sylva_population::LodSettings { enabled: false, ..Default::default() };
    let mut a = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).lod(full).hdr(false)).unwrap();
    let mut b = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).lod(full).hdr(false)).unwrap();
    // 37 instances per buffer: every species' run crosses several buffers.
    b.renderer_mut().set_instance_chunk(37);
    let (ia, sa) = render_frame(&gpu, &mut a, &scene, &s).unwrap();
    let (ib, sb) = render_frame(&gpu, &mut b, &scene, &s).unwrap();
    assert!(sb.draw_calls > sa.draw_calls * 3, "{} vs {} draws: nothing was split", sb.draw_calls, sa.draw_calls);
    assert_eq!(sa.triangles, sb.triangles);
    assert!(ia == ib, "split instance buffers changed the frame");
}

#[test]
fn four_million_plants_render_without_a_validation_error() {
    let scene = Scene::default_scene(4_000_000, 1).unwrap();
    let gpu = Gpu::headless().unwrap();
    let mut f = Frames::new(&gpu, &scene, &FramesConfig::new(160, 90)).unwrap();
    let mut s = settings(&scene);
    s.camera.aspect = 160.0 / 90.0;
    let (img, stats) = render_frame(&gpu, &mut f, &scene, &s).unwrap();
    gpu.wait().unwrap(); // reports any device error raised while drawing
    assert_eq!(img.dimensions(), (160, 90));
    assert!(stats.instances > 0 && stats.points > 0);
}

#[test]
fn lod_instance_runs_split_across_small_buffers_render_the_same() {
    let scene = Scene::default_scene(1500, 3).unwrap();
    let gpu = Gpu::headless().unwrap();
    let s = settings(&scene);
    let mut a = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).hdr(false)).unwrap();
    let mut b = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).hdr(false)).unwrap();
    // 37 instances per buffer, points and lines included.
    b.renderer_mut().set_instance_chunk(37);
    let (ia, sa) = render_frame(&gpu, &mut a, &scene, &s).unwrap();
    let (ib, sb) = render_frame(&gpu, &mut b, &scene, &s).unwrap();
    assert!(sa.points > 0 && sa.lines > 0, "the view draws no LOD");
    assert!(sb.draw_calls > sa.draw_calls, "{} vs {} draws: nothing was split", sb.draw_calls, sa.draw_calls);
    assert_eq!((sa.points, sa.lines, sa.shadow_points), (sb.points, sb.lines, sb.shadow_points));
    assert!(ia == ib, "split LOD instance buffers changed the frame");
}

/// The shadow pass counts every caster it draws: full polygons, mixed plants, lines and points.
#[test]
fn shadow_statistics_count_every_caster() {
    let scene = Scene::default_scene(1500, 3).unwrap();
    let gpu = Gpu::headless().unwrap();
    let s = settings(&scene);
    let mut f = Frames::new(&gpu, &scene, &FramesConfig::new(W, H)).unwrap();
    let (_, stats) = render_frame(&gpu, &mut f, &scene, &s).unwrap();
    // The first frame draws every cascade: their casters together.
    assert_eq!(stats.cascades_drawn as usize, f.casters().len());
    use sylva_population::Representation as R;
    let count = |r: R| f.casters().iter().map(|c| c.count(r)).sum::<usize>();
    let instances: usize = f.casters().iter().map(|c| c.instances()).sum();
    let lod_casters = count(R::Mixed) + count(R::LinesPoints) + count(R::Points);
    eprintln!("shadow: {stats:?}; {lod_casters} LOD casters of {instances}");
    assert!(lod_casters > 0, "no LOD casters in the view");
    assert_eq!(stats.shadow_instances, instances as u64);
    assert!(stats.shadow_points > 0);
    assert!(stats.shadow_triangles > 0);
}

/// The depth pre-pass changes what is shaded, not what is seen: the nearest fragment of each
/// pixel is the same with and without it (the shaders' position is invariant).
#[test]
fn depth_prepass_renders_the_same_frame() {
    let scene = Scene::default_scene(1500, 3).unwrap();
    let gpu = Gpu::headless().unwrap();
    let s = settings(&scene);
    let mut a = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).hdr(false)).unwrap();
    let mut b = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).hdr(false).depth_prepass(true)).unwrap();
    let (ia, sa) = render_frame(&gpu, &mut a, &scene, &s).unwrap();
    let (ib, sb) = render_frame(&gpu, &mut b, &scene, &s).unwrap();
    gpu.wait().unwrap();
    assert!(sb.draw_calls > sa.draw_calls, "no pre-pass draws");
    assert_eq!((sa.triangles, sa.points), (sb.triangles, sb.points));
    let differ = ia.pixels().zip(ib.pixels()).filter(|(p, q)| p != q).count();
    eprintln!("{differ} of {} pixels differ with the depth pre-pass", W * H);
    assert!(differ * 1000 < (W * H) as usize, "{differ} pixels differ");
}

/// Line quads of 4 indexed vertices draw the same frame as 6 unindexed ones (points are one
/// triangle either way).
#[test]
fn indexed_quads_render_the_same_frame() {
    let scene = Scene::default_scene(1500, 3).unwrap();
    let gpu = Gpu::headless().unwrap();
    let s = settings(&scene);
    let mut a = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).hdr(false).indexed_quads(false)).unwrap();
    let mut b = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).hdr(false)).unwrap();
    let (ia, sa) = render_frame(&gpu, &mut a, &scene, &s).unwrap();
    let (ib, sb) = render_frame(&gpu, &mut b, &scene, &s).unwrap();
    assert!(sa.points > 0 && sa.lines > 0 && sa.shadow_points > 0);
    assert_eq!((sa.points, sa.lines, sa.draw_calls), (sb.points, sb.lines, sb.draw_calls));
    assert!(ia == ib, "indexed quads changed the frame");
}

/// Felling every plant of a far cell removes the cell from the frame (its merged points are
/// no longer drawn), and planting into it again brings it back, rebuilt.
#[test]
fn felling_a_far_cells_plants_empties_it() {
    let mut scene = Scene::default_scene(10_000, 1).unwrap();
    let gpu = Gpu::headless().unwrap();
    let c = scene.terrain.center;
    let eye = scene.eye_at(c.x, c.y + scene.terrain.size * 0.5 - 5.0, 30.0);
    let camera = Camera {
        eye,
        target: scene.eye_at(c.x, c.y, 0.0),
        fov_y_deg: 60.0,
        aspect: W as f32 / H as f32,
        near: 0.1,
        far: 900.0,
    };
    let s = FrameSettings::daylight(camera, FrameSettings::sun_direction(200.0, 32.0));
    let mut f = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).hdr(false)).unwrap();
    let (_, before) = render_frame(&gpu, &mut f, &scene, &s).unwrap();
    let cell = f.visible().cells.first().expect("a far cell in view").cell;
    assert!(!f.renderer().needs_cell(cell), "drawn cells are on the GPU");
    let members: Vec<_> = f.cell_members(cell);
    assert!(!members.is_empty());
    let positions: Vec<_> =
        members.iter().map(|&e| *scene.population.world.get::<&sylva_population::Transform>(e).unwrap()).collect();
    for e in members {
        assert!(f.fell(&mut scene.population, e));
    }
    let (_, after) = render_frame(&gpu, &mut f, &scene, &s).unwrap();
    assert!(f.visible().cells.iter().all(|d| d.cell != cell), "the emptied cell is still drawn");
    assert!(after.points < before.points);
    // Planting one plant back: the cell is drawn again, from a rebuilt set.
    f.plant(&mut scene.population, sylva_population::SpeciesId(0), positions[0]).unwrap();
    assert!(f.renderer().needs_cell(cell), "the stale merged set was kept");
    render_frame(&gpu, &mut f, &scene, &s).unwrap();
    assert!(f.visible().cells.iter().any(|d| d.cell == cell), "the replanted cell is not drawn");
}

/// LOD points and lines shaded once in the vertex stage (one shadow tap at the centre) look
/// like those shaded per fragment: across a few pixels only the view vector differs. Only
/// the points' pixels may change, and those hardly.
#[test]
fn points_shaded_once_look_like_points_shaded_per_fragment() {
    let scene = Scene::default_scene(1500, 3).unwrap();
    let gpu = Gpu::headless().unwrap();
    let s = settings(&scene);
    let mut a = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).hdr(false)).unwrap();
    let mut b = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).hdr(false).points_shaded_once(true)).unwrap();
    let (ia, sa) = render_frame(&gpu, &mut a, &scene, &s).unwrap();
    let (ib, sb) = render_frame(&gpu, &mut b, &scene, &s).unwrap();
    assert!(sa.points > 1000 && sa.lines > 0, "{sa:?}");
    assert_eq!((sa.points, sa.lines), (sb.points, sb.lines));
    let flip = sylva::report::image_metrics::flip_mean(&ia, &ib);
    let big = ia.pixels().zip(ib.pixels()).filter(|(p, q)| (0..3).any(|k| p.0[k].abs_diff(q.0[k]) > 24)).count();
    eprintln!("FLIP {flip:.4}; {big} of {} pixels differ by more than 24 levels", W * H);
    assert!(ia != ib, "the vertex-shaded pipeline was not used");
    assert!(flip < 0.01, "FLIP {flip}");
    assert!(big * 200 < (W * H) as usize, "{big} pixels differ much");
}

/// Far crowns drawn as points shadow themselves nearly as the leaves they stand for do: each
/// point casts a square of its leaf area in its leaf's plane, so it shows the sun the area
/// its leaf shows (edge-on leaves almost none) and does not shadow the rest of its own leaf.
/// Seen from 40 m up over the stand, where most plants are points. Here, shadows darken the
/// LOD frame against the polygons' by 6.7 levels with sun-facing squares of the whole leaf
/// area (before), 2.8 with squares of the area the leaf shows the sun, 2.1 with leaf-plane
/// squares (now; casters at full point density would take 1 more off).
#[test]
fn far_crowns_as_points_shadow_themselves_like_polygons() {
    let scene = Scene::default_scene(3000, 1).unwrap();
    let gpu = Gpu::headless().unwrap();
    let eye = scene.eye_at(0.0, scene.terrain.size * 0.5, 40.0);
    let target = scene.eye_at(0.0, 0.0, 0.0);
    let camera = Camera { eye, target, fov_y_deg: 60.0, aspect: W as f32 / H as f32, near: 0.1, far: 900.0 };
    let sun = FrameSettings::sun_direction(200.0, 32.0);
    let lit = FrameSettings { exposure: Some(0.8), ..FrameSettings::daylight(camera, sun) };
    let mut unshadowed = lit;
    unshadowed.effects.shadows = false;
    let mean = |img: &image::RgbaImage| {
        img.pixels().map(|p| (p.0[0] as f64 + p.0[1] as f64 + p.0[2] as f64) / 3.0).sum::<f64>() / (W * H) as f64
    };
    // Frame mean of LOD − polygons under these settings.
    let gap = |s: &FrameSettings| {
        let mut points = 0;
        let mut means = [0.0; 2];
        for (k, enabled) in [false, true].into_iter().enumerate() {
            let lod = sylva_population::LodSettings { enabled, ..Default::default() };
            let mut f = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).lod(lod)).unwrap();
            let (img, st) = render_frame(&gpu, &mut f, &scene, s).unwrap();
            (means[k], points) = (mean(&img), points.max(st.points));
        }
        (means[1] - means[0], points)
    };
    let ((with, points), (without, _)) = (gap(&lit), gap(&unshadowed));
    eprintln!("{points} points; LOD − polygons {with:+.2} levels with shadows, {without:+.2} without");
    assert!(points > 10_000, "only {points} points: the view is not far enough");
    assert!((with - without).abs() < 3.0, "shadows change the LOD's gap by {:+.2} levels", with - without);
    assert!(without.abs() < 1.0, "without shadows the LOD frame is {without:+.2} levels off the polygons' mean");
}

/// In a wind the view takes the plants whose crowns may lean into it from beyond its edges
/// (culling widened by how far the wind moves the scene's plants at most): every plant drawn
/// in calm air is drawn, and a few more at the edges.
#[test]
fn in_a_wind_plants_leaning_into_the_view_are_drawn() {
    let scene = Scene::default_scene(2000, 5).unwrap();
    let gpu = Gpu::headless().unwrap();
    let mut frames = Frames::new(&gpu, &scene, &FramesConfig::new(W, H)).unwrap();
    let drawn = |frames: &mut Frames, wind| {
        let s = FrameSettings { wind, ..settings(&scene) };
        render_frame(&gpu, frames, &scene, &s).unwrap();
        let mut plants: Vec<(u32, u32)> = frames
            .visible()
            .species
            .iter()
            .flat_map(|d| sylva_population::Representation::ALL.into_iter().flat_map(move |r| d.list(r)))
            .map(|i| (i.transform.position.x.to_bits(), i.transform.position.z.to_bits()))
            .collect();
        plants.sort_unstable();
        plants
    };
    let calm = drawn(&mut frames, sylva_population::Wind::CALM);
    let windy = drawn(&mut frames, sylva_population::Wind::new(8.0, 240.0).unwrap());
    eprintln!("{} plants drawn in calm air, {} in an 8 m/s wind", calm.len(), windy.len());
    assert!(calm.iter().all(|p| windy.binary_search(p).is_ok()), "a plant drawn in calm air was left out in the wind");
    assert!(windy.len() > calm.len() && windy.len() < calm.len() * 6 / 5, "{} against {}", windy.len(), calm.len());
}
