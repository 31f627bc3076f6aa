//! Test files made here: GeoTIFFs written with the tiff crate's encoder.

use std::path::Path;

/// Writes a 1-band f32 GeoTIFF (deflate, strips) of `w`×`h` samples from `value(x, y)`.
pub fn write_f32_tiff(path: &Path, (w, h): (u32, u32), value: impl Fn(u32, u32) -> f32) {
    use tiff::encoder::{Compression, TiffEncoder, colortype::Gray32Float};
    use tiff::tags::Tag;
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut enc = TiffEncoder::new(file).unwrap().with_compression(Compression::Deflate(Default::default()));
    let mut img = enc.new_image::<Gray32Float>(w, h).unwrap();
    img.rows_per_strip(64).unwrap();
    img.encoder().write_tag(Tag::ModelPixelScaleTag, &[1.0f64, 1.0, 0.0][..]).unwrap();
    img.encoder().write_tag(Tag::ModelTiepointTag, &[0.0f64, 0.0, 0.0, 512_000.0, 5_400_000.0, 0.0][..]).unwrap();
    // GeoKeys: projected, PixelIsArea, EPSG:25832.
    let keys: [u16; 16] = [1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, 25832];
    img.encoder().write_tag(Tag::GeoKeyDirectoryTag, &keys[..]).unwrap();
    // All at once: tiff 0.11 compresses only through `write_data` (strips written one by one
    // are stored raw under a Deflate tag).
    let data: Vec<f32> =
        (0..w as u64 * h as u64).map(|k| value((k % w as u64) as u32, (k / w as u64) as u32)).collect();
    img.write_data(&data).unwrap();
}
