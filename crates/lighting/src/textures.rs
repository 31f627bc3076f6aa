//! Texture upload with a mip chain; alpha-masked textures keep their coverage in every mip
//! so that distant leaves do not thin out.

use image::RgbaImage;

/// Share of texels whose alpha passes `cutoff`.
fn coverage(img: &RgbaImage, cutoff: u8) -> f32 {
    let n = img.pixels().filter(|p| p.0[3] >= cutoff).count();
    n as f32 / (img.width() * img.height()).max(1) as f32
}

/// Scales alpha so that the share of texels passing `cutoff` matches `target`
/// (bisection on the scale; after "Ignacio Castaño, alpha coverage preserving mipmaps").
fn preserve_coverage(img: &mut RgbaImage, cutoff: u8, target: f32) {
    let (mut lo, mut hi) = (0.0f32, 8.0f32);
    let orig = img.clone();
    for _ in 0..12 {
        let mid = 0.5 * (lo + hi);
        let n = orig.pixels().filter(|p| (p.0[3] as f32 * mid).min(255.0) >= cutoff as f32).count();
        if (n as f32 / (orig.width() * orig.height()).max(1) as f32) < target { lo = mid } else { hi = mid }
    }
    for (o, p) in img.pixels_mut().zip(orig.pixels()) {
        o.0[3] = (p.0[3] as f32 * hi).min(255.0) as u8;
    }
}

/// The mip chain of an image (level 0 first).
pub fn mip_chain(img: &RgbaImage, alpha_cutoff: Option<f32>) -> Vec<RgbaImage> {
    let mut levels = vec![img.clone()];
    let cut = alpha_cutoff.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
    let target = cut.map(|c| coverage(img, c));
    while levels.last().is_some_and(|l| l.width() > 1 || l.height() > 1) {
        let prev = levels.last().unwrap_or(img);
        let (w, h) = ((prev.width() / 2).max(1), (prev.height() / 2).max(1));
        let mut next = image::imageops::resize(prev, w, h, image::imageops::FilterType::Triangle);
        if let (Some(c), Some(t)) = (cut, target) {
            preserve_coverage(&mut next, c, t);
        }
        levels.push(next);
    }
    levels
}

/// Uploads an sRGB texture with its mip chain.
pub fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    img: &RgbaImage,
    alpha_cutoff: Option<f32>,
    label: &str,
) -> wgpu::Texture {
    let levels = mip_chain(img, alpha_cutoff);
    let tex = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: img.width().max(1), height: img.height().max(1), depth_or_array_layers: 1 },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (i, l) in levels.iter().enumerate() {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &tex,
                mip_level: i as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            l.as_raw(),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * l.width()),
                rows_per_image: Some(l.height()),
            },
            wgpu::Extent3d { width: l.width(), height: l.height(), depth_or_array_layers: 1 },
        );
    }
    tex
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mips_keep_alpha_coverage() {
        let leaf = sylva_plants::texture::leaf(1, sylva_plants::texture::LEAF_GREEN);
        let levels = mip_chain(&leaf, Some(0.5));
        let c0 = coverage(&levels[0], 128);
        for l in &levels[1..5] {
            assert!((coverage(l, 128) - c0).abs() < 0.08, "{} vs {c0}", coverage(l, 128));
        }
        assert_eq!(levels.last().map(|l| l.dimensions()), Some((1, 1)));
    }
}
