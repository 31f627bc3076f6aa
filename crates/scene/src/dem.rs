//! Digital elevation models: single-band GeoTIFFs georeferenced by their own tags, and
//! greyscale PNGs georeferenced by the scene file.

use std::io::Cursor;
use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use glam::Vec2;
use sylva_population::{Heightfield, MAX_SAMPLES};
use tiff::decoder::{Decoder, DecodingResult, Limits};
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
    // is the file, the heights and one strip or tile, not a second copy of the raster.
    let samples = w as usize * h as usize;
    let mut heights = vec![f32::NAN; samples];
    let mut extreme = 0usize;
    let mut put = |i: usize, v: f64| {
        // ±f32::MAX (GDAL's usual nodata, written without a GDAL_NODATA tag) is no elevation.
        let far = v.abs() >= f32::MAX as f64;
        extreme += (far && v.is_finite()) as usize;
        let missing = !v.is_finite() || far || nodata.is_some_and(|n| v == n || (n.is_nan() && v.is_nan()));
        heights[i] = if missing { f32::NAN } else { v as f32 };
    };
    match decode_chunks(&mut d, (w, h), bytes.len(), &mut put) {
        // tiff 0.11 fails on GDAL's tiled LZW with partial edge tiles (image-rs/image-tiff#395):
        // those tiles are decoded here instead.
        Err(e) if format!("{e:#}").contains("lzw end code") => {
            tiled_lzw(bytes, w, h, &mut put).context("TIFF image data")?
        }
        other => other?,
    }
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

/// Decodes every strip or tile of the image into `put(sample index, value)`. A chunk that
/// lies past the end of the file is named with the file's size.
fn decode_chunks(
    d: &mut Decoder<Cursor<&[u8]>>,
    (w, h): (u32, u32),
    file_len: usize,
    put: &mut impl FnMut(usize, f64),
) -> Result<()> {
    let tiled = matches!(d.get_chunk_type(), tiff::decoder::ChunkType::Tile);
    let (kind, offsets, counts) = if tiled {
        ("tile", Tag::TileOffsets, Tag::TileByteCounts)
    } else {
        ("strip", Tag::StripOffsets, Tag::StripByteCounts)
    };
    let offsets = d.get_tag_u64_vec(offsets).with_context(|| format!("{kind} offsets"))?;
    let counts = d.get_tag_u64_vec(counts).with_context(|| format!("{kind} byte counts"))?;
    let (cw, ch) = d.chunk_dimensions();
    ensure!(cw > 0 && ch > 0, "{kind} size {cw}×{ch}");
    let across = if tiled { w.div_ceil(cw) } else { 1 };
    let n = if tiled { across * h.div_ceil(ch) } else { h.div_ceil(ch) };
    ensure!(offsets.len() >= n as usize && counts.len() >= n as usize, "{} {kind}s listed, {n} needed", offsets.len());
    for i in 0..n {
        let (o, c) = (offsets[i as usize], counts[i as usize]);
        if o.saturating_add(c) > file_len as u64 {
            bail!(
                "{kind} {i} of {n} lies at bytes {o}..{}, past the end of the file ({file_len} bytes): the file is cut short",
                o.saturating_add(c)
            );
        }
        let chunk = d.read_chunk(i).with_context(|| format!("{kind} {i} of {n}"))?;
        let (dw, dh) = d.chunk_data_dimensions(i);
        let (x0, y0) = if tiled { ((i % across) * cw, (i / across) * ch) } else { (0, i * ch) };
        let (dw, dh) = (dw.min(w.saturating_sub(x0)) as usize, dh.min(h.saturating_sub(y0)) as usize);
        let row = |k: usize| (y0 as usize + k / dw) * w as usize + x0 as usize + k % dw;
        macro_rules! each {
            ($v:expr) => {{
                ensure!($v.len() >= dw * dh, "{kind} {i} of {n}: {} samples for {dw}×{dh}", $v.len());
                for (k, x) in $v.iter().take(dw * dh).enumerate() {
                    put(row(k), *x as f64);
                }
            }};
        }
        match &chunk {
            DecodingResult::U8(v) => each!(v),
            DecodingResult::U16(v) => each!(v),
            DecodingResult::I16(v) => each!(v),
            DecodingResult::U32(v) => each!(v),
            DecodingResult::I32(v) => each!(v),
            DecodingResult::F32(v) => each!(v),
            DecodingResult::F64(v) => each!(v),
            _ => bail!("sample format not supported (u8, u16, i16, u32, i32, f32, f64 are)"),
        }
    }
    Ok(())
}

/// Decodes a tiled LZW image tile by tile with weezl into `put(sample index, value)`, each
/// tile's stream read only as far as the tile's size (as libtiff does), with horizontal
/// differencing (predictor 2) undone.
fn tiled_lzw(bytes: &[u8], w: u32, h: u32, put: &mut impl FnMut(usize, f64)) -> Result<()> {
    let mut d = Decoder::new(Cursor::new(bytes))?;
    let (tw, th) = (d.get_tag_u32(Tag::TileWidth)? as usize, d.get_tag_u32(Tag::TileLength)? as usize);
    let offsets = d.get_tag_u64_vec(Tag::TileOffsets)?;
    let counts = d.get_tag_u64_vec(Tag::TileByteCounts)?;
    let bits = d.get_tag_u32(Tag::BitsPerSample)? as usize;
    let format = d.find_tag_unsigned::<u16>(Tag::SampleFormat)?.unwrap_or(1);
    let predictor = d.find_tag_unsigned::<u16>(Tag::Predictor)?.unwrap_or(1);
    ensure!(
        matches!(bits, 8 | 16 | 32) && predictor <= 2,
        "tiled LZW with {bits}-bit samples, predictor {predictor}: re-save with gdal_translate -co COMPRESS=DEFLATE"
    );
    ensure!(tw > 0 && th > 0 && tw * th <= 1 << 24, "tile size {tw}×{th}");
    let big = bytes.starts_with(b"MM");
    let (across, down) = ((w as usize).div_ceil(tw), (h as usize).div_ceil(th));
    ensure!(
        offsets.len() >= across * down && counts.len() >= across * down,
        "{} tiles listed, {} needed",
        offsets.len(),
        across * down
    );
    let bps = bits / 8;
    let mut tile = vec![0u8; tw * th * bps];
    for t in 0..across * down {
        let (o, c) = (offsets[t] as usize, counts[t] as usize);
        let src = bytes.get(o..o.saturating_add(c)).with_context(|| {
            format!(
                "tile {t} of {} lies at bytes {o}..{}, past the end of the file ({} bytes): the file is cut short",
                across * down,
                o.saturating_add(c),
                bytes.len()
            )
        })?;
        let mut dec = weezl::decode::Configuration::with_tiff_size_switch(weezl::BitOrder::Msb, 8).build();
        let (mut read, mut written) = (0, 0);
        while written < tile.len() {
            let r = dec.decode_bytes(&src[read..], &mut tile[written..]);
            (read, written) = (read + r.consumed_in, written + r.consumed_out);
            match r.status.map_err(|e| anyhow::anyhow!("LZW tile {t}: {e}"))? {
                weezl::LzwStatus::Ok => {}
                _ => break,
            }
        }
        ensure!(written == tile.len(), "LZW tile {t}: {written} of {} bytes", tile.len());
        let value = |k: usize| -> u64 {
            let b = &tile[k * bps..(k + 1) * bps];
            b.iter().enumerate().fold(0u64, |acc, (i, &x)| acc | (x as u64) << (8 * if big { bps - 1 - i } else { i }))
        };
        let mut samples: Vec<u64> = (0..tw * th).map(value).collect();
        if predictor == 2 {
            let mask = if bits == 64 { u64::MAX } else { (1u64 << bits) - 1 };
            for row in samples.chunks_mut(tw) {
                for i in 1..row.len() {
                    row[i] = row[i].wrapping_add(row[i - 1]) & mask;
                }
            }
        }
        let (tx, ty) = (t % across * tw, t / across * th);
        for y in 0..th.min(h as usize - ty) {
            for x in 0..tw.min(w as usize - tx) {
                let v = samples[y * tw + x];
                let value = match (format, bits) {
                    (3, 32) => f32::from_bits(v as u32) as f64,
                    (2, 8) => v as u8 as i8 as f64,
                    (2, 16) => v as u16 as i16 as f64,
                    (2, 32) => v as u32 as i32 as f64,
                    (1, _) => v as f64,
                    _ => bail!("sample format {format} with {bits} bits"),
                };
                put((ty + y) * w as usize + tx + x, value);
            }
        }
    }
    Ok(())
}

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
