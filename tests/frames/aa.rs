//! MSAA with alpha-to-coverage on whatever adapter the machine has (lavapipe offers 4×): the
//! frame stays opaque, and along a slow walk (5 cm a frame) it changes less from frame to
//! frame than the aliased one: less shimmer. TAA: a still comes closer to the 4×4
//! supersampled truth than the aliased frame, and so do the frames of a walk (the history
//! follows the camera instead of smearing).

use sylva::cli::Aa;
use sylva::report::image_metrics::{box_down, flip_mean};
use sylva_frames::{Frames, FramesConfig, draw_frame, render_frame};
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::{Camera, LodSettings};
use sylva_scene::Scene;

const W: u32 = 160;
const H: u32 = 90;

fn frame(gpu: &Gpu, scene: &Scene, w: u32, h: u32, samples: u32) -> anyhow::Result<image::RgbaImage> {
    Ok(walk(gpu, scene, w, h, samples, 1)?.remove(0))
}

fn walk(gpu: &Gpu, scene: &Scene, w: u32, h: u32, samples: u32, n: usize) -> anyhow::Result<Vec<image::RgbaImage>> {
    let lod = LodSettings { enabled: false, viewport_height: h as f32, ..Default::default() };
    walk_with(gpu, scene, FramesConfig::new(w, h).lod(lod).msaa(samples), n, 1)
}

/// A walk of `n` frames, the first settled over `settle` frames (a TAA history). Its shadow
/// maps are small (512² a cascade): what is judged is the edges the frame samples, and a
/// default map of every full-polygon caster would take most of the test's time.
fn walk_with(
    gpu: &Gpu,
    scene: &Scene,
    mut config: FramesConfig,
    n: usize,
    settle: usize,
) -> anyhow::Result<Vec<image::RgbaImage>> {
    config.renderer.shadow_size = 512;
    let (w, h) = (config.renderer.width, config.renderer.height);
    let mut f = Frames::new(gpu, scene, &config)?;
    let mut out = Vec::new();
    for i in 0..n {
        let step = glam::Vec3::new(0.0, 0.0, -0.05 * i as f32);
        let eye = scene.eye_at(0.0, scene.terrain.size * 0.5 - 20.0, 1.7) + step;
        let target = scene.eye_at(0.0, 0.0, 4.0) + step;
        let camera = Camera { eye, target, fov_y_deg: 60.0, aspect: w as f32 / h as f32, near: 0.1, far: 600.0 };
        let s = FrameSettings {
            exposure: Some(0.8),
            ..FrameSettings::daylight(camera, FrameSettings::sun_direction(200.0, 30.0))
        };
        if i == 0 {
            for _ in 1..settle {
                draw_frame(gpu, &mut f, scene, &s)?;
            }
        }
        out.push(render_frame(gpu, &mut f, scene, &s)?.0);
    }
    Ok(out)
}

fn change(frames: &[image::RgbaImage]) -> f64 {
    let d: f64 = frames.windows(2).map(|w| sylva::report::image_metrics::mean_abs(&w[0], &w[1])).sum();
    d / (frames.len() - 1) as f64
}

#[test]
fn msaa_is_opaque_and_shimmers_less() {
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let scene = Scene::default_scene(700, 1).unwrap();
    let msaa = match frame(&gpu, &scene, W, H, 4) {
        Ok(f) => f,
        Err(e) => {
            // Refused with the supported counts named, never a panic.
            let e = format!("{e:#}");
            assert!(e.contains("msaa4") && e.contains("supported"), "{e}");
            eprintln!("skipped: {e}");
            return;
        }
    };
    let none = frame(&gpu, &scene, W, H, 1).unwrap();
    assert!(msaa.pixels().all(|p| p.0[3] == 255), "alpha-to-coverage leaked into the frame's alpha");
    assert_ne!(msaa, none);
    // Shimmer: the frame-to-frame change beyond a 4×4 supersampled truth's (the motion).
    let truth: Vec<_> = walk(&gpu, &scene, W * 4, H * 4, 1, 6)
        .unwrap()
        .iter()
        .map(|f| sylva::report::image_metrics::box_down(f, 4))
        .collect();
    let ct = change(&truth);
    let (cn, cm) = (change(&walk(&gpu, &scene, W, H, 1, 6).unwrap()), change(&walk(&gpu, &scene, W, H, 4, 6).unwrap()));
    eprintln!("frame-to-frame change along the walk: truth {ct:.3}, none {cn:.3}, msaa4 {cm:.3}");
    assert!(cm - ct < (cn - ct) * 0.9, "shimmer: msaa4 {:.3} against none {:.3}", cm - ct, cn - ct);
    // Too many samples for any adapter: a clear error.
    let e = format!("{:#}", frame(&gpu, &scene, 64, 36, 64).err().unwrap());
    assert!(e.contains("msaa64") && e.contains("supported"), "{e}");
}

#[test]
fn taa_comes_closer_to_the_truth_still_and_walking() {
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let scene = Scene::default_scene(700, 1).unwrap();
    let lod = |h: u32| LodSettings { enabled: false, viewport_height: h as f32, ..Default::default() };
    let config = |w: u32, h: u32, aa: Aa| FramesConfig::new(w, h).lod(lod(h)).antialias(aa.samples(), aa.temporal());
    let n = 6;
    let truth: Vec<_> =
        walk_with(&gpu, &scene, config(W * 4, H * 4, Aa::None), n, 1).unwrap().iter().map(|f| box_down(f, 4)).collect();
    let none = walk_with(&gpu, &scene, config(W, H, Aa::None), n, 1).unwrap();
    let taa = walk_with(&gpu, &scene, config(W, H, Aa::Taa), n, Aa::Taa.still_frames()).unwrap();
    assert!(taa.iter().all(|f| f.pixels().all(|p| p.0[3] == 255)), "TAA left the frame's alpha open");
    // The still: the first frame, after a jitter cycle at its camera.
    let (still_none, still_taa) = (flip_mean(&truth[0], &none[0]), flip_mean(&truth[0], &taa[0]));
    // The walk's later frames, each blended with the history of the ones before.
    let mean = |v: &[image::RgbaImage]| {
        v.iter().zip(&truth).skip(1).map(|(f, t)| flip_mean(t, f)).sum::<f64>() / (n - 1) as f64
    };
    let (walk_none, walk_taa) = (mean(&none), mean(&taa));
    eprintln!(
        "FLIP against the truth: still none {still_none:.4}, taa {still_taa:.4}; walk none {walk_none:.4}, taa {walk_taa:.4}"
    );
    assert!(still_taa < still_none * 0.8, "still: taa {still_taa:.4} against none {still_none:.4}");
    assert!(walk_taa < walk_none * 0.95, "walk: taa {walk_taa:.4} against none {walk_none:.4}");
    // With MSAA as well: refused, naming both.
    let e = format!("{:#}", Frames::new(&gpu, &scene, &config(64, 36, Aa::Taa).msaa(4)).err().unwrap());
    assert!(e.contains("TAA") && e.contains("MSAA"), "{e}");
}
