//! View points at the least size drawn as one-pixel point primitives stand for their
//! triangles: the same crowns, covered as much (the frame's mean colour), with more points
//! drawn (each instance drawn as pixels takes 1.13 times its points, one vertex each).

use image::RgbaImage;
use sylva::report::image_metrics::flip_mean;
use sylva_frames::{Frames, FramesConfig, render_frame};
use sylva_lighting::{FrameSettings, FrameStats, Gpu};
use sylva_scene::{STILL_SUN, Scene};

const W: u32 = 320;
const H: u32 = 180;

fn render(gpu: &Gpu, scene: &Scene, pixels: bool) -> (RgbaImage, FrameStats) {
    let camera = scene.default_view(W as f32 / H as f32);
    let sun = FrameSettings::sun_direction(STILL_SUN.0, STILL_SUN.1);
    let settings =
        FrameSettings { exposure: Some(sylva::bench::BENCH_EXPOSURE), ..FrameSettings::daylight(camera, sun) };
    let cfg = FramesConfig::new(W, H).hdr(false).pixel_points(pixels);
    let mut frames = Frames::new(gpu, scene, &cfg).unwrap();
    render_frame(gpu, &mut frames, scene, &settings).unwrap()
}

/// Mean colour (0–1 a channel) of the frame's upper half, where the crowns stand against
/// the sky: fewer pixels covered there shows as more sky.
fn upper_mean(img: &RgbaImage) -> [f64; 3] {
    let mut sum = [0.0; 3];
    let mut n = 0.0;
    for (_, y, p) in img.enumerate_pixels() {
        if y < img.height() / 2 {
            for (s, v) in sum.iter_mut().zip(p.0) {
                *s += f64::from(v) / 255.0;
            }
            n += 1.0;
        }
    }
    sum.map(|s| s / n)
}

#[test]
fn pixel_points_cover_as_much_as_their_triangles() {
    let scene = Scene::default_scene(4000, 1).unwrap();
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let (tri, tri_stats) = render(&gpu, &scene, false);
    let (px, px_stats) = render(&gpu, &scene, true);
    let (a, b) = (upper_mean(&tri), upper_mean(&px));
    let flip = flip_mean(&tri, &px);
    eprintln!("points {} → {}, upper mean {a:.4?} → {b:.4?}, FLIP {flip:.4}", tri_stats.points, px_stats.points);
    assert!(px_stats.points > tri_stats.points, "no instance was drawn as pixels");
    assert!(px_stats.points < tri_stats.points * 3 / 2, "pixels took far more points: {}", px_stats.points);
    for k in 0..3 {
        assert!((a[k] - b[k]).abs() < 0.004, "channel {k}: mean {:.4} → {:.4}", a[k], b[k]);
    }
    assert!(flip < 0.03, "FLIP {flip:.4} against the triangles");
}
