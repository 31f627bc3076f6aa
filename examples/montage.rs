//! Tiles PNGs into one sheet: `montage OUT.png COLUMNS IN.png…` (for looking at figures).
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cols: u32 = args[2].parse().expect("columns");
    let imgs: Vec<image::RgbaImage> = args[3..].iter().map(|p| image::open(p).expect(p).to_rgba8()).collect();
    let (w, h) = imgs[0].dimensions();
    let rows = (imgs.len() as u32).div_ceil(cols);
    let mut sheet = image::RgbaImage::new(w * cols, h * rows);
    for (i, img) in imgs.iter().enumerate() {
        image::imageops::overlay(&mut sheet, img, ((i as u32 % cols) * w) as i64, ((i as u32 / cols) * h) as i64);
    }
    sheet.save(&args[1]).expect("save");
}
