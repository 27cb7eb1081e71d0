//! glTF 2.0 import (`.gltf` with external or data-URI buffers and images, and `.glb`).
//!
//! The `gltf` crate parses and validates the JSON; everything read from buffers is bounds
//! checked here ([`buffers`]), so a corrupt or hostile file is an [`AssetError`] naming it,
//! never a panic or an allocation larger than the file's real data. Files that *require* an
//! extension Coal does not implement are refused by name ([`IMPLEMENTED_EXTENSIONS`]).

mod buffers;
mod errors;
mod materials;
mod meshes;
mod nodes;
mod spawn;

pub use errors::IMPLEMENTED_EXTENSIONS;
pub use nodes::{convert_light, GltfNode};
pub use spawn::{add_gltf_model, gltf_entities, is_gltf_path, spawn_gltf, GltfAssets, GltfEntity};

use crate::error::AssetError;
use crate::math::Aabb;
use crate::mesh::MeshData;
use crate::texture::TextureData;
use std::path::Path;

/// Everything Coal imports from one glTF file.
#[derive(Clone, Debug)]
pub struct GltfModel {
    /// One mesh per triangle primitive, in object space; `MeshData::material` indexes
    /// `materials` (none: glTF's default material).
    pub meshes: Vec<MeshData>,
    /// The file's materials; their texture indices point into `textures`.
    pub materials: Vec<crate::frame::MaterialAsset>,
    /// Decoded textures the materials refer to.
    pub textures: Vec<TextureData>,
    /// The scene's nodes, parents before children.
    pub nodes: Vec<GltfNode>,
    /// Per glTF mesh: its name (`mesh N` when it has none) and its primitives' indices into
    /// `meshes`.
    pub mesh_names: Vec<(String, Vec<usize>)>,
    /// Union of the meshes' object-space bounds (not placed by the nodes).
    pub aabb: Aabb,
    /// Problems that did not stop the load, each starting with the file's path.
    pub warnings: Vec<String>,
}

/// Loads a `.gltf` or `.glb` file, with the buffers and images it names beside it.
pub fn load_gltf(path: &Path) -> Result<GltfModel, AssetError> {
    load_gltf_bytes(&crate::asset_file::read_asset_file(path)?, path)
}

/// [`load_gltf`] on the file's contents, already read: `path` names the file in messages, and
/// its folder is where external buffers and images are looked up.
pub fn load_gltf_bytes(bytes: &[u8], path: &Path) -> Result<GltfModel, AssetError> {
    let fail = |message: String| AssetError::parse(path, None, message);
    errors::check_glb_header(bytes).map_err(fail)?;
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| fail(errors::describe(&e)))?;
    // Checked before validation: a Draco file's accessors have no buffer views, and the
    // extension is the message the user needs, not the validation errors that follow from it.
    if let Some(ext) = errors::unsupported_required(&document) {
        return Err(fail(format!("requires the glTF extension {ext}, which Coal does not implement")));
    }
    errors::check_position_accessors(document.as_json()).map_err(fail)?;
    let document = gltf::Document::from_json(document.into_json()).map_err(|e| fail(errors::describe(&e)))?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let buffers = buffers::load_buffers(&document, blob, dir).map_err(fail)?;

    let mut warnings = Vec::new();
    let mut dropped = meshes::DroppedAttributes::default();
    let mut meshes = Vec::new();
    let mut primitives = Vec::new();
    let mut mesh_names = Vec::new();
    for mesh in document.meshes() {
        let converted = meshes::convert_mesh(&mesh, &buffers, &mut dropped).map_err(fail)?;
        let range: Vec<usize> = (meshes.len()..meshes.len() + converted.len()).collect();
        let name = mesh.name().map_or_else(|| format!("mesh {}", mesh.index()), str::to_owned);
        mesh_names.push((name, range.clone()));
        primitives.push(range);
        meshes.extend(converted);
    }
    if meshes.is_empty() {
        return Err(AssetError::Empty { path: path.to_path_buf() });
    }
    let materials = materials::convert_materials(&document, &buffers, path);
    let nodes = nodes::collect_nodes(&document, &primitives, &mut warnings).map_err(fail)?;
    let mut messages = warnings;
    messages.extend(materials.warnings);
    let mut warnings: Vec<String> = messages.into_iter().map(|w| prefixed(path, w)).collect();
    warnings.extend(summary_warnings(&document, &dropped, &materials.dropped, path));
    let aabb = meshes.iter().fold(Aabb::EMPTY, |acc, m| acc.union(&m.aabb));
    Ok(GltfModel {
        meshes,
        materials: materials.materials,
        textures: materials.textures,
        nodes,
        mesh_names,
        aabb,
        warnings,
    })
}

/// `path: message`, unless the message already starts with the path.
fn prefixed(path: &Path, message: String) -> String {
    let p = path.display().to_string();
    if message.starts_with(&p) {
        message
    } else {
        format!("{p}: {message}")
    }
}

/// One warning per kind of thing the file has that Coal does not import.
fn summary_warnings(
    doc: &gltf::Document,
    attributes: &meshes::DroppedAttributes,
    material_features: &std::collections::BTreeSet<&'static str>,
    path: &Path,
) -> Vec<String> {
    let mut out = Vec::new();
    let list = |items: Vec<String>| items.join(", ");
    let ignored = errors::ignored_optional(doc);
    if !ignored.is_empty() {
        out.push(format!("ignoring optional glTF extension(s) {}", list(ignored)));
    }
    if !material_features.is_empty() {
        out.push(format!(
            "material features Coal does not support were dropped: {}",
            list(material_features.iter().map(|s| s.to_string()).collect())
        ));
    }
    if !attributes.names.is_empty() {
        out.push(format!(
            "vertex attributes not imported: {}",
            list(attributes.names.iter().cloned().collect())
        ));
    }
    if attributes.non_triangle_primitives > 0 {
        out.push(format!("{} point or line primitive(s) skipped", attributes.non_triangle_primitives));
    }
    let skins: Vec<String> =
        doc.skins().map(|s| s.name().map_or_else(|| format!("skin {}", s.index()), str::to_owned)).collect();
    if !skins.is_empty() {
        out.push(format!("skin(s) {} loaded in their static pose (skinning is not imported)", list(skins)));
    }
    if !attributes.morphed_meshes.is_empty() {
        out.push(format!(
            "morph targets of mesh(es) {} not imported (the base shape is drawn)",
            list(attributes.morphed_meshes.clone())
        ));
    }
    let animations: Vec<String> = doc
        .animations()
        .map(|a| a.name().map_or_else(|| format!("animation {}", a.index()), str::to_owned))
        .collect();
    if !animations.is_empty() {
        // Coal's TrsAnimation is constant rates that run for ever; keyframed channels, which
        // end or loop, do not fit it.
        out.push(format!(
            "animation(s) {} not imported (keyframes do not fit Coal's constant-rate TRS animation)",
            list(animations)
        ));
    }
    out.into_iter().map(|w| prefixed(path, w)).collect()
}

#[cfg(test)]
mod tests;
