//! The ground region of a view and what is measured over it: the pixels where the truth shows
//! the terrain or its ground cover (from the truth's own geometry drawn in the surface view),
//! FLIP over them, their mean linear colour and their change from one frame to the next.

use image::RgbaImage;

use crate::report::image_metrics::flip_map;

/// Which pixels of a frame are ground, row by row.
#[derive(Debug, Clone)]
pub struct Region(pub Vec<bool>);

impl Region {
    /// The ground pixels of a frame drawn in `DebugView::Surface` on the 8-bit path: pure
    /// green is the terrain or its cover; red a plant; anything else the sky.
    pub fn from_surface(img: &RgbaImage) -> Self {
        Self(img.pixels().map(|p| p.0[1] > 200 && p.0[0] < 40 && p.0[2] < 40).collect())
    }

    /// Share of the frame that is ground.
    pub fn share(&self) -> f64 {
        self.0.iter().filter(|g| **g).count() as f64 / self.0.len().max(1) as f64
    }

    /// Pixels in both regions.
    pub fn and(&self, other: &Region) -> Region {
        Region(self.0.iter().zip(&other.0).map(|(a, b)| *a && *b).collect())
    }
}

fn linear(c: u8) -> f64 {
    let c = c as f64 / 255.0;
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// Mean FLIP of `img` against `truth` over the region (NaN where it is empty).
pub fn region_flip(truth: &RgbaImage, img: &RgbaImage, region: &Region) -> f64 {
    let map = flip_map(truth, img);
    let (mut sum, mut n) = (0.0f64, 0usize);
    for (e, g) in map.iter().zip(&region.0) {
        if *g {
            sum += *e as f64;
            n += 1;
        }
    }
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

/// Mean linear RGB over the region.
pub fn region_mean(img: &RgbaImage, region: &Region) -> [f64; 3] {
    let (mut sum, mut n) = ([0.0f64; 3], 0usize);
    for (p, g) in img.pixels().zip(&region.0) {
        if *g {
            (0..3).for_each(|c| sum[c] += linear(p.0[c]));
            n += 1;
        }
    }
    sum.map(|s| s / n.max(1) as f64)
}

/// The largest relative difference of `mean` from `truth` over the channels.
pub fn colour_error(truth: [f64; 3], mean: [f64; 3]) -> f64 {
    (0..3).map(|c| (mean[c] - truth[c]).abs() / truth[c].max(1e-6)).fold(0.0, f64::max)
}

/// Mean absolute difference of `a` and `b` over the region, in 8-bit levels.
pub fn region_change(a: &RgbaImage, b: &RgbaImage, region: &Region) -> f64 {
    let (mut sum, mut n) = (0u64, 0u64);
    for ((p, q), g) in a.pixels().zip(b.pixels()).zip(&region.0) {
        if *g {
            sum += (0..3).map(|k| p.0[k].abs_diff(q.0[k]) as u64).sum::<u64>();
            n += 3;
        }
    }
    sum as f64 / n.max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> RgbaImage {
        RgbaImage::from_fn(w, h, |x, y| {
            let c = f(x, y);
            image::Rgba([c[0], c[1], c[2], 255])
        })
    }

    /// Green is ground, red and sky colours are not; the measures see the region alone.
    #[test]
    fn the_region_is_the_green_of_the_surface_view_and_measures_only_it() {
        let surface = img(4, 2, |x, _| {
            if x < 2 {
                [0, 255, 0]
            } else if x == 2 {
                [255, 0, 0]
            } else {
                [180, 200, 230]
            }
        });
        let r = Region::from_surface(&surface);
        assert_eq!(r.0, vec![true, true, false, false, true, true, false, false]);
        assert_eq!(r.share(), 0.5);
        let a = img(4, 2, |x, _| if x < 2 { [100, 100, 100] } else { [0, 0, 0] });
        let b = img(4, 2, |x, _| if x < 2 { [110, 100, 100] } else { [255, 255, 255] });
        assert!((region_change(&a, &b, &r) - 10.0 / 3.0).abs() < 1e-9);
        let (ma, mb) = (region_mean(&a, &r), region_mean(&b, &r));
        let e = colour_error(ma, mb);
        assert!(e > 0.1 && e < 0.25, "red differs by about 18 % in linear light: {e}");
        assert_eq!(region_flip(&a, &a, &r), 0.0);
        assert!(region_flip(&a, &b, &Region(vec![false; 8])).is_nan());
    }
}
