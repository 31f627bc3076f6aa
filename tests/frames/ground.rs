//! Ground vegetation on the GPU against its CPU reference: the blades the choosing pass makes
//! (positions, covers, heights, bands) are those `sylva_population::ground::blade` and `band`
//! make; the same frame twice draws the same blades; `--ground off` draws none; blades thin
//! with distance.

use std::collections::HashMap;

use glam::Vec3;
use sylva_frames::{Frames, FramesConfig, render_frame};
use sylva_lighting::gpu_types::{GpuBlade, GpuLineBlade};
use sylva_lighting::{FrameSettings, Gpu};
use sylva_population::Frustum;
use sylva_population::ground::{Band, band, blade};
use sylva_scene::{STILL_SUN, Scene};

const W: u32 = 320;
const H: u32 = 180;

fn setup(ground: bool) -> (Gpu, Scene, Frames, FrameSettings) {
    let scene = Scene::default_scene(300, 3).unwrap();
    let gpu = Gpu::headless().expect("a GPU adapter (lavapipe in CI)");
    let config = FramesConfig::new(W, H)
        .antialias(sylva::cli::Aa::None.samples(), sylva::cli::Aa::None.temporal())
        .ground(ground);
    let frames = Frames::new(&gpu, &scene, &config).unwrap();
    let camera = scene.default_view(W as f32 / H as f32);
    let sun = FrameSettings::sun_direction(STILL_SUN.0, STILL_SUN.1);
    let s = FrameSettings { exposure: Some(sylva::bench::BENCH_EXPOSURE), ..FrameSettings::daylight(camera, sun) };
    (gpu, scene, frames, s)
}

/// A blade's base in whole millimetres (world), for matching.
fn key(p: Vec3) -> (i64, i64, i64) {
    let m = (p * 1000.0).round();
    (m.x as i64, m.y as i64, m.z as i64)
}

/// A reference blade: world base, cover, height, and how far inside the frustum it is.
type RefBlade = (Vec3, u8, f32, f32);

/// What the CPU reference says the frame draws, as polygons and as lines.
fn reference(frames: &Frames, s: &FrameSettings) -> (Vec<RefBlade>, Vec<RefBlade>) {
    let g = frames.ground().unwrap();
    let covers = g.covers();
    let draws = &frames.visible().ground;
    let cam = s.camera;
    let planes = Frustum::from_view_projection(cam.projection() * cam.view_rotation()).planes;
    let (mut polygons, mut lines) = (Vec::new(), Vec::new());
    for t in &draws.tiles {
        for k in 0..t.evaluate {
            let Some(b) = blade(&t.tile, covers, k) else { continue };
            let rel = b.base - cam.eye;
            let c = rel + Vec3::new(0.0, b.height * 0.5, 0.0);
            // The nearest a plane comes: blades on the frustum's edge may fall either way.
            let margin = planes.iter().map(|p| p.truncate().dot(c) + p.w + b.height * 0.75).fold(f32::MAX, f32::min);
            if margin < 0.0 {
                continue;
            }
            let row = (b.base, b.cover, b.height, margin);
            match band(rel.length(), k, covers[b.cover as usize].width, &draws.frame) {
                Band::Polygon => polygons.push(row),
                Band::Line => lines.push(row),
                Band::None => {}
            }
        }
    }
    (polygons, lines)
}

/// Compares the GPU's blades with the reference's; returns how many were matched.
fn compare(name: &str, gpu: &[(Vec3, u32)], cpu: &[RefBlade], scene: &Scene, eye: Vec3) -> usize {
    let covers = scene.ground_cover.as_ref().unwrap().covers.clone();
    let mut index: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (i, (p, ..)) in cpu.iter().enumerate() {
        index.entry(key(*p)).or_default().push(i);
    }
    let mut matched = vec![false; cpu.len()];
    let mut unmatched = 0;
    for (rel, shape) in gpu {
        let p = *rel + eye;
        let k = key(p);
        let c = &covers[(shape & 15) as usize];
        let q = ((shape >> 12) & 63) as f32;
        let h = c.height.0 + (c.height.1 - c.height.0) * (q + 0.5) / 64.0;
        let same = |i: usize| {
            let (b, cover, height, _) = cpu[i];
            (b - p).length() < 5e-4
                && cover as u32 == shape & 15
                && (h - height).abs() <= (c.height.1 - c.height.0) / 64.0 + 1e-4
        };
        let mut found = None;
        'near: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &i in index.get(&(k.0 + dx, k.1 + dy, k.2 + dz)).into_iter().flatten() {
                        if !matched[i] && same(i) {
                            found = Some(i);
                            break 'near;
                        }
                    }
                }
            }
        }
        match found {
            Some(i) => matched[i] = true,
            None => unmatched += 1,
        }
    }
    // Blades the GPU missed must lie on the frustum's edge (within a millimetre).
    let missed: Vec<_> = cpu.iter().zip(&matched).filter(|(r, m)| !**m && r.3 > 1e-3).collect();
    eprintln!("{name}: GPU {}, CPU {}, unmatched GPU {unmatched}, missed {}", gpu.len(), cpu.len(), missed.len());
    assert!(unmatched * 1000 <= gpu.len(), "{name}: {unmatched} GPU blades the reference does not make");
    assert!(missed.len() * 1000 <= cpu.len(), "{name}: {} reference blades missing on the GPU", missed.len());
    matched.iter().filter(|m| **m).count()
}

/// An IEEE half float's value.
fn f16(h: u16) -> f32 {
    let (sign, exp, frac) = ((h >> 15) as i32, ((h >> 10) & 31) as i32, (h & 1023) as f32);
    let v = match exp {
        0 => frac * 2f32.powi(-24),
        31 => {
            if frac == 0.0 {
                f32::INFINITY
            } else {
                f32::NAN
            }
        }
        e => (1.0 + frac / 1024.0) * 2f32.powi(e - 15),
    };
    if sign == 1 { -v } else { v }
}

#[test]
fn gpu_blades_are_the_cpu_reference() {
    let (gpu, scene, mut frames, s) = setup(true);
    render_frame(&gpu, &mut frames, &scene, &s).unwrap();
    let (polygons, lines) = frames.renderer().ground_lists(&gpu).unwrap();
    let (cpu_polygons, cpu_lines) = reference(&frames, &s);
    let eye = s.camera.eye;
    let as_rows = |b: &[GpuBlade]| b.iter().map(|b| (Vec3::from(b.base), b.shape)).collect::<Vec<_>>();
    let line_rows = |b: &[GpuLineBlade]| b.iter().map(|b| (Vec3::from(b.base), b.shape)).collect::<Vec<_>>();
    let n = compare("polygons", &as_rows(&polygons), &cpu_polygons, &scene, eye);
    let m = compare("lines", &line_rows(&lines), &cpu_lines, &scene, eye);
    assert!(n > 1000 && m > 20_000, "{n} polygons, {m} lines");
    // Lines carry finite, non-negative colours.
    for l in lines.iter().step_by(101) {
        for w in &l.color[..3] {
            let (a, b) = (f16(*w as u16), f16((*w >> 16) as u16));
            assert!(a.is_finite() && b.is_finite() && a >= 0.0 && b >= 0.0, "{a} {b}");
        }
    }
}

#[test]
fn the_same_frame_draws_the_same_blades() {
    let (gpu, scene, mut frames, s) = setup(true);
    let sorted = |frames: &Frames| {
        let (p, l) = frames.renderer().ground_lists(&gpu).unwrap();
        let mut p: Vec<[u32; 4]> =
            p.iter().map(|b| [b.base[0].to_bits(), b.base[1].to_bits(), b.base[2].to_bits(), b.shape]).collect();
        let mut l: Vec<[u32; 8]> = l
            .iter()
            .map(|b| {
                let [x, y, z] = b.base.map(f32::to_bits);
                let [c0, c1, c2, c3] = b.color;
                [x, y, z, b.shape, c0, c1, c2, c3]
            })
            .collect();
        p.sort_unstable();
        l.sort_unstable();
        (p, l)
    };
    let (img1, _) = render_frame(&gpu, &mut frames, &scene, &s).unwrap();
    let first = sorted(&frames);
    let (img2, _) = render_frame(&gpu, &mut frames, &scene, &s).unwrap();
    let second = sorted(&frames);
    assert!(!first.0.is_empty() && !first.1.is_empty());
    assert_eq!(first, second, "the blades differ between two draws of one frame");
    let differ = img1.pixels().zip(img2.pixels()).filter(|(a, b)| a != b).count();
    // Blades land in the lists in any order; where two cover one pixel at one depth the
    // later wins, so a handful of pixels may differ.
    assert!(differ * 1000 < (W * H) as usize, "{differ} pixels differ");
}

#[test]
fn ground_off_draws_no_blades_and_leaves_the_terrain_as_painted() {
    let (gpu, scene, mut frames, s) = setup(false);
    let (_, stats) = render_frame(&gpu, &mut frames, &scene, &s).unwrap();
    assert!(frames.ground().is_none());
    assert_eq!(stats.ground_candidates, 0);
    assert_eq!(frames.renderer().ground_blades(&gpu).unwrap(), (0, 0));
    let (gpu, scene, mut on, s) = setup(true);
    let (_, stats) = render_frame(&gpu, &mut on, &scene, &s).unwrap();
    let (p, l) = on.renderer().ground_blades(&gpu).unwrap();
    assert!(
        stats.ground_candidates >= p + l && p > 0 && l > p,
        "{p} polygons, {l} lines of {}",
        stats.ground_candidates
    );
}
