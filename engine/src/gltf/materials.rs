//! glTF metallic-roughness materials -> Coal [`Material`]s, and their images decoded (in
//! parallel, through Coal's own texture decoder and size limits).

use super::buffers::{data_uri, uri_path, view_bytes, Buffers};
use crate::material::{LightModel, Material};
use crate::texture::{fallback_texture, load_texture_bytes, ColorSpace, TextureData};
use rayon::prelude::*;
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

/// A material with its textures as indices into [`super::GltfModel::textures`].
#[derive(Clone, Debug, PartialEq)]
pub struct GltfMaterial {
    /// Factors (texture paths stay empty: glTF images need not be files).
    pub material: Material,
    /// sRGB base colour texture.
    pub base_color_texture: Option<usize>,
    /// Linear tangent-space normal map.
    pub normal_texture: Option<usize>,
}

/// Materials, the decoded textures they use, and the glTF features they had that Coal's
/// material cannot express (for one warning per file).
pub(super) struct ConvertedMaterials {
    pub materials: Vec<GltfMaterial>,
    pub textures: Vec<TextureData>,
    pub dropped: BTreeSet<&'static str>,
    pub warnings: Vec<String>,
}

/// Below this the GGX lobe aliases (the clamp `Material::roughness` documents).
const MIN_ROUGHNESS: f32 = 0.045;

/// Converts every material and decodes the images they use, each (image, colour space) once.
pub(super) fn convert_materials(doc: &gltf::Document, buffers: &Buffers, file: &Path) -> ConvertedMaterials {
    let mut dropped = BTreeSet::new();
    let mut wanted: HashMap<(usize, ColorSpace), usize> = HashMap::new();
    let mut requests = Vec::new();
    let mut texture = |t: gltf::Texture, space: ColorSpace, tex_coord: u32, dropped: &mut BTreeSet<_>| {
        if tex_coord != 0 {
            dropped.insert("textures on UV set 1 (read from set 0)");
        }
        let image = t.source().index();
        *wanted.entry((image, space)).or_insert_with(|| {
            requests.push((image, space));
            requests.len() - 1
        })
    };
    let mut materials = Vec::new();
    for m in doc.materials() {
        let pbr = m.pbr_metallic_roughness();
        let base_color_texture = pbr
            .base_color_texture()
            .map(|i| texture(i.texture(), ColorSpace::Srgb, i.tex_coord(), &mut dropped));
        let normal_texture =
            m.normal_texture().map(|n| texture(n.texture(), ColorSpace::Linear, n.tex_coord(), &mut dropped));
        note_dropped(&m, &mut dropped);
        materials.push(GltfMaterial { material: convert_factors(&m), base_color_texture, normal_texture });
    }
    let mut warnings = Vec::new();
    let textures = decode_images(doc, buffers, file, &requests, &mut warnings);
    ConvertedMaterials { materials, textures, dropped, warnings }
}

/// The constant factors, sanitised: glTF says they are finite, a hostile file need not agree.
fn convert_factors(m: &gltf::Material) -> Material {
    let pbr = m.pbr_metallic_roughness();
    let finite = |x: f32, or: f32| if x.is_finite() { x } else { or };
    let mut base_color = pbr.base_color_factor().map(|c| finite(c, 1.0).clamp(0.0, 1.0));
    // Coal blends any material whose alpha is below 1; an OPAQUE glTF material ignores alpha.
    if m.alpha_mode() != gltf::material::AlphaMode::Blend {
        base_color[3] = 1.0;
    }
    let strength = finite(m.emissive_strength().unwrap_or(1.0), 1.0).max(0.0);
    Material {
        name: m.name().map_or_else(|| format!("material {}", m.index().unwrap_or(0)), str::to_owned),
        base_color,
        metallic: finite(pbr.metallic_factor(), 1.0).clamp(0.0, 1.0),
        roughness: finite(pbr.roughness_factor(), 1.0).clamp(MIN_ROUGHNESS, 1.0),
        emissive: m.emissive_factor().map(|c| finite(c, 0.0).max(0.0) * strength),
        light_model: LightModel::Pbr,
        ..Material::default()
    }
}

/// Records what of `m` Coal's material has no slot for.
fn note_dropped(m: &gltf::Material, dropped: &mut BTreeSet<&'static str>) {
    let pbr = m.pbr_metallic_roughness();
    if pbr.metallic_roughness_texture().is_some() {
        dropped.insert("metallic-roughness textures (their factors are kept)");
    }
    if m.occlusion_texture().is_some() {
        dropped.insert("occlusion textures");
    }
    if m.emissive_texture().is_some() {
        dropped.insert("emissive textures (the emissive factor is kept)");
    }
    if m.normal_texture().is_some_and(|n| n.scale() != 1.0) {
        dropped.insert("normal map scale");
    }
    if m.alpha_mode() == gltf::material::AlphaMode::Mask {
        dropped.insert("alpha masks (drawn opaque)");
    }
    if m.double_sided() {
        dropped.insert("double-sided (back faces are culled)");
    }
}

/// Decodes the requested images on rayon's pool; a failed one becomes the fallback checker
/// with a warning, as a missing texture of a scene file does.
fn decode_images(
    doc: &gltf::Document,
    buffers: &Buffers,
    file: &Path,
    requests: &[(usize, ColorSpace)],
    warnings: &mut Vec<String>,
) -> Vec<TextureData> {
    let decoded: Vec<Result<TextureData, String>> = requests
        .par_iter()
        // One image per task: sizes differ, and rayon's halving would give one thread the big ones.
        .with_max_len(1)
        .map(|&(index, space)| {
            let (bytes, label) = image_bytes(doc, index, buffers, file)?;
            load_texture_bytes(&bytes, &label, space).map_err(|e| e.to_string())
        })
        .collect();
    decoded
        .into_iter()
        .zip(requests)
        .map(|(result, (index, _))| {
            result.unwrap_or_else(|e| {
                warnings.push(format!("{}: image {index}: {e} (using the fallback texture)", file.display()));
                fallback_texture()
            })
        })
        .collect()
}

/// An image's encoded bytes and the path that names it in messages (the image file, or the
/// glTF file with `#image N` for embedded ones). Read from the JSON rather than through
/// `Image::source`, which unwraps a missing `mimeType` or `uri` that validation lets through.
fn image_bytes(
    doc: &gltf::Document,
    index: usize,
    buffers: &Buffers,
    file: &Path,
) -> Result<(Vec<u8>, PathBuf), String> {
    let embedded = || PathBuf::from(format!("{}#image{index}", file.display()));
    let json = doc.as_json().images.get(index).ok_or_else(|| format!("image {index} does not exist"))?;
    if let Some(view) = json.buffer_view {
        let view = doc.views().nth(view.value()).ok_or("its buffer view does not exist")?;
        return Ok((view_bytes(&view, buffers)?.to_vec(), embedded()));
    }
    let uri = json.uri.as_deref().ok_or("it has neither a uri nor a bufferView")?;
    match data_uri(uri) {
        Some(bytes) => Ok((bytes?, embedded())),
        None => {
            let path = uri_path(file.parent().unwrap_or(Path::new("")), uri)?;
            let bytes = crate::asset_file::read_asset_file(&path).map_err(|e| e.to_string())?;
            Ok((bytes, path))
        }
    }
}
