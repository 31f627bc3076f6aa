//! Digital elevation models: single-band GeoTIFFs georeferenced by their own tags, and
//! greyscale PNGs georeferenced by the scene file.

use std::io::Cursor;
use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use glam::Vec2;
use sylva_population::{Heightfield, MAX_SAMPLES};

mod chunks;

use chunks::{Heights, decode_chunks, tiled_lzw};
use tiff::decoder::{Decoder, Limits};
use tiff::tags::Tag;

/// Largest DEM file read, bytes.
const MAX_DEM_BYTES: u64 = 2 << 30;

/// Where a DEM's samples lie in the scene's CRS: the centre of sample (0, 0) (the north-west
/// one) and the spacing of samples east and south, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Georef {
    /// Easting and northing of sample (0, 0).
    pub first: (f64, f64),
    /// Metres between samples east and south.
    pub spacing: (f64, f64),
}

/// A loaded DEM.
#[derive(Debug, Clone)]
pub struct Dem {
    /// The heights.
    pub heights: Heightfield,
    /// Where they lie.
    pub georef: Georef,
    /// EPSG code of the CRS, where the file names one.
    pub epsg: Option<u32>,
    /// Samples that were nodata and were filled from their neighbours.
    pub nodata_filled: usize,
    /// Of those, samples at ±f32::MAX (GDAL's usual nodata) in a file without a GDAL_NODATA
    /// tag, taken as nodata (`scene info` warns of them).
    pub extreme_as_nodata: usize,
}

impl Dem {
    /// Easting and northing of the centre of the sample grid.
    pub fn center(&self) -> (f64, f64) {
        let (c, r) = (self.heights.cols() as f64 - 1.0, self.heights.rows() as f64 - 1.0);
        let g = &self.georef;
        (g.first.0 + c * 0.5 * g.spacing.0, g.first.1 - r * 0.5 * g.spacing.1)
    }

    /// West, south, east, north edges of the sample grid (sample centres).
    pub fn bounds(&self) -> [f64; 4] {
        let (c, r) = (self.heights.cols() as f64 - 1.0, self.heights.rows() as f64 - 1.0);
        let g = &self.georef;
        [g.first.0, g.first.1 - r * g.spacing.1, g.first.0 + c * g.spacing.0, g.first.1]
    }
}

/// How the scene file georeferences a PNG heightmap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PngGeoref {
    /// Easting and northing of the image's upper-left corner.
    pub origin: (f64, f64),
    /// Metres per pixel.
    pub pixel_size: f64,
    /// Metres per grey level.
    pub height_scale: f64,
    /// Height of grey level 0, metres.
    pub height_offset: f64,
}

/// Loads a DEM: a GeoTIFF (`.tif`, `.tiff`) or a greyscale PNG with `png` georeferencing.
pub fn load_dem(path: &Path, png: Option<PngGeoref>) -> Result<Dem> {
    let name = path.display().to_string();
    let bytes = sylva_plants::files::read_limited(path, MAX_DEM_BYTES).with_context(|| name.clone())?;
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let is_tiff = bytes.starts_with(b"II*\0") || bytes.starts_with(b"MM\0*") || bytes.starts_with(b"II+\0");
    if is_tiff {
        ensure!(png.is_none(), "{name}: a GeoTIFF carries its own georeference; remove origin/pixel_size");
        read_geotiff(&bytes).with_context(|| name)
    } else if bytes.starts_with(b"\x89PNG") {
        let g = png.with_context(|| {
            format!(
                "{name}: a PNG heightmap needs `origin`, `pixel_size`, `height_scale` and `height_offset` in [terrain]"
            )
        })?;
        read_png(&bytes, g).with_context(|| name)
    } else {
        bail!("{name}: not a GeoTIFF or PNG (extension `{ext}`)")
    }
}

fn read_png(bytes: &[u8], g: PngGeoref) -> Result<Dem> {
    ensure!(g.pixel_size.is_finite() && g.pixel_size > 0.0, "pixel_size {} must be positive", g.pixel_size);
    ensure!(g.height_scale.is_finite() && g.height_offset.is_finite(), "height_scale and height_offset must be finite");
    ensure!(g.origin.0.is_finite() && g.origin.1.is_finite(), "origin must be finite");
    let mut reader = image::ImageReader::with_format(Cursor::new(bytes), image::ImageFormat::Png);
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_SAMPLES * 2);
    reader.limits(limits);
    let img = reader.decode().context("PNG")?;
    let (w, h) = (img.width(), img.height());
    ensure!(w as u64 * h as u64 <= MAX_SAMPLES, "{w}×{h}: more than {MAX_SAMPLES} samples");
    let values: Vec<f32> = match img {
        image::DynamicImage::ImageLuma16(i) => i.into_raw().into_iter().map(|v| v as f32).collect(),
        image::DynamicImage::ImageLuma8(i) => i.into_raw().into_iter().map(|v| v as f32).collect(),
        other => bail!("{:?} PNG: a heightmap must be greyscale (8 or 16 bits)", other.color()),
    };
    let heights = values.into_iter().map(|v| (v as f64 * g.height_scale + g.height_offset) as f32).collect();
    let ps = g.pixel_size;
    let georef = Georef { first: (g.origin.0 + ps * 0.5, g.origin.1 - ps * 0.5), spacing: (ps, ps) };
    let hf = Heightfield::new(w, h, Vec2::splat(ps as f32), heights)?;
    Ok(Dem { heights: hf, georef, epsg: None, nodata_filled: 0, extreme_as_nodata: 0 })
}

/// GeoKeys read from the GeoKeyDirectory (inline SHORT values only, which is where these live).
struct GeoKeys(Vec<(u16, u16)>);

impl GeoKeys {
    fn get(&self, key: u16) -> Option<u16> {
        self.0.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
    }
}

const RASTER_TYPE: u16 = 1025;
const PIXEL_IS_POINT: u16 = 2;
const GEOGRAPHIC_TYPE: u16 = 2048;
const PROJECTED_TYPE: u16 = 3072;
const MODEL_TYPE: u16 = 1024;
const MODEL_GEOGRAPHIC: u16 = 2;

fn read_geotiff(bytes: &[u8]) -> Result<Dem> {
    let mut limits = Limits::default();
    limits.decoding_buffer_size = (MAX_SAMPLES * 8) as usize;
    limits.intermediate_buffer_size = 256 << 20;
    let mut d = Decoder::new(Cursor::new(bytes)).context("TIFF")?.with_limits(limits);
    let (w, h) = d.dimensions().context("TIFF dimensions")?;
    ensure!(w as u64 * h as u64 <= MAX_SAMPLES, "{w}×{h}: more than {MAX_SAMPLES} samples");
    let samples: u16 = d.find_tag_unsigned(Tag::SamplesPerPixel)?.unwrap_or(1);
    ensure!(samples == 1, "{samples} bands: a DEM must have one (gdal_translate -b 1 selects the first)");

    let keys = match d.find_tag(Tag::GeoKeyDirectoryTag)? {
        Some(v) => {
            let v = v.into_u16_vec().context("GeoKeyDirectory")?;
            let n = v.get(3).copied().unwrap_or(0) as usize;
            GeoKeys(v.chunks_exact(4).skip(1).take(n).filter(|e| e[1] == 0).map(|e| (e[0], e[3])).collect())
        }
        None => GeoKeys(Vec::new()),
    };
    if keys.get(MODEL_TYPE) == Some(MODEL_GEOGRAPHIC) {
        let code = keys.get(GEOGRAPHIC_TYPE).map_or(String::new(), |c| format!(" (EPSG:{c})"));
        bail!("geographic DEM{code} in degrees: reproject it to a metric CRS, e.g. gdalwarp -t_srs EPSG:25832");
    }
    let epsg = keys.get(PROJECTED_TYPE).filter(|&c| c != 0 && c != 32767).map(u32::from);
    let point = keys.get(RASTER_TYPE) == Some(PIXEL_IS_POINT);

    // Raster (i, j) → model (x, y): x = a + i·sx, y = b − j·sy.
    let (a, b, sx, sy) = if let Some(m) = d.find_tag(Tag::ModelTransformationTag)? {
        let m = m.into_f64_vec().context("ModelTransformation")?;
        ensure!(m.len() == 16, "ModelTransformation: {} values where 16 are expected", m.len());
        ensure!(m[1] == 0.0 && m[4] == 0.0, "a rotated raster: warp it north-up first (gdalwarp)");
        (m[3], m[7], m[0], -m[5])
    } else {
        let scale = d
            .find_tag(Tag::ModelPixelScaleTag)?
            .context("no ModelPixelScale or ModelTransformation tag: not a GeoTIFF")?;
        let scale = scale.into_f64_vec().context("ModelPixelScale")?;
        let tie = d.find_tag(Tag::ModelTiepointTag)?.context("no ModelTiepoint tag")?.into_f64_vec()?;
        ensure!(scale.len() >= 2 && tie.len() >= 6, "ModelPixelScale/ModelTiepoint too short");
        (tie[3] - tie[0] * scale[0], tie[4] + tie[1] * scale[1], scale[0], scale[1])
    };
    ensure!(
        [a, b, sx, sy].iter().all(|v| v.is_finite()) && sx > 0.0 && sy > 0.0,
        "pixel size {sx} × {sy}: must be positive (a south-up raster is not supported)"
    );
    // PixelIsArea: raster (0, 0) is the corner of the first pixel, its sample at (0.5, 0.5).
    let half = if point { 0.0 } else { 0.5 };
    let georef = Georef { first: (a + half * sx, b - half * sy), spacing: (sx, sy) };

    let nodata = match d.find_tag(Tag::GdalNodata)? {
        Some(v) => {
            let s = v.into_string().context("GDAL_NODATA")?;
            let s = s.trim_matches(char::from(0)).trim();
            Some(s.parse::<f64>().with_context(|| format!("GDAL_NODATA `{s}` is not a number"))?)
        }
        None => None,
    };
    // Decoded chunk by chunk straight into the final f32 heights (NaN where nodata): the peak
    // is the file and the heights, not a second copy of the raster (a strip as large as the
    // raster is decoded in place, see `chunks`).
    let mut sink = Heights { heights: vec![f32::NAN; w as usize * h as usize], nodata, extreme: 0 };
    match decode_chunks(&mut d, (w, h), bytes.len(), &mut sink) {
        // tiff 0.11 fails on GDAL's tiled LZW with partial edge tiles (image-rs/image-tiff#395):
        // those tiles are decoded here instead.
        Err(e) if format!("{e:#}").contains("lzw end code") => {
            tiled_lzw(bytes, w, h, &mut |i, v| sink.put(i, v)).context("TIFF image data")?
        }
        other => other?,
    }
    let Heights { mut heights, extreme, .. } = sink;
    let (lo, hi) = ELEVATIONS;
    if let Some(i) = heights.iter().position(|&v| !v.is_nan() && !(lo..=hi).contains(&v)) {
        bail!(
            "elevations must lie in {lo}..{hi} m: sample ({}, {}) is {} m (a nodata value without a GDAL_NODATA tag? set it with gdal_edit.py -a_nodata)",
            i % w as usize,
            i / w as usize,
            crate::inventory::short_f32(heights[i])
        );
    }
    let nodata_filled = fill_nodata(&mut heights, w as usize, h as usize)?;
    let hf = Heightfield::new(w, h, Vec2::new(sx as f32, sy as f32), heights)?;
    Ok(Dem { heights: hf, georef, epsg, nodata_filled, extreme_as_nodata: extreme })
}

/// Elevations a DEM sample or an inventory's `z` may have, metres: the deepest ocean trench
/// to above the highest summit.
pub const ELEVATIONS: (f32, f32) = (-12_000.0, 9_000.0);

/// Fills nodata samples (NaN) from their valid neighbours, ring by ring inward (each filled
/// sample is the mean of the valid ones among its 8 neighbours). Returns how many were filled.
fn fill_nodata(h: &mut [f32], w: usize, rows: usize) -> Result<usize> {
    let mut todo: Vec<usize> = (0..h.len()).filter(|&i| h[i].is_nan()).collect();
    let missing = todo.len();
    if missing == 0 {
        return Ok(0);
    }
    ensure!(missing < h.len(), "every sample is nodata");
    while !todo.is_empty() {
        let mut filled = Vec::new();
        let mut rest = Vec::new();
        for &i in &todo {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            let (mut sum, mut n) = (0.0f64, 0u32);
            for (dx, dy) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < rows {
                    let v = h[ny as usize * w + nx as usize];
                    if !v.is_nan() {
                        sum += v as f64;
                        n += 1;
                    }
                }
            }
            if n > 0 { filled.push((i, (sum / n as f64) as f32)) } else { rest.push(i) }
        }
        for (i, v) in filled {
            h[i] = v;
        }
        todo = rest;
    }
    Ok(missing)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodata_is_filled_from_neighbours() {
        let mut h = vec![1.0, 2.0, 3.0, 4.0, f32::NAN, 6.0, 7.0, 8.0, 9.0];
        assert_eq!(fill_nodata(&mut h, 3, 3).unwrap(), 1);
        assert_eq!(h[4], 5.0);
        // A hole two samples deep is filled ring by ring.
        let mut h = vec![f32::NAN; 25];
        h[0] = 10.0;
        assert_eq!(fill_nodata(&mut h, 5, 5).unwrap(), 24);
        assert!(h.iter().all(|&v| v == 10.0));
        assert!(fill_nodata(&mut [f32::NAN; 4], 2, 2).is_err());
    }
}
