//! Decoding a GeoTIFF's strips and tiles into a DEM's f32 heights, with no second copy of
//! the raster: a strip is decoded into its own rows of the heights (samples narrower than
//! f32 into their tail, then widened forward in place), other chunks one at a time.

use std::io::Cursor;

use anyhow::{Context, Result, bail, ensure};
use tiff::decoder::{Decoder, DecodingResult};
use tiff::tags::Tag;

/// The heights being decoded, NaN where a sample is nodata, and how many samples were
/// ±f32::MAX (GDAL's usual nodata, written without a GDAL_NODATA tag).
pub(super) struct Heights {
    /// Row-major heights, one per sample.
    pub(super) heights: Vec<f32>,
    /// The GDAL_NODATA value, if any.
    pub(super) nodata: Option<f64>,
    /// Samples taken as nodata for being ±f32::MAX.
    pub(super) extreme: usize,
}

impl Heights {
    /// The height a decoded sample stands for (NaN: nodata), counting extreme values.
    fn value(&mut self, v: f64) -> f32 {
        let far = v.abs() >= f32::MAX as f64;
        self.extreme += (far && v.is_finite()) as usize;
        let missing = !v.is_finite() || far || self.nodata.is_some_and(|n| v == n || (n.is_nan() && v.is_nan()));
        if missing { f32::NAN } else { v as f32 }
    }

    /// Sets sample `i` from a decoded value.
    pub(super) fn put(&mut self, i: usize, v: f64) {
        let h = self.value(v);
        self.heights[i] = h;
    }

    /// Classifies samples decoded in place as heights (nodata to NaN).
    fn classify(&mut self, range: std::ops::Range<usize>) {
        for i in range {
            let v = self.heights[i] as f64;
            self.heights[i] = self.value(v);
        }
    }
}

/// Sample types a strip can be decoded as in place: at most four bytes, widened to f32.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SampleKind {
    U8,
    U16,
    I16,
    U32,
    I32,
    F32,
}

impl SampleKind {
    /// The image's sample type, if it is one of these.
    fn of(d: &mut Decoder<Cursor<&[u8]>>) -> Result<Option<SampleKind>> {
        let bits = d.find_tag_unsigned::<u16>(Tag::BitsPerSample)?.unwrap_or(1);
        let format = d.find_tag_unsigned::<u16>(Tag::SampleFormat)?.unwrap_or(1);
        Ok(match (format, bits) {
            (1, 8) => Some(SampleKind::U8),
            (1, 16) => Some(SampleKind::U16),
            (2, 16) => Some(SampleKind::I16),
            (1, 32) => Some(SampleKind::U32),
            (2, 32) => Some(SampleKind::I32),
            (3, 32) => Some(SampleKind::F32),
            _ => None,
        })
    }

    fn bytes(self) -> usize {
        match self {
            SampleKind::U8 => 1,
            SampleKind::U16 | SampleKind::I16 => 2,
            SampleKind::U32 | SampleKind::I32 | SampleKind::F32 => 4,
        }
    }

    /// Sample `b` (its native-endian bytes) as f32.
    fn widen(self, b: &[u8]) -> f32 {
        match self {
            SampleKind::U8 => b[0] as f32,
            SampleKind::U16 => u16::from_ne_bytes([b[0], b[1]]) as f32,
            SampleKind::I16 => i16::from_ne_bytes([b[0], b[1]]) as f32,
            SampleKind::U32 => u32::from_ne_bytes([b[0], b[1], b[2], b[3]]) as f32,
            SampleKind::I32 => i32::from_ne_bytes([b[0], b[1], b[2], b[3]]) as f32,
            SampleKind::F32 => f32::from_ne_bytes([b[0], b[1], b[2], b[3]]),
        }
    }
}

/// Decodes strip `i` into `rows` (its samples' heights, row-major): the samples go to the
/// tail of the rows' bytes and are widened to f32 from the front, each write landing on
/// bytes already read.
fn decode_strip_in_place(d: &mut Decoder<Cursor<&[u8]>>, i: u32, rows: &mut [f32], kind: SampleKind) -> Result<()> {
    let n = rows.len();
    let size = kind.bytes();
    let bytes: &mut [u8] = bytemuck::cast_slice_mut(rows);
    let start = 4 * n - size * n;
    d.read_chunk_bytes(i, &mut bytes[start..])?;
    if kind != SampleKind::F32 {
        for k in 0..n {
            let s = start + size * k;
            let v = kind.widen(&bytes[s..s + size]);
            bytes[4 * k..4 * k + 4].copy_from_slice(&v.to_ne_bytes());
        }
    }
    Ok(())
}

/// Decodes every strip or tile of the image into `put(sample index, value)`. A chunk that
/// lies past the end of the file is named with the file's size.
pub(super) fn decode_chunks(
    d: &mut Decoder<Cursor<&[u8]>>,
    (w, h): (u32, u32),
    file_len: usize,
    sink: &mut Heights,
) -> Result<()> {
    let tiled = matches!(d.get_chunk_type(), tiff::decoder::ChunkType::Tile);
    let (kind, offsets, counts) = if tiled {
        ("tile", Tag::TileOffsets, Tag::TileByteCounts)
    } else {
        ("strip", Tag::StripOffsets, Tag::StripByteCounts)
    };
    let offsets = d.get_tag_u64_vec(offsets).with_context(|| format!("{kind} offsets"))?;
    let counts = d.get_tag_u64_vec(counts).with_context(|| format!("{kind} byte counts"))?;
    let in_place = SampleKind::of(d)?;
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
        let (dw, dh) = d.chunk_data_dimensions(i);
        let (x0, y0) = if tiled { ((i % across) * cw, (i / across) * ch) } else { (0, i * ch) };
        let (dw, dh) = (dw.min(w.saturating_sub(x0)) as usize, dh.min(h.saturating_sub(y0)) as usize);
        if let Some(sample) = in_place.filter(|_| !tiled && dw == w as usize) {
            // A strip spans whole rows: decoded into its rows of the heights themselves.
            let at = y0 as usize * w as usize;
            let rows =
                sink.heights.get_mut(at..at + dw * dh).with_context(|| format!("strip {i} of {n}: past the raster"))?;
            decode_strip_in_place(d, i, rows, sample).with_context(|| format!("strip {i} of {n}"))?;
            sink.classify(at..at + dw * dh);
            continue;
        }
        let chunk = d.read_chunk(i).with_context(|| format!("{kind} {i} of {n}"))?;
        let row = |k: usize| (y0 as usize + k / dw) * w as usize + x0 as usize + k % dw;
        macro_rules! each {
            ($v:expr) => {{
                ensure!($v.len() >= dw * dh, "{kind} {i} of {n}: {} samples for {dw}×{dh}", $v.len());
                for (k, x) in $v.iter().take(dw * dh).enumerate() {
                    sink.put(row(k), *x as f64);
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
pub(super) fn tiled_lzw(bytes: &[u8], w: u32, h: u32, put: &mut impl FnMut(usize, f64)) -> Result<()> {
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
