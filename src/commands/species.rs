//! `sylva species export` and `list`: the built-in species as shipped models and textures.

use anyhow::{Context, Result};

use crate::output::write_png;

/// Runs `sylva species export`: the shipped models and their textures.
pub fn export_species(out: &std::path::Path) -> Result<()> {
    let tex_dir = out.join("textures");
    std::fs::create_dir_all(&tex_dir).with_context(|| format!("{}", tex_dir.display()))?;
    for r in sylva_plants::species::builtin() {
        let (model, stats) = r.build()?;
        let path = out.join(format!("{}.glb", r.name));
        sylva_plants::gltf_io::write_glb(&model, &path)?;
        for m in &model.materials {
            write_png(&m.base_color, &tex_dir.join(format!("{}_{}.png", r.name, m.name)))?;
        }
        crate::outln!("{} {} triangles {:?}", path.display(), stats.triangles, model.triangle_counts())?;
    }
    write_png(&sylva_plants::texture::ground(sylva_scene::GROUND_TEXTURE_SEED ^ 1), &tex_dir.join("ground.png"))?;
    Ok(())
}

/// Runs `sylva species list`: each built-in species with its counts.
pub fn list_species() -> Result<()> {
    for r in sylva_plants::species::builtin() {
        let (_, stats) = r.build()?;
        crate::outln!("{} {}", r.name, serde_json::to_string(&stats)?)?;
    }
    Ok(())
}
