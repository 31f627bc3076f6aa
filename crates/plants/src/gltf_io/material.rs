//! glTF materials and images: base colour (tinted by its factor), alpha mode, and the part
//! a material is given (mapped, tagged, or guessed from its name and alpha mode).

use std::io::Cursor;
use std::sync::Arc;

use image::RgbaImage;

use super::import::Loader;
use super::{LoadReport, MaterialReport, PART_PREFIX, PartMap};
use crate::model::{Material, PartKind};

impl Loader<'_> {
    pub(super) fn material(&mut self, mat: gltf::Material) -> Result<(usize, PartKind), String> {
        if let Some(&hit) = self.material_map.get(&mat.index()) {
            return Ok(hit);
        }
        let pbr = mat.pbr_metallic_roughness();
        let factor = pbr.base_color_factor();
        // A texture whose source lives only in an extension (or is missing) counts as none.
        let json = self.doc.as_json();
        let source = pbr
            .base_color_texture()
            .map(|t| {
                let t = t.texture().index();
                // EXT_texture_webp names its WebP image in the texture's extension object.
                let webp = self.raw["textures"][t]["extensions"]["EXT_texture_webp"]["source"].as_u64();
                webp.map_or(json.textures[t].source.value(), |w| w as usize)
            })
            .filter(|&s| s < json.images.len());
        let image = match source {
            Some(i) => self.image(i)?,
            None => Arc::new(RgbaImage::from_pixel(1, 1, image::Rgba([255; 4]))),
        };
        let image = if factor.iter().all(|&f| f == 1.0) { image } else { Arc::new(tint(&image, factor)) };
        // BLEND (leaf and grass cards, mostly) is drawn as the masked foliage it is.
        let (cutoff, mode) = match mat.alpha_mode() {
            gltf::material::AlphaMode::Opaque => (None, "OPAQUE"),
            gltf::material::AlphaMode::Mask => (Some(mat.alpha_cutoff().unwrap_or(0.5)), "MASK"),
            gltf::material::AlphaMode::Blend => (Some(mat.alpha_cutoff().unwrap_or(0.5)), "BLEND"),
        };
        let name = mat.name().unwrap_or("").to_owned();
        let (part, why) = match self.parts.get(&name) {
            Some(&k) => (k, format!("mapped: `{name}` = \"{}\"", k.tag())),
            None => part_of(&name, cutoff.is_some(), mat.double_sided()),
        };
        self.report.push(MaterialReport {
            name: name.clone(),
            part,
            why,
            alpha_mode: mode.to_string(),
            double_sided: mat.double_sided(),
        });
        self.materials.push(Material {
            name,
            base_color: image,
            alpha_cutoff: cutoff,
            double_sided: mat.double_sided(),
            transmission: None,
            repeat: false,
        });
        let hit = (self.materials.len() - 1, part);
        self.material_map.insert(mat.index(), hit);
        Ok(hit)
    }

    fn image(&mut self, index: usize) -> Result<Arc<RgbaImage>, String> {
        if let Some(img) = self.images.get(&index) {
            return Ok(img.clone());
        }
        let what = format!("image {index}");
        let img = self.doc.images().nth(index).ok_or_else(|| format!("{what} does not exist"))?;
        let bytes = match img.source() {
            gltf::image::Source::View { view, .. } => {
                let buf = &self.buffers[view.buffer().index()];
                buf[view.offset()..view.offset() + view.length()].to_vec()
            }
            gltf::image::Source::Uri { uri, .. } => self.resolver.fetch(uri, &what)?,
        };
        let limits = self.resolver.limits;
        let mut reader =
            image::ImageReader::new(Cursor::new(&bytes)).with_guessed_format().map_err(|e| format!("{what}: {e}"))?;
        let mut lim = image::Limits::default();
        lim.max_image_width = Some(limits.max_image_side);
        lim.max_image_height = Some(limits.max_image_side);
        lim.max_alloc = Some(limits.max_image_bytes);
        reader.limits(lim);
        let decoded = reader.decode().map_err(|e| format!("{what} cannot be decoded: {e}"))?;
        let rgba = Arc::new(decoded.into_rgba8());
        self.images.insert(index, rgba.clone());
        Ok(rgba)
    }
}

/// Part of a material and why: our own `sylva:` tag, else a guess from the name and alpha
/// mode.
fn part_of(name: &str, masked: bool, double_sided: bool) -> (PartKind, String) {
    if let Some(tag) = name.strip_prefix(PART_PREFIX)
        && let Ok(k) = PartKind::parse(tag)
    {
        return (k, format!("tagged `{name}`"));
    }
    let lower = name.to_ascii_lowercase();
    let word = |words: &[&'static str]| words.iter().find(|w| lower.contains(*w)).copied();
    if let Some(w) = word(&["petal", "flower", "blossom", "bloom"]) {
        (PartKind::Petal, format!("name contains `{w}`"))
    } else if let Some(w) = word(&["leaf", "leaves", "foliage", "needle", "frond"]) {
        (PartKind::Leaf, format!("name contains `{w}`"))
    } else if masked && double_sided {
        (PartKind::Leaf, "alpha-masked and double-sided (a card)".into())
    } else {
        (PartKind::Stem, "no leaf or petal word in the name, not a double-sided masked card".into())
    }
}

fn tint(img: &RgbaImage, f: [f32; 4]) -> RgbaImage {
    let mut out = img.clone();
    for p in out.pixels_mut() {
        for (c, f) in p.0.iter_mut().zip(f) {
            *c = (*c as f32 * f.clamp(0.0, 1.0)).round() as u8;
        }
    }
    out
}

/// Checks that every material a [`PartMap`] names exists in the loaded `file`: a mapping of
/// a misspelt name would otherwise change nothing, silently. The error lists the materials
/// the file has.
pub fn check_part_map(map: &PartMap, report: &LoadReport, file: &str) -> Result<(), String> {
    let mut names: Vec<&String> = map.keys().collect();
    names.sort();
    for name in names {
        if !report.materials.iter().any(|r| &r.name == name) {
            let have: Vec<&str> = report.materials.iter().map(|r| r.name.as_str()).collect();
            return Err(format!("no material `{name}` in {file} (materials: {})", have.join(", ")));
        }
    }
    Ok(())
}
