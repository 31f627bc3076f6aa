//! Checks of a glTF document before any of its data is read: attribute names, references
//! between objects, buffer views against their buffers, and accessors against their views
//! (the validator's errors on data we use, without its panics).

use gltf::accessor::{DataType, Dimensions};

/// Attribute names the loader reads must be well formed (`TEXCOORD_0`, not `TEXCOORD_00`) and
/// texture coordinate sets continuous; the POSITION accessor must carry its bounds.
pub(super) fn check_semantics(raw: &serde_json::Value) -> Result<(), String> {
    for (mi, m) in raw["meshes"].as_array().into_iter().flatten().enumerate() {
        for (pi, p) in m["primitives"].as_array().into_iter().flatten().enumerate() {
            let what = format!("mesh {mi} primitive {pi}");
            let Some(attrs) = p["attributes"].as_object() else { continue };
            let mut sets = Vec::new();
            for name in attrs.keys() {
                if let Some(n) = name.strip_prefix("TEXCOORD_") {
                    let ok =
                        !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()) && (n == "0" || !n.starts_with('0'));
                    let k: Option<usize> = n.parse().ok();
                    match (ok, k) {
                        (true, Some(k)) => sets.push(k),
                        _ => return Err(format!("{what}: attribute `{name}` is not a valid semantic")),
                    }
                } else if (name.starts_with("POSITION") && name != "POSITION")
                    || (name.starts_with("NORMAL") && name != "NORMAL")
                {
                    return Err(format!("{what}: attribute `{name}` is not a valid semantic"));
                }
            }
            sets.sort_unstable();
            if sets.iter().enumerate().any(|(i, &k)| i != k) {
                return Err(format!("{what}: TEXCOORD sets {sets:?} are not continuous from 0"));
            }
            if let Some(pos) = attrs.get("POSITION").and_then(|v| v.as_u64()) {
                let acc = &raw["accessors"][pos as usize];
                if acc.is_object() && (!acc["min"].is_array() || !acc["max"].is_array()) {
                    return Err(format!("{what}: POSITION accessor {pos} has no min/max bounds"));
                }
            }
        }
    }
    Ok(())
}

/// Checks every reference the loader follows, so that the gltf crate's accessors (which
/// unwrap indices) cannot panic. We do not run gltf's own validation: it rejects files the
/// spec allows (accessors without bufferView, textures whose source is in an extension) and
/// panics on an unresolved POSITION accessor.
pub(super) fn check_refs(root: &gltf::json::Root) -> Result<(), String> {
    let (na, nv, nb) = (root.accessors.len(), root.buffer_views.len(), root.buffers.len());
    let (nm, nn, nt, ni, nmat) =
        (root.meshes.len(), root.nodes.len(), root.textures.len(), root.images.len(), root.materials.len());
    let oob = |what: String, i: usize, n: usize| format!("{what} refers to index {i}, but there are {n}");
    use gltf::json::validation::Checked;
    // gltf's accessors unwrap these enums; an out-of-range value must be an error here.
    for (i, a) in root.accessors.iter().enumerate() {
        if !matches!(a.component_type, Checked::Valid(_)) || !matches!(a.type_, Checked::Valid(_)) {
            return Err(format!("accessor {i} has an invalid componentType or type"));
        }
        if let Some(v) = a.buffer_view.filter(|v| v.value() >= nv) {
            return Err(oob(format!("accessor {i} bufferView"), v.value(), nv));
        }
        if let Some(sp) = &a.sparse {
            let (vi, vv) = (sp.indices.buffer_view.value(), sp.values.buffer_view.value());
            if vi >= nv || vv >= nv {
                return Err(oob(format!("accessor {i} sparse bufferView"), vi.max(vv), nv));
            }
        }
    }
    for (i, v) in root.buffer_views.iter().enumerate() {
        if v.buffer.value() >= nb {
            return Err(oob(format!("bufferView {i} buffer"), v.buffer.value(), nb));
        }
    }
    for (mi, mesh) in root.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let what = || format!("mesh {mi} primitive {pi}");
            let refs = prim.attributes.values().map(|i| i.value()).chain(prim.indices.iter().map(|i| i.value()));
            if let Some(bad) = refs.into_iter().find(|&i| i >= na) {
                return Err(oob(format!("{} accessor", what()), bad, na));
            }
            if !matches!(prim.mode, Checked::Valid(_)) {
                return Err(format!("{} has an invalid mode", what()));
            }
            if let Some(m) = prim.material.filter(|m| m.value() >= nmat) {
                return Err(oob(format!("{} material", what()), m.value(), nmat));
            }
        }
    }
    for (i, n) in root.nodes.iter().enumerate() {
        if let Some(m) = n.mesh.filter(|m| m.value() >= nm) {
            return Err(oob(format!("node {i} mesh"), m.value(), nm));
        }
        if let Some(c) = n.children.iter().flatten().find(|c| c.value() >= nn) {
            return Err(oob(format!("node {i} child"), c.value(), nn));
        }
    }
    for (i, sc) in root.scenes.iter().enumerate() {
        if let Some(n) = sc.nodes.iter().find(|n| n.value() >= nn) {
            return Err(oob(format!("scene {i} node"), n.value(), nn));
        }
    }
    if let Some(sc) = root.scene.filter(|s| s.value() >= root.scenes.len()) {
        return Err(oob("scene".into(), sc.value(), root.scenes.len()));
    }
    for (i, m) in root.materials.iter().enumerate() {
        if !matches!(m.alpha_mode, Checked::Valid(_)) {
            return Err(format!("material {i} has an invalid alphaMode"));
        }
        if let Some(t) = m.pbr_metallic_roughness.base_color_texture.as_ref().filter(|t| t.index.value() >= nt) {
            return Err(oob(format!("material {i} baseColorTexture"), t.index.value(), nt));
        }
    }
    // gltf's Texture::sampler and Sampler::wrap_* unwrap these.
    let ns = root.samplers.len();
    for (i, t) in root.textures.iter().enumerate() {
        if let Some(s) = t.sampler.filter(|s| s.value() >= ns) {
            return Err(oob(format!("texture {i} sampler"), s.value(), ns));
        }
    }
    for (i, s) in root.samplers.iter().enumerate() {
        let valid = matches!(s.wrap_s, Checked::Valid(_))
            && matches!(s.wrap_t, Checked::Valid(_))
            && s.mag_filter.as_ref().is_none_or(|f| matches!(f, Checked::Valid(_)))
            && s.min_filter.as_ref().is_none_or(|f| matches!(f, Checked::Valid(_)));
        if !valid {
            return Err(format!("sampler {i} has an invalid filter or wrap mode"));
        }
    }
    for (i, img) in root.images.iter().enumerate() {
        if let Some(v) = img.buffer_view.filter(|v| v.value() >= nv) {
            return Err(oob(format!("image {i} bufferView"), v.value(), nv));
        }
        // gltf's Image::source unwraps these.
        match (&img.buffer_view, &img.mime_type, &img.uri) {
            (Some(_), Some(_), None) | (None, _, Some(_)) => {}
            (Some(_), None, _) => return Err(format!("image {i} has a bufferView but no mimeType")),
            (Some(_), Some(_), Some(_)) => return Err(format!("image {i} has both a bufferView and a uri")),
            (None, _, None) => return Err(format!("image {i} has neither a bufferView nor a uri")),
        }
    }
    let _ = ni;
    Ok(())
}

pub(super) fn check_views(doc: &gltf::Document, buffers: &[Vec<u8>]) -> Result<(), String> {
    for v in doc.views() {
        let len = buffers.get(v.buffer().index()).map_or(0, Vec::len);
        let end = v.offset().checked_add(v.length());
        if end.is_none_or(|e| e > len) {
            return Err(format!(
                "bufferView {} (offset {}, length {}) runs past its buffer of {len} bytes",
                v.index(),
                v.offset(),
                v.length()
            ));
        }
    }
    Ok(())
}

/// Checks that an accessor can be read without going past its view.
pub(super) fn check_accessor(
    acc: &gltf::Accessor,
    what: &str,
    types: &[DataType],
    dims: Dimensions,
) -> Result<(), String> {
    let name = format!("accessor {} ({what})", acc.index());
    if acc.sparse().is_some() {
        return Err(format!("{name}: sparse accessors are not supported"));
    }
    if !types.contains(&acc.data_type()) || acc.dimensions() != dims {
        return Err(format!(
            "{name}: expected {dims:?} of {types:?}, found {:?} of {:?}",
            acc.dimensions(),
            acc.data_type()
        ));
    }
    if acc.count() == 0 {
        return Err(format!("{name} is empty"));
    }
    if acc.count() > MAX_ELEMENTS {
        return Err(format!("{name}: {} elements, over the limit of {MAX_ELEMENTS}", acc.count()));
    }
    // Without a bufferView the spec says the data is all zeros.
    let Some(view) = acc.view() else {
        return Ok(());
    };
    let elem = acc.size();
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err(format!("{name}: byteStride {stride} is smaller than the element size {elem}"));
    }
    let need = (acc.count() - 1)
        .checked_mul(stride)
        .and_then(|x| x.checked_add(elem))
        .and_then(|x| x.checked_add(acc.offset()));
    if need.is_none_or(|n| n > view.length()) {
        return Err(format!(
            "{name}: {} elements do not fit in bufferView {} of {} bytes",
            acc.count(),
            view.index(),
            view.length()
        ));
    }
    Ok(())
}

/// Most elements in one accessor (bounds what a view-less accessor makes us allocate).
pub(super) const MAX_ELEMENTS: usize = 16_000_000;
