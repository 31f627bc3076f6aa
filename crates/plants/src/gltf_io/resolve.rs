//! Where the bytes of a glTF come from: the GLB container, `data:` URIs and files that
//! stay inside the model's folder. Everything else is refused with the offending URI.

use std::path::{Path, PathBuf};

use base64::Engine;

use super::LoadLimits;

/// The JSON and optional BIN chunk of a GLB, checked against the real byte count.
pub struct GlbChunks<'a> {
    /// The JSON chunk.
    pub json: &'a [u8],
    /// The BIN chunk, if present.
    pub bin: Option<&'a [u8]>,
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4).map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// Splits a GLB into its chunks; every length is checked against the data actually there.
pub fn split_glb(bytes: &[u8]) -> Result<GlbChunks<'_>, String> {
    if bytes.len() < 12 {
        return Err(format!("GLB is {} bytes, shorter than its 12-byte header", bytes.len()));
    }
    let version = u32_at(bytes, 4).unwrap_or(0);
    if version != 2 {
        return Err(format!("GLB version {version} is not supported (only 2)"));
    }
    let length = u32_at(bytes, 8).unwrap_or(0) as usize;
    if length > bytes.len() {
        return Err(format!("GLB header claims {length} bytes but the file has {}", bytes.len()));
    }
    if length < 20 {
        return Err(format!("GLB length {length} leaves no room for the JSON chunk"));
    }
    let data = &bytes[..length];
    let mut at = 12;
    let mut chunks = Vec::new();
    while at < data.len() {
        let (Some(len), Some(kind)) = (u32_at(data, at), u32_at(data, at + 4)) else {
            return Err(format!("GLB chunk header at byte {at} is truncated"));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&e| e <= data.len())
            .ok_or_else(|| format!("GLB chunk at byte {at} claims {len} bytes, past the end of the file"))?;
        chunks.push((kind, &data[start..end]));
        at = end;
    }
    const JSON: u32 = 0x4E4F_534A;
    const BIN: u32 = 0x004E_4942;
    match chunks.first() {
        Some((JSON, json)) => {
            let bin = chunks.iter().skip(1).find(|(k, _)| *k == BIN).map(|(_, b)| *b);
            if chunks.iter().filter(|(k, _)| *k == BIN).count() > 1 {
                return Err("GLB has more than one BIN chunk".into());
            }
            Ok(GlbChunks { json, bin })
        }
        _ => Err("GLB does not start with a JSON chunk".into()),
    }
}

/// Resolves URIs relative to the model's folder, never outside it.
pub struct Resolver {
    /// Canonical folder of the model; `None` for a model from memory (only embedded data).
    pub base: Option<PathBuf>,
    /// Size limits.
    pub limits: LoadLimits,
}

impl Resolver {
    /// The bytes a URI names. `what` names the referencing object for error messages.
    pub fn fetch(&self, uri: &str, what: &str) -> Result<Vec<u8>, String> {
        if let Some(rest) = uri.strip_prefix("data:") {
            return self.data_uri(rest, what);
        }
        let bad = |why: &str| format!("{what} URI `{}`: {why}", shorten(uri));
        if uri.contains(':') || uri.starts_with('/') || uri.starts_with('\\') {
            return Err(bad("only relative paths and data: URIs are allowed"));
        }
        let decoded = percent_encoding::percent_decode_str(uri)
            .decode_utf8()
            .map_err(|_| bad("percent escapes do not decode to UTF-8"))?;
        if uri.split('%').skip(1).any(|s| s.len() < 2 || !s.as_bytes()[..2].iter().all(u8::is_ascii_hexdigit)) {
            return Err(bad("malformed percent escape"));
        }
        let rel = Path::new(decoded.as_ref());
        if rel.is_absolute() || decoded.contains(':') || decoded.starts_with('\\') {
            return Err(bad("resolves to an absolute path"));
        }
        let base = self.base.as_ref().ok_or_else(|| bad("external files need a model folder"))?;
        let full = base.join(rel);
        let canon = full.canonicalize().map_err(|e| bad(&format!("cannot open: {e}")))?;
        if !canon.starts_with(base) {
            return Err(bad("points outside the model's folder"));
        }
        crate::files::read_limited(&canon, self.limits.max_file_bytes).map_err(|e| bad(&e.to_string()))
    }

    fn data_uri(&self, rest: &str, what: &str) -> Result<Vec<u8>, String> {
        let (header, payload) =
            rest.split_once(',').ok_or_else(|| format!("{what} data: URI has no `,` before its payload"))?;
        if !header.ends_with(";base64") {
            return Err(format!("{what} data: URI is not base64 (`{}`)", shorten(header)));
        }
        let max_encoded = self.limits.max_file_bytes.saturating_mul(4) / 3 + 4;
        if payload.len() as u64 > max_encoded {
            return Err(format!("{what} data: URI is larger than the limit of {} bytes", self.limits.max_file_bytes));
        }
        base64::engine::general_purpose::STANDARD
            .decode(payload.trim_end())
            .map_err(|e| format!("{what} data: URI is not valid base64: {e}"))
    }
}

/// The first 80 characters of a possibly huge string, for error messages.
fn shorten(s: &str) -> String {
    if s.chars().count() <= 80 { s.to_owned() } else { format!("{}…", s.chars().take(80).collect::<String>()) }
}
