//! `sylva check-model`: a glTF model loaded as the renderer would, and what it holds.

use anyhow::{Context, Result};

/// Runs `sylva check-model`: loads a model as the renderer would and prints what it holds.
pub fn check_model(file: &std::path::Path, parts: &[String]) -> Result<()> {
    let mut map = sylva_plants::gltf_io::PartMap::new();
    for p in parts {
        let (mat, kind) = p.rsplit_once('=').with_context(|| format!("--part `{p}`: expected MATERIAL=KIND"))?;
        let k = sylva_plants::PartKind::parse(kind).map_err(|e| anyhow::anyhow!("--part `{p}`: {e}"))?;
        map.insert(mat.to_string(), k);
    }
    let limits = sylva_plants::gltf_io::LoadLimits::default();
    let (m, report) = sylva_plants::gltf_io::load_gltf_with(file, &limits, &map)?;
    sylva_plants::gltf_io::check_part_map(&map, &report, &file.display().to_string())
        .map_err(|e| anyhow::anyhow!("--part: {e}"))?;
    sylva_scene::check_plant_size(&m, (1.0, 1.0)).with_context(|| file.display().to_string())?;
    let c = m.triangle_counts();
    let b = m.bounding_sphere();
    let tex: Vec<String> =
        m.materials.iter().map(|t| format!("{}×{}", t.base_color.width(), t.base_color.height())).collect();
    crate::outln!(
        "{}: {} triangles (stem {}, leaf {}, petal {}), bounding sphere centre [{:.3}, {:.3}, {:.3}] diameter {:.3} m, {} materials, textures [{}]",
        file.display(),
        c.total(),
        c.stem,
        c.leaf,
        c.petal,
        b.center[0],
        b.center[1],
        b.center[2],
        b.diameter(),
        m.materials.len(),
        tex.join(", ")
    )?;
    for r in &report.materials {
        let sides = if r.double_sided { "double-sided" } else { "one-sided" };
        crate::outln!("  material `{}`: {} ({}; {}, {sides})", r.name, r.part.tag(), r.why, r.alpha_mode)?;
    }
    let e = &report.extensions;
    let list = |v: &[String]| if v.is_empty() { "none".to_string() } else { v.join(", ") };
    crate::outln!(
        "  extensions used: {}; required: {}; ignored: {}",
        list(&e.used),
        list(&e.required),
        list(&e.ignored)
    )?;
    for n in &report.notes {
        crate::outln!("  note: {n}")?;
    }
    Ok(())
}
