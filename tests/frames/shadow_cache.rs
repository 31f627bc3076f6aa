//! The cached shadow maps: drawn on the first frame exactly like a per-frame map (same texel
//! size and grid), reused while nothing moved, and drawn again when the sun moves, a plant
//! is planted or felled, the LOD settings change, or the view slice leaves it (one map: the
//! rule itself); with cascades, a far cascade's map outlives the walk through its margin
//! while the near one is drawn again, and no frame draws two unless it must.

use glam::{UVec2, Vec3};
use sylva_frames::{Frames, FramesConfig, render_frame};
use sylva_lighting::model::Effects;
use sylva_lighting::{CascadeConfig, FrameSettings, Gpu};
use sylva_population::{Camera, SpeciesId, Transform};
use sylva_scene::Scene;

const W: u32 = 320;
const H: u32 = 180;

fn settings(scene: &Scene, z: f32, sun_az: f32) -> FrameSettings {
    let eye = scene.eye_at(0.0, z, 1.7);
    let target = scene.eye_at(0.0, z - 60.0, 4.0);
    let camera = Camera { eye, target, fov_y_deg: 60.0, aspect: W as f32 / H as f32, near: 0.1, far: 600.0 };
    FrameSettings { exposure: Some(0.8), ..FrameSettings::daylight(camera, FrameSettings::sun_direction(sun_az, 30.0)) }
}

/// Full polygons, so that casters do not depend on the eye or the margin: what is left to
/// compare is where the map puts its shadows. One map to 120 m.
fn polygons() -> FramesConfig {
    FramesConfig::new(W, H)
        .lod(sylva_population::LodSettings { enabled: false, ..Default::default() })
        .cascades(CascadeConfig::single(120.0))
}

#[test]
fn cached_map_is_reused_until_something_changes() {
    let mut scene = Scene::default_scene(1200, 5).unwrap();
    let gpu = Gpu::headless().unwrap();
    let per_frame = polygons();
    let mut plain = Frames::new(&gpu, &scene, &per_frame).unwrap();
    let mut cached = Frames::new(&gpu, &scene, &per_frame.shadow_cache(true)).unwrap();
    // The whole slice, as the per-frame map covers it (the fit to the scene's heights is
    // tested in shadow_fit and measured in `bench shadows`).
    cached.fit_shadows_to_heights(false);
    let s = settings(&scene, 80.0, 200.0);
    let (a, sa) = render_frame(&gpu, &mut plain, &scene, &s).unwrap();
    let (b, sb) = render_frame(&gpu, &mut cached, &scene, &s).unwrap();
    assert!(sa.shadow_drawn && sb.shadow_drawn);
    let differ = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    eprintln!("first frame: {differ} of {} pixels differ from the per-frame map", W * H);
    assert!(differ * 200 < (W * H) as usize, "the first cached frame differs in {differ} pixels");

    let drawn = |frames: &mut Frames, scene: &Scene, s: &FrameSettings| render_frame(&gpu, frames, scene, s).unwrap().1;
    // Nothing moved: reused, and the frame is the same.
    let st = drawn(&mut cached, &scene, &s);
    assert!(!st.shadow_drawn && st.shadow_instances == 0);
    assert!(cached.renderer().read_frame(&gpu).unwrap() == b, "a reused map changed the frame");
    // A step of 2 m: still inside the map.
    assert!(!drawn(&mut cached, &scene, &settings(&scene, 78.0, 200.0)).shadow_drawn);
    // The sun moves: drawn again.
    assert!(drawn(&mut cached, &scene, &settings(&scene, 78.0, 205.0)).shadow_drawn);
    assert!(!drawn(&mut cached, &scene, &settings(&scene, 78.0, 205.0)).shadow_drawn);
    // Shadows off and on again: the map is still valid.
    let off = FrameSettings { effects: Effects { shadows: false, ..Effects::ALL }, ..settings(&scene, 78.0, 205.0) };
    assert!(!drawn(&mut cached, &scene, &off).shadow_drawn);
    assert!(!drawn(&mut cached, &scene, &settings(&scene, 78.0, 205.0)).shadow_drawn);
    // A plant is planted: drawn again.
    let t = Transform {
        position: scene.eye_at(3.0, 70.0, 0.0) - Vec3::Y * 1.7,
        yaw: 0.0,
        scale: 1.0,
        shape: sylva_population::Shape::UNIFORM,
    };
    cached.plant(&mut scene.population, SpeciesId(0), t).unwrap();
    assert!(drawn(&mut cached, &scene, &settings(&scene, 78.0, 205.0)).shadow_drawn);
    // The LOD settings change (the viewer's +/−): drawn again, then reused.
    cached.set_lod_settings(sylva_population::LodSettings { quality: 2.0, ..*cached.lod_settings() });
    assert!(drawn(&mut cached, &scene, &settings(&scene, 78.0, 205.0)).shadow_drawn);
    assert!(!drawn(&mut cached, &scene, &settings(&scene, 78.0, 205.0)).shadow_drawn);
    // Walking 40 m takes the view slice out of the map: drawn again.
    assert!(drawn(&mut cached, &scene, &settings(&scene, 38.0, 205.0)).shadow_drawn);
}

/// Along a walk the reused map is moved with the eye (`LightFit::moved`): its shadows stay
/// where the per-frame map puts them although it is drawn only now and then. (That a cached
/// map's casters are as fine as every eye within its margin needs is tested in
/// sylva-population's `lod` tests.)
#[test]
fn along_a_walk_the_cached_map_stays_close_to_the_per_frame_map() {
    let scene = Scene::default_scene(1200, 5).unwrap();
    let gpu = Gpu::headless().unwrap();
    let per_frame = polygons();
    let mut plain = Frames::new(&gpu, &scene, &per_frame).unwrap();
    let mut cached = Frames::new(&gpu, &scene, &per_frame.shadow_cache(true)).unwrap();
    cached.fit_shadows_to_heights(false);
    let steps: Vec<f32> = (0..8).map(|k| 80.0 - 2.5 * k as f32).collect();
    let (mut redraws, mut worst) = (0, 0.0f64);
    for &z in &steps {
        let s = settings(&scene, z, 200.0);
        let generation = sylva_frames::caster_generation(&cached);
        assert!(cached.renderer_mut().plan_shadow(&s, generation).cascades[0].caster_margin > 5.0);
        let (a, _) = render_frame(&gpu, &mut plain, &scene, &s).unwrap();
        let (b, sb) = render_frame(&gpu, &mut cached, &scene, &s).unwrap();
        redraws += sb.shadow_drawn as usize;
        let flip = sylva::report::image_metrics::flip_mean(&a, &b);
        eprintln!("z = {z}: FLIP {flip:.4} against the per-frame map; drawn {}", sb.shadow_drawn);
        worst = worst.max(flip);
    }
    eprintln!("{redraws} of {} frames drew the map; worst FLIP {worst:.4}", steps.len());
    assert!(redraws <= steps.len() / 2, "{redraws} redraws");
    assert!(worst < 0.01, "FLIP {worst:.4} between the cached and the per-frame map");
}

/// Four cascades along a walk of 2.5 m steps: the near cascade (about 13 m of slack, a slack
/// map costing 5 tight maps' texels) is drawn again within 30 m, slack or tight, the far
/// one (about 90 m) not, each reused map moved with the eye, and no frame draws more than
/// one slack map once all are drawn (a tight map is a per-frame map, drawn whenever the eye
/// moves).
#[test]
fn far_cascades_outlive_a_walk_through_their_margin() {
    let scene = Scene::default_scene(600, 5).unwrap();
    let gpu = Gpu::headless().unwrap();
    let config = FramesConfig::new(W, H).shadow_cache(true);
    let mut frames = Frames::new(&gpu, &scene, &config).unwrap();
    let mut drawn = [0usize; 4];
    for step in 0..12 {
        let s = settings(&scene, 80.0 - 2.5 * step as f32, 200.0);
        let generation = sylva_frames::caster_generation(&frames);
        let plan = frames.renderer_mut().plan_shadow(&s, generation);
        assert_eq!(plan.cascades.len(), 4);
        let now = plan.drawn();
        let slack: Vec<usize> = now.iter().copied().filter(|&k| !plan.cascades[k].tight).collect();
        if step == 0 {
            assert_eq!(slack, vec![0, 1, 2, 3], "the first frame draws every cascade, slack");
        } else {
            assert!(slack.len() <= 1, "step {step} draws slack maps of cascades {slack:?} (all drawn: {now:?})");
        }
        for k in now {
            drawn[k] += 1;
        }
        for (k, c) in plan.cascades.iter().enumerate() {
            // A tight map's casters are chosen for this frame's eye; a slack map's for every
            // eye within its slack.
            let m = c.caster_margin;
            assert!(if c.tight { m == 0.0 } else { m > 5.0 }, "step {step} cascade {k}: tight {}, margin {m}", c.tight);
        }
        render_frame(&gpu, &mut frames, &scene, &s).unwrap();
    }
    eprintln!("cascades drawn over 12 steps of 2.5 m: {drawn:?}");
    assert!(drawn[0] >= 2, "the near cascade was drawn {} times in 30 m", drawn[0]);
    assert_eq!(drawn[3], 1, "the far cascade was drawn again within its margin");
}

/// A walker that outruns a cascade's slack (15 m a frame: the nearest map's 13 m of slack
/// is used up by the next frame) gets that cascade's map fitted tight around its slice (the
/// rectangle the slice covers seen from the sun), at the slack map's texel size on the same
/// world-fixed grid, in part of its layer; the frame
/// is the one a slack map drawn there gives, up to the receivers beyond the slice that the
/// slack map also covers. Walking slowly again, the map goes back to its slack.
#[test]
fn a_map_its_slice_outruns_is_drawn_tight_until_the_walker_slows() {
    let scene = Scene::default_scene(600, 5).unwrap();
    let gpu = Gpu::headless().unwrap();
    // Every plant with polygons, so the casters do not depend on the map's margin.
    let config = polygons().cascades(CascadeConfig::default()).shadow_cache(true);
    let mut frames = Frames::new(&gpu, &scene, &config).unwrap();
    let size = frames.renderer().shadow_map_size();
    let plan_at = |frames: &mut Frames, s: &FrameSettings| {
        render_frame(&gpu, frames, &scene, s).unwrap();
        frames.shadow_plan().cloned().unwrap()
    };
    let first = plan_at(&mut frames, &settings(&scene, 100.0, 200.0));
    assert!(first.cascades.iter().all(|c| c.texels == UVec2::splat(size)), "a first map has the whole layer");
    let mut z = 100.0;
    let mut tight = None;
    for step in 1..6 {
        z -= 15.0;
        let s = settings(&scene, z, 200.0);
        let plan = plan_at(&mut frames, &s);
        let c = plan.cascades[0];
        eprintln!(
            "step {step}: cascade 0 drawn {}, {} texels a side, texel {:.4} m, margin {:.2} m (first {:.2} m)",
            c.redraw, c.texels, c.fit.texel_world, c.caster_margin, first.cascades[0].caster_margin
        );
        if c.texels.x < size {
            // Its slack is the band a lookup blends into the next cascade, not the slack
            // map's.
            assert!(c.redraw && c.caster_margin < 0.3 * first.cascades[0].caster_margin);
            assert!((c.fit.texel_world / first.cascades[0].fit.texel_world - 1.0).abs() < 1e-3);
            // The nearest cascade's slack map covers its slice twice over; the square around
            // the tight one's slice holds it within the band where lookups take the map
            // whole (overlap 0.2), and its casters are chosen there; the map itself is the
            // rectangle the slice covers seen from the sun, inside that square and on the
            // same texel grid.
            let want = (size as f32 / 2.0 / 0.8).ceil() as u32;
            assert_eq!(c.caster_texels, want.div_ceil(16) * 16);
            assert!(c.texels.cmple(UVec2::splat(c.caster_texels)).all() && c.texels % 16 == UVec2::ZERO);
            let share = (c.texels.x * c.texels.y) as f32 / (c.caster_texels * c.caster_texels) as f32;
            eprintln!(
                "step {step}: tight map {} of the square's {} texels a side ({share:.2} of its texels)",
                c.texels, c.caster_texels
            );
            assert!(share < 0.8, "the rectangle holds {share:.2} of the square's texels");
            assert_eq!(c.casters.texel_world, c.fit.texel_world);
            tight = Some(s);
        }
    }
    let s = tight.expect("the nearest cascade was drawn tight");
    // The frame against a slack map's at the same eye.
    let tight_img = frames.renderer().read_frame(&gpu).unwrap();
    let mut fresh = Frames::new(&gpu, &scene, &config).unwrap();
    let (slack_img, _) = render_frame(&gpu, &mut fresh, &scene, &s).unwrap();
    let flip = sylva::report::image_metrics::flip_mean(&tight_img, &slack_img);
    // The rectangle leaves the receivers past its slice to the next cascade sooner than the
    // slack map, which covers them at the nearest cascade's texels: 0.0114 here (0.0066 with
    // the square around the slice). A map missing its casters' shadows differs by far more
    // (the ground at the walker's feet lit: 0.2 to 0.5 on the forest's frames).
    eprintln!("tight against slack map: FLIP {flip:.4}");
    assert!(flip < 0.02, "FLIP {flip:.4}");
    // Slow steps: back to slack once the tight map is left (its slack is 3 m).
    let mut back = false;
    for _ in 0..12 {
        z -= 0.5;
        let plan = plan_at(&mut frames, &settings(&scene, z, 200.0));
        back |= plan.cascades[0].texels == UVec2::splat(size);
    }
    assert!(back, "the nearest map stayed tight at 0.5 m a frame");
}

/// In a wind (6 m/s) at a walker's pace (1.6 m/s, 30 frames a second) every map is drawn
/// again before its casters' crowns may have moved `WIND_TEXELS` of its texels (the
/// fastest of them, measured when it was drawn, times its age), the nearest every frame,
/// fitted tight; besides the maps the wind forces every frame no frame draws more than
/// one; and a map drawn in the wind asks its casters only for the eyes the walk reaches
/// before the wind forces it again (centimetres to a metre, not the metres of its slack).
#[test]
fn in_a_wind_each_map_is_drawn_again_before_its_casters_move_its_tolerance() {
    let scene = Scene::default_scene(600, 5).unwrap();
    let gpu = Gpu::headless().unwrap();
    let mut frames = Frames::new(&gpu, &scene, &FramesConfig::new(W, H).shadow_cache(true)).unwrap();
    let size = frames.renderer().shadow_map_size();
    let wind = sylva_population::Wind::new(6.0, 240.0).unwrap();
    let tolerance = sylva_lighting::WIND_TEXELS as f32;
    let (fps, pace) = (30.0f32, 1.6f32);
    // Each cascade's last drawing: its time and texel size.
    let mut drawn_at: Vec<Option<(f32, f32)>> = vec![None; 4];
    let mut count = [0usize; 4];
    for i in 0..24 {
        let time = i as f32 / fps;
        let s = FrameSettings { wind, time, ..settings(&scene, 80.0 - pace * time, 200.0) };
        render_frame(&gpu, &mut frames, &scene, &s).unwrap();
        let plan = frames.shadow_plan().cloned().unwrap();
        let mut beyond_every_frame = 0;
        for (k, c) in plan.cascades.iter().enumerate() {
            assert!(c.sway > 0.5, "frame {i}: cascade {k}'s casters sway at {} m/s", c.sway);
            let every_frame = tolerance * c.fit.texel_world / c.sway < 1.0 / fps;
            if c.redraw {
                drawn_at[k] = Some((time, c.fit.texel_world));
                count[k] += 1;
                beyond_every_frame += !every_frame as usize;
                // The walk (at a brisk 2 m/s at least) until the wind forces it again, a frame
                // spare: not the metres of slack a calm map's casters allow for.
                let walk = 2.0 * (tolerance * c.fit.texel_world / c.sway + 1.0 / fps);
                assert!(c.caster_margin <= walk * 1.01, "frame {i}: cascade {k}'s margin {} m", c.caster_margin);
                if every_frame && i > 1 {
                    assert!(c.texels.x < size && c.texels.y < size, "frame {i}: cascade {k} is not tight");
                }
            } else {
                let (t0, texel) = drawn_at[k].expect("a reused map was drawn before");
                let moved = (time - t0) * c.sway;
                assert!(moved < tolerance * texel, "frame {i}: cascade {k} moved {moved} m, texel {texel} m");
            }
        }
        if i > 0 {
            assert!(beyond_every_frame <= 1, "frame {i} drew {:?}", plan.drawn());
        }
    }
    eprintln!("cascades drawn over 24 windy frames: {count:?}");
    assert_eq!(count[0], 24, "the nearest map, of 2 cm texels, is drawn every frame");
    assert!(count[3] < count[1], "the far map ({} draws) outlives the second ({})", count[3], count[1]);
}
