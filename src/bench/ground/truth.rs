//! The truth of `bench ground`: each frame with every blade in range a polygon at `k`²
//! samples a pixel, box filtered; its ground region from the same geometry drawn at one
//! sample a pixel in the surface view.

use anyhow::Result;
use glam::Vec3;
use image::RgbaImage;
use sylva_lighting::{DebugView, FrameSettings, Gpu};
use sylva_population::Camera;
use sylva_population::ground::GroundSettings;
use sylva_scene::Scene;

use super::region::Region;
use crate::bench::fixed_exposure;
use crate::cli::Aa;
use crate::report::image_metrics::box_down;
use sylva_frames::{Frames, FramesConfig, render_frame};

/// A frame's truth.
pub struct Truth {
    /// The supersampled frame, filtered to the frame's size.
    pub image: RgbaImage,
    /// Its ground region.
    pub region: Region,
    /// Whether the blades chosen overflowed the device's largest storage binding (a cut
    /// truth is not a truth).
    pub cut: bool,
}

/// The truth of every frame of every walk. The plants are at the level of detail the
/// measured frames choose (their size in pixels is that of the frame, not of the
/// supersampled target), so only the ground differs.
pub fn truths(
    gpu: &Gpu,
    scene: &Scene,
    walks: &[Vec<Camera>],
    (w, h, k): (u32, u32, u32),
    sun: Vec3,
) -> Result<Vec<Truth>> {
    let polygons = GroundSettings::default().all_polygons();
    let config = FramesConfig::new(w * k, h * k).antialias(Aa::None.samples(), false).ground_settings(polygons);
    let mut frames = Frames::new(gpu, scene, &config)?;
    frames.set_viewport_height(h);
    let surface_config =
        FramesConfig::new(w, h).antialias(Aa::None.samples(), false).ground_settings(polygons).hdr(false);
    let mut surface = Frames::new(gpu, scene, &surface_config)?;
    let mut out = Vec::new();
    for (p, walk) in walks.iter().enumerate() {
        for (s, cam) in walk.iter().enumerate() {
            let t = std::time::Instant::now();
            let settings = fixed_exposure(*cam, sun);
            let (img, _) = render_frame(gpu, &mut frames, scene, &settings)?;
            let cut = frames.renderer().ground_cut(gpu)?;
            let (mask, _) =
                render_frame(gpu, &mut surface, scene, &FrameSettings { view: DebugView::Surface, ..settings })?;
            eprintln!(
                "truth place {p} step {s}: {}×{} in {:.1} s{}",
                w * k,
                h * k,
                t.elapsed().as_secs_f64(),
                if cut { " (cut)" } else { "" }
            );
            out.push(Truth { image: box_down(&img, k), region: Region::from_surface(&mask), cut });
        }
    }
    Ok(out)
}
