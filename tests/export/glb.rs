//! Reading GLBs back in the export tests, and the Khronos validator.

/// The JSON and BIN chunks of a GLB.
pub fn chunks(glb: &[u8]) -> (serde_json::Value, &[u8]) {
    assert_eq!(&glb[..4], b"glTF");
    let u32_at = |i: usize| u32::from_le_bytes(glb[i..i + 4].try_into().unwrap()) as usize;
    let json_len = u32_at(12);
    let json = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let bin_len = u32_at(bin_at);
    assert_eq!(&glb[bin_at + 4..bin_at + 8], b"BIN\0");
    (json, &glb[bin_at + 8..bin_at + 8 + bin_len])
}

/// The GLB with its JSON chunk replaced by `json` (padded with spaces, lengths rewritten).
pub fn with_json(glb: &[u8], json: &serde_json::Value) -> Vec<u8> {
    let (_, bin) = chunks(glb);
    let mut text = serde_json::to_vec(json).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    out
}

/// The vectors of accessor `a` as floats (stored as floats, or as normalized shorts as the
/// instance rotations are).
pub fn floats<const N: usize>(json: &serde_json::Value, bin: &[u8], a: usize) -> Vec<[f32; N]> {
    let acc = &json["accessors"][a];
    let view = &json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap() as usize;
    let n = acc["count"].as_u64().unwrap() as usize;
    let value = |i: usize, k: usize| match acc["componentType"].as_u64() {
        Some(5126) => f32::from_le_bytes(bin[start + (i * N + k) * 4..][..4].try_into().unwrap()),
        Some(5122) => {
            assert_eq!(acc["normalized"], true);
            (i16::from_le_bytes(bin[start + (i * N + k) * 2..][..2].try_into().unwrap()) as f32 / 32767.0).max(-1.0)
        }
        other => panic!("accessor {a}: component type {other:?}"),
    };
    (0..n).map(|i| std::array::from_fn(|k| value(i, k))).collect()
}

/// The folder with `node_modules/gltf-validator` and loaders.gl (`SYLVA_GLTF_VALIDATOR`;
/// CI installs them and requires them), or `None` where they are not installed.
pub fn npm_tools() -> Option<std::path::PathBuf> {
    let Some(npm) = std::env::var_os("SYLVA_GLTF_VALIDATOR") else {
        assert!(std::env::var_os("CI").is_none(), "CI must set SYLVA_GLTF_VALIDATOR (see .ci/run)");
        eprintln!("SYLVA_GLTF_VALIDATOR not set: the Khronos validator and loaders.gl are not run");
        return None;
    };
    Some(npm.into())
}

/// Runs the Khronos validator over `glb`: 0 errors, 0 warnings.
pub fn validate(glb: &[u8]) {
    // One folder a call: the tests run in parallel.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("sylva-export-{}-{call}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("scene.glb"), glb).unwrap();
    validate_dir(&dir);
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs the Khronos validator over every GLB in `dir`, the buffers and images they name read
/// from beside them: 0 errors, 0 warnings in each. Gives the number of files validated.
pub fn validate_dir(dir: &std::path::Path) -> usize {
    let Some(npm) = npm_tools() else { return 0 };
    let script = r#"
const v = require(process.argv[1] + "/node_modules/gltf-validator");
const fs = require("fs"), path = require("path");
const dir = process.argv[2];
(async () => {
  const bad = [];
  let n = 0;
  for (const f of fs.readdirSync(dir).filter((f) => f.endsWith(".glb"))) {
    const r = await v.validateBytes(new Uint8Array(fs.readFileSync(path.join(dir, f))), {
      externalResourceFunction: (uri) => Promise.resolve(new Uint8Array(fs.readFileSync(path.join(dir, path.basename(decodeURIComponent(uri)))))),
    });
    n++;
    if (r.issues.numErrors || r.issues.numWarnings) {
      bad.push(f + ": " + r.issues.messages.filter((m) => m.severity < 2).map((m) => m.code + " " + (m.pointer || "") + " " + m.message).join("; "));
    }
  }
  console.log(JSON.stringify([n, bad]));
})().catch((e) => { console.error(e); process.exit(1); });
"#;
    let out = std::process::Command::new("node").arg("-e").arg(script).arg(&npm).arg(dir).output().expect("node");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(r[1].as_array().unwrap().is_empty(), "validator: {}", r[1]);
    r[0].as_u64().unwrap() as usize
}
