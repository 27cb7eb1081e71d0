//! Which glTF files are refused before anything is read from them, and how the `gltf` crate's
//! parse and validation errors are worded.

/// Extensions Coal reads. A file that *requires* any other is refused: reading it without the
/// extension (Draco or meshopt geometry, Basis textures) would draw garbage or nothing.
pub const IMPLEMENTED_EXTENSIONS: &[&str] =
    &["KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_texture_transform"];

/// The first required extension Coal does not implement, if any.
pub(super) fn unsupported_required(doc: &gltf::Document) -> Option<String> {
    doc.extensions_required().find(|e| !IMPLEMENTED_EXTENSIONS.contains(e)).map(str::to_owned)
}

/// Optional extensions the file uses that Coal ignores, for one warning.
pub(super) fn ignored_optional(doc: &gltf::Document) -> Vec<String> {
    doc.extensions_used().filter(|e| !IMPLEMENTED_EXTENSIONS.contains(e)).map(str::to_owned).collect()
}

/// A parse error in words (the crate's `Display` for validation errors lists no paths).
pub(super) fn describe(error: &gltf::Error) -> String {
    match error {
        gltf::Error::Validation(errors) => {
            let shown: Vec<String> = errors.iter().take(3).map(|(path, e)| format!("{path}: {e}")).collect();
            let more = errors.len().saturating_sub(3);
            let tail = if more > 0 { format!(" (and {more} more)") } else { String::new() };
            format!("invalid glTF: {}{tail}", shown.join("; "))
        }
        gltf::Error::Deserialize(e) => format!("not valid glTF JSON: {e}"),
        gltf::Error::Binary(e) => format!("not a valid GLB file: {e:?}"),
        other => format!("not a valid glTF file: {other}"),
    }
}

/// Refuses a GLB whose header declares a total length shorter than the header itself: the
/// `gltf` crate subtracts 12 from it unchecked, which overflows (a panic in debug builds).
pub(super) fn check_glb_header(bytes: &[u8]) -> Result<(), String> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let Some(length) = bytes.get(8..12) else {
        return Err(format!("not a valid GLB file: {} bytes, shorter than the 12-byte header", bytes.len()));
    };
    let length = u32::from_le_bytes([length[0], length[1], length[2], length[3]]);
    if length < 12 {
        return Err(format!(
            "not a valid GLB file: its header declares {length} bytes in all, fewer than the header's 12"
        ));
    }
    Ok(())
}

/// Refuses a primitive whose `POSITION` names an accessor that does not exist: the `gltf`
/// crate's validation reads that accessor's bounds by indexing before checking the index.
pub(super) fn check_position_accessors(root: &gltf::json::Root) -> Result<(), String> {
    let position = gltf::json::validation::Checked::Valid(gltf::json::mesh::Semantic::Positions);
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            if let Some(index) =
                primitive.attributes.get(&position).filter(|i| i.value() >= root.accessors.len())
            {
                return Err(format!(
                    "invalid glTF: meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: accessor {} does not exist",
                    index.value()
                ));
            }
        }
    }
    Ok(())
}
