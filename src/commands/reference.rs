//! `sylva reference`: the ray-traced sun visibility of one plant against what the renderer
//! uses (ideal shadow map S alone; Vis = S + (1 − S)·f(Lum) for each falloff and the fitted
//! family), per sun elevation; optional fit written to `data/plants/optics.toml`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use glam::Vec3;
use sylva_lighting::FrameSettings;
use sylva_lighting::model::{Falloff, fitted_falloff, sun_visibility};
use sylva_lighting::reference::{Sample, Tracer, error, fit, model_vis};
use sylva_plants::LuminanceFit;
use sylva_plants::lod_sets::build_lod_sets;

use crate::output::{write_bytes, write_png};
use sylva_scene::load_builtin;
use sylva_scene::optics_file;

/// Arguments of `sylva reference`.
#[derive(clap::Args, Debug)]
pub struct ReferenceArgs {
    /// Built-in species.
    #[arg(long, default_value = "broadleaf")]
    pub species: String,
    /// Sun azimuth and elevation in degrees (the image uses this sun; the table adds 10–90°).
    #[arg(long, default_value = "200,35", value_parser = crate::cli::parse_pair_arg, allow_hyphen_values = true)]
    pub sun: (f32, f32),
    /// Sample points on the leaves.
    #[arg(long, default_value_t = 1500)]
    pub samples: usize,
    /// Hemisphere rays per sample for sky visibility.
    #[arg(long, default_value_t = 16)]
    pub sky_rays: u32,
    /// Fit the continuous falloff family.
    #[arg(long)]
    pub fit: bool,
    /// Store the fit in data/plants/optics.toml (the renderer's default from then on).
    #[arg(long)]
    pub write: bool,
    /// Report file; the image goes beside it.
    #[arg(long, default_value = "reference.json")]
    pub json: PathBuf,
}

/// A side view of the samples, coloured by albedo × (ambient + visibility).
fn splat(points: &[(Vec3, [u8; 3])], vis: &[f32], size: u32, center: Vec3, radius: f32) -> image::RgbaImage {
    let mut img = image::RgbaImage::from_pixel(size, size, image::Rgba([235, 238, 242, 255]));
    let mut depth = vec![f32::INFINITY; (size * size) as usize];
    for ((p, c), v) in points.iter().zip(vis) {
        let q = (*p - center) / (radius * 1.05);
        let (x, y) = (((q.x * 0.5 + 0.5) * size as f32) as i32, ((0.5 - q.y * 0.5) * size as f32) as i32);
        let l = 0.25 + 0.75 * v.clamp(0.0, 1.0);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (px, py) = (x + dx, y + dy);
                if px < 0 || py < 0 || px >= size as i32 || py >= size as i32 {
                    continue;
                }
                let i = (py as u32 * size + px as u32) as usize;
                if q.z < depth[i] {
                    depth[i] = q.z;
                    img.put_pixel(
                        px as u32,
                        py as u32,
                        image::Rgba([(c[0] as f32 * l) as u8, (c[1] as f32 * l) as u8, (c[2] as f32 * l) as u8, 255]),
                    );
                }
            }
        }
    }
    img
}

/// Runs `sylva reference`.
pub fn reference(a: &ReferenceArgs) -> Result<()> {
    crate::cli::check_sun(a.sun, "--sun")?;
    let (model, optics) = load_builtin(&a.species)?;
    let sets = build_lod_sets(&model, 7);
    let pts = &sets.organ_points[..a.samples.min(sets.organ_points.len())];
    let t0 = Instant::now();
    let tracer = Tracer::new(&model);
    let build_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut elevations = vec![10.0, 30.0, 50.0, 70.0, 90.0];
    if !elevations.contains(&a.sun.1) {
        elevations.push(a.sun.1);
    }
    let mut all: Vec<Sample> = Vec::new();
    let mut rows = Vec::new();
    let mut rays = 0u64;
    let t = Instant::now();
    let mut per_elevation = Vec::new();
    for (k, &el) in elevations.iter().enumerate() {
        let sun = FrameSettings::sun_direction(a.sun.0, el);
        let sky = if k == 0 { a.sky_rays } else { 0 };
        let s = tracer.evaluate(&model, pts, sun, sky);
        rays += pts.len() as u64 * (1 + sky as u64);
        per_elevation.push((el, s.clone()));
        all.extend(s);
    }
    let trace_s = t.elapsed().as_secs_f64();
    let fitted = if a.fit || a.write { Some(fit(&all)) } else { optics.fit.map(|f| (f, f32::NAN)) };
    for (el, s) in &per_elevation {
        let e = |f: Falloff| error(s, |x| model_vis(x, f));
        let mut row = serde_json::json!({
            "elevation": el,
            "reference_mean": s.iter().map(|x| x.reference).sum::<f32>() / s.len().max(1) as f32,
            "shadow_only": { "rmse": error(s, |x| x.shadow).0, "max": error(s, |x| x.shadow).1 },
            "linear": { "rmse": e(Falloff::Linear).0, "max": e(Falloff::Linear).1 },
            "quadratic": { "rmse": e(Falloff::Quadratic).0, "max": e(Falloff::Quadratic).1 },
            "sqrt": { "rmse": e(Falloff::Sqrt).0, "max": e(Falloff::Sqrt).1 },
        });
        if let Some((f, _)) = fitted {
            let fe = error(s, |x| sun_visibility(x.shadow, fitted_falloff(x.lum, f.gamma, f.scale, f.offset)));
            row["fitted"] = serde_json::json!({ "rmse": fe.0, "max": fe.1 });
        }
        rows.push(row);
    }
    let overall = |f: Falloff| error(&all, |x| model_vis(x, f)).0;
    let best = [Falloff::Linear, Falloff::Quadratic, Falloff::Sqrt]
        .into_iter()
        .min_by(|a, b| overall(*a).total_cmp(&overall(*b)))
        .unwrap_or(Falloff::Linear);
    let sky_mean =
        per_elevation.first().map_or(1.0, |(_, s)| s.iter().map(|x| x.sky).sum::<f32>() / s.len().max(1) as f32);
    let report = serde_json::json!({
        "species": a.species,
        "samples": pts.len(),
        "leaf_transmittance_rgb": sylva_lighting::reference::LEAF_TRANSMITTANCE.to_array(),
        "shadow_map": "ideal: opaque-texel occlusion toward the sun by the same tracer (no resolution or bias error)",
        "bvh_build_ms": build_ms,
        "rays": rays,
        "rays_per_second": rays as f64 / trace_s,
        "sky_visibility_mean": sky_mean,
        "by_elevation": rows,
        "overall_rmse": { "shadow_only": error(&all, |x| x.shadow).0, "linear": overall(Falloff::Linear), "quadratic": overall(Falloff::Quadratic), "sqrt": overall(Falloff::Sqrt) },
        "best_of_paper": format!("{best:?}").to_lowercase(),
        "species_falloff": format!("{:?}", optics.falloff).to_lowercase(),
        "fitted": fitted.map(|(f, e)| serde_json::json!({ "gamma": f.gamma, "scale": f.scale, "offset": f.offset, "rmse": e })),
    });
    write_bytes(serde_json::to_string_pretty(&report)?.as_bytes(), &a.json)?;
    // Image for the requested sun: reference | model | |difference| × 4.
    let sun = FrameSettings::sun_direction(a.sun.0, a.sun.1);
    let s = tracer.evaluate(&model, pts, sun, 0);
    let model_f = |x: &Sample| match fitted {
        Some((f, _)) => sun_visibility(x.shadow, fitted_falloff(x.lum, f.gamma, f.scale, f.offset)),
        None => model_vis(x, optics.falloff),
    };
    let colored: Vec<(Vec3, [u8; 3])> = pts.iter().map(|p| (Vec3::from(p.position), p.color)).collect();
    let b = model.bounding_sphere();
    let (c, r) = (Vec3::from(b.center), b.radius);
    let refv: Vec<f32> = s.iter().map(|x| x.reference).collect();
    let modv: Vec<f32> = s.iter().map(model_f).collect();
    let diff: Vec<f32> = refv.iter().zip(&modv).map(|(a, b)| ((a - b).abs() * 4.0).min(1.0)).collect();
    let size = 320;
    let mut sheet = image::RgbaImage::new(size * 3, size);
    image::imageops::overlay(&mut sheet, &splat(&colored, &refv, size, c, r), 0, 0);
    image::imageops::overlay(&mut sheet, &splat(&colored, &modv, size, c, r), size as i64, 0);
    let grey: Vec<(Vec3, [u8; 3])> = colored.iter().map(|(p, _)| (*p, [255, 255, 255])).collect();
    let inv: Vec<f32> = diff.iter().map(|d| 1.0 - d).collect();
    image::imageops::overlay(&mut sheet, &splat(&grey, &inv, size, c, r), 2 * size as i64, 0);
    let img_path = a.json.with_extension("png");
    write_png(&sheet, &img_path)?;
    if a.write
        && let Some((f, _)) = fitted
    {
        write_fit(&a.species, &f)?;
        crate::outln!("stored the fit for {} in {}", a.species, optics_file().display())?;
    }
    crate::outln!(
        "{}: {} samples, {:.0} rays/s; RMSE shadow only {:.3}, linear {:.3}, quadratic {:.3}, sqrt {:.3}{}; wrote {} and {}",
        a.species,
        pts.len(),
        rays as f64 / trace_s,
        error(&all, |x| x.shadow).0,
        overall(Falloff::Linear),
        overall(Falloff::Quadratic),
        overall(Falloff::Sqrt),
        fitted.map_or(String::new(), |(f, e)| format!(
            ", fitted γ={:.2} a={:.2} b={:.2} {:.3}",
            f.gamma, f.scale, f.offset, e
        )),
        a.json.display(),
        Path::new(&img_path).display()
    )?;
    Ok(())
}

/// Stores a fit for a species, keeping the other species' entries.
fn write_fit(species: &str, f: &LuminanceFit) -> Result<()> {
    let path = optics_file();
    let mut table: toml::Table = match std::fs::read_to_string(&path) {
        Ok(t) => t.parse().map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?,
        Err(_) => toml::Table::new(),
    };
    table.insert(species.to_string(), toml::Value::try_from(f)?);
    let text = format!(
        "# Luminance falloffs fitted to the ray-traced reference by `sylva reference --fit --write`:\n# f(x) = clamp(scale * x^gamma + offset, 0, 1). The renderer uses them as each species' default.\n{}",
        toml::to_string(&table)?
    );
    write_bytes(text.as_bytes(), &path)
}
