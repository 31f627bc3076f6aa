//! Image error metrics and image helpers shared by the benches and the tests: mean FLIP,
//! RMSE, mean absolute difference, box filtering in linear light, side-by-side montages.

use image::RgbaImage;

/// Mean FLIP error of `b` against the reference `a` (sRGB, default viewing distance).
pub fn flip_mean(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let rgb = |i: &RgbaImage| i.pixels().flat_map(|p| [p.0[0], p.0[1], p.0[2]]).collect::<Vec<u8>>();
    let (w, h) = a.dimensions();
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(a));
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(b));
    let err = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&err).mean() as f64
}

/// FLIP error of `b` against the reference `a` per pixel (row by row), for means over parts
/// of a frame.
pub fn flip_map(a: &RgbaImage, b: &RgbaImage) -> Vec<f32> {
    let rgb = |i: &RgbaImage| i.pixels().flat_map(|p| [p.0[0], p.0[1], p.0[2]]).collect::<Vec<u8>>();
    let (w, h) = a.dimensions();
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(a));
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(b));
    nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec()
}

/// Root-mean-square difference of the colour channels, 0..1.
pub fn rmse(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let mut s = 0.0f64;
    for (p, q) in a.pixels().zip(b.pixels()) {
        for k in 0..3 {
            let d = (p.0[k] as f64 - q.0[k] as f64) / 255.0;
            s += d * d;
        }
    }
    (s / (a.width() * a.height() * 3).max(1) as f64).sqrt()
}

/// Mean absolute difference of the colour channels, in 8-bit levels.
pub fn mean_abs(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let s: u64 =
        a.pixels().zip(b.pixels()).map(|(p, q)| (0..3).map(|k| p.0[k].abs_diff(q.0[k]) as u64).sum::<u64>()).sum();
    s as f64 / (a.width() * a.height() * 3).max(1) as f64
}

/// Box-filters an sRGB image by `k` a side, averaging linear light.
pub fn box_down(img: &RgbaImage, k: u32) -> RgbaImage {
    let lin = |c: u8| {
        let c = c as f64 / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    };
    let enc = |c: f64| {
        let s = if c <= 0.0031308 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
        (s.clamp(0.0, 1.0) * 255.0).round() as u8
    };
    RgbaImage::from_fn(img.width() / k, img.height() / k, |x, y| {
        let mut sum = [0.0f64; 3];
        for dy in 0..k {
            for dx in 0..k {
                let p = img.get_pixel(x * k + dx, y * k + dy).0;
                (0..3).for_each(|c| sum[c] += lin(p[c]));
            }
        }
        let n = (k * k) as f64;
        image::Rgba([enc(sum[0] / n), enc(sum[1] / n), enc(sum[2] / n), 255])
    })
}

/// `a`, `b` and their difference (×4) side by side.
pub fn side_by_side(a: &RgbaImage, b: &RgbaImage) -> RgbaImage {
    let (w, h) = a.dimensions();
    let mut out = RgbaImage::new(w * 3, h);
    image::imageops::overlay(&mut out, a, 0, 0);
    image::imageops::overlay(&mut out, b, w as i64, 0);
    let diff = RgbaImage::from_fn(w, h, |x, y| {
        let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
        let d = |k: usize| (p.0[k].abs_diff(q.0[k]) as u32 * 4).min(255) as u8;
        image::Rgba([d(0), d(1), d(2), 255])
    });
    image::imageops::overlay(&mut out, &diff, 2 * w as i64, 0);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_are_zero_on_equal_images_and_grow_with_the_difference() {
        let a = RgbaImage::from_pixel(16, 8, image::Rgba([100, 150, 200, 255]));
        let b = RgbaImage::from_pixel(16, 8, image::Rgba([110, 150, 200, 255]));
        let c = RgbaImage::from_pixel(16, 8, image::Rgba([200, 150, 200, 255]));
        assert_eq!((flip_mean(&a, &a), rmse(&a, &a), mean_abs(&a, &a)), (0.0, 0.0, 0.0));
        assert!((mean_abs(&a, &b) - 10.0 / 3.0).abs() < 1e-12);
        assert!(flip_mean(&a, &c) > flip_mean(&a, &b) && rmse(&a, &c) > rmse(&a, &b));
    }

    #[test]
    fn box_filter_averages_linear_light() {
        // Black and white in a checkerboard average to linear 0.5: sRGB 188, not 128.
        let img = RgbaImage::from_fn(4, 4, |x, y| {
            let v = if (x + y) % 2 == 0 { 255 } else { 0 };
            image::Rgba([v, v, v, 255])
        });
        let d = box_down(&img, 2);
        assert_eq!(d.dimensions(), (2, 2));
        assert!(d.pixels().all(|p| p.0[0] == 188), "{:?}", d.get_pixel(0, 0));
    }
}
