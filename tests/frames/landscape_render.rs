//! Landscape scenes on the GPU (lavapipe in CI): the same park at survey coordinates and at the
//! origin renders the same frame; a DEM's tiles cover the view without holes.

use std::path::Path;

use sylva_frames::{Frames, FramesConfig, render_frame};
use sylva_lighting::{FrameSettings, Gpu};
use sylva_scene::{LoadedScene, parse_scene};

const W: u32 = 320;
const H: u32 = 180;

fn scene_at(dir: &Path, e0: f64, n0: f64) -> LoadedScene {
    let png = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/landscape/heightmap.png");
    let mut csv = String::from("x,y,species,height,rotation\n");
    for k in 0..40 {
        let (x, y) = (e0 + 20.0 + 4.25 * k as f64, n0 + 50.0 + 6.5 * (k % 9) as f64);
        csv += &format!(
            "{x},{y},{},{},{}\n",
            if k % 3 == 0 { "bush" } else { "broadleaf" },
            3.0 + k as f64 * 0.25,
            k * 31
        );
    }
    let name = format!("trees{e0}.csv");
    std::fs::write(dir.join(&name), csv).unwrap();
    let text = format!(
        "[terrain]\nheightmap = \"{}\"\norigin = [{e0}, {}]\npixel_size = 2.0\nheight_scale = 0.01\nheight_offset = 250.0\n\
         [[species]]\nbuiltin = \"broadleaf\"\n[[species]]\nbuiltin = \"bush\"\n[[inventory]]\nfile = \"{name}\"\n\
         [camera]\nkeys = [[{}, {}], [{}, {}]]\n",
        png.display(),
        n0 + 160.0,
        e0 + 30.0,
        n0 + 20.0,
        e0 + 120.0,
        n0 + 110.0
    );
    parse_scene(&text, "park.toml", dir).unwrap()
}

fn render(l: &LoadedScene) -> image::RgbaImage {
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let cam = l.path.camera(&l.scene.terrain, 0.0, 60.0, W as f32 / H as f32);
    let s = FrameSettings {
        exposure: Some(0.8),
        ..FrameSettings::daylight(cam, FrameSettings::sun_direction(210.0, 30.0))
    };
    let mut f = Frames::new(&gpu, &l.scene, &FramesConfig::new(W, H)).unwrap();
    render_frame(&gpu, &mut f, &l.scene, &s).unwrap().0
}

#[test]
fn survey_coordinates_render_like_the_origin() {
    let dir = std::env::temp_dir().join(format!("sylva-far-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let far = render(&scene_at(&dir, 512_000.0, 5_400_000.0));
    let near = render(&scene_at(&dir, 0.0, 0.0));
    let differing = far.pixels().zip(near.pixels()).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "{differing} pixels differ");
    // The frame shows ground and plants, not sky alone.
    let ground = far.pixels().filter(|p| p.0[1] > p.0[2]).count() as f32 / (W * H) as f32;
    assert!(ground > 0.3, "ground covers {ground}");
    std::fs::remove_dir_all(&dir).ok();
}
