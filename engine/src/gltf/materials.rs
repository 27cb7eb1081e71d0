//! glTF metallic-roughness materials -> Coal [`MaterialAsset`]s (every texture slot, with its
//! UV set, sampler and `KHR_texture_transform`), and their images decoded (in parallel, through
//! Coal's own texture decoder and size limits).

use super::buffers::{data_uri, uri_path, view_bytes, Buffers};
use crate::frame::{MaterialAsset, TextureSlot};
use crate::material::{AlphaMode, LightModel, Material};
use crate::texture::sampling::{Filter, SamplerState, TextureSampling, UvTransform, Wrap};
use crate::texture::{fallback_texture, load_texture_bytes, ColorSpace, TextureData};
use rayon::prelude::*;
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

/// Materials, the decoded textures they use (the materials' texture indices point into
/// `textures`), and the glTF features they had that Coal's material cannot express (for one
/// warning per file).
pub(super) struct ConvertedMaterials {
    pub materials: Vec<MaterialAsset>,
    pub textures: Vec<TextureData>,
    pub dropped: BTreeSet<&'static str>,
    pub warnings: Vec<String>,
}

/// Below this the GGX lobe aliases (the clamp `Material::roughness` documents).
const MIN_ROUGHNESS: f32 = 0.045;

/// One texture reference of a material, whatever kind of `textureInfo` it came from.
struct SlotRef<'a> {
    texture: gltf::Texture<'a>,
    tex_coord: u32,
    transform: Option<serde_json::Value>,
}

/// The five slots' references of `m`, in [`TextureSlot::ALL`] order.
fn slot_refs<'a>(m: &gltf::Material<'a>) -> [Option<SlotRef<'a>>; TextureSlot::COUNT] {
    const EXT: &str = "KHR_texture_transform";
    let info = |i: gltf::texture::Info<'a>| SlotRef {
        texture: i.texture(),
        tex_coord: i.tex_coord(),
        transform: i.extension_value(EXT).cloned(),
    };
    let pbr = m.pbr_metallic_roughness();
    [
        pbr.base_color_texture().map(info),
        pbr.metallic_roughness_texture().map(info),
        m.normal_texture().map(|n| SlotRef {
            texture: n.texture(),
            tex_coord: n.tex_coord(),
            transform: n.extension_value(EXT).cloned(),
        }),
        m.occlusion_texture().map(|o| SlotRef {
            texture: o.texture(),
            tex_coord: o.tex_coord(),
            transform: o.extension_value(EXT).cloned(),
        }),
        m.emissive_texture().map(info),
    ]
}

/// Converts every material and decodes the images they use, each (image, colour space) once.
pub(super) fn convert_materials(doc: &gltf::Document, buffers: &Buffers, file: &Path) -> ConvertedMaterials {
    let mut dropped = BTreeSet::new();
    let mut wanted: HashMap<(usize, ColorSpace), usize> = HashMap::new();
    let mut requests = Vec::new();
    let mut materials = Vec::new();
    for m in doc.materials() {
        let mut asset = MaterialAsset::new(convert_factors(&m));
        for (slot, r) in TextureSlot::ALL.into_iter().zip(slot_refs(&m)) {
            let Some(r) = r else { continue };
            let key = (r.texture.source().index(), slot.color_space());
            let texture = *wanted.entry(key).or_insert_with(|| {
                requests.push(key);
                requests.len() - 1
            });
            asset.sampling[slot as usize] = sampling(&r, &mut dropped);
            *asset.texture_mut(slot) = Some(texture);
        }
        materials.push(asset);
    }
    let mut warnings = Vec::new();
    let textures = decode_images(doc, buffers, file, &requests, &mut warnings);
    ConvertedMaterials { materials, textures, dropped, warnings }
}

/// The UV set, texture transform and sampler of one reference.
fn sampling(r: &SlotRef, dropped: &mut BTreeSet<&'static str>) -> TextureSampling {
    let (transform, tex_coord) =
        r.transform.as_ref().map_or((UvTransform::default(), None), texture_transform);
    let tex_coord = tex_coord.unwrap_or(r.tex_coord);
    if tex_coord > 1 {
        dropped.insert("UV sets above 1 (read from set 0)");
    }
    TextureSampling {
        uv_set: if tex_coord == 1 { 1 } else { 0 },
        transform: transform.sanitized(),
        sampler: sampler_state(&r.texture.sampler()),
    }
}

/// `KHR_texture_transform`'s offset, rotation and scale, and its `texCoord` override. Read from
/// the JSON: a missing or malformed member keeps its default.
fn texture_transform(ext: &serde_json::Value) -> (UvTransform, Option<u32>) {
    let pair = |key: &str, or: [f32; 2]| -> [f32; 2] {
        match ext.get(key).and_then(|v| v.as_array()).map(Vec::as_slice) {
            Some([x, y]) => [x.as_f64().map_or(or[0], |x| x as f32), y.as_f64().map_or(or[1], |y| y as f32)],
            _ => or,
        }
    };
    let transform = UvTransform {
        offset: pair("offset", [0.0, 0.0]),
        rotation: ext.get("rotation").and_then(|r| r.as_f64()).map_or(0.0, |r| r as f32),
        scale: pair("scale", [1.0, 1.0]),
    };
    let tex_coord = ext.get("texCoord").and_then(|t| t.as_u64()).map(|t| t.min(u32::MAX as u64) as u32);
    (transform, tex_coord)
}

/// A glTF sampler as Coal's; what the file leaves out is trilinear and repeating.
fn sampler_state(s: &gltf::texture::Sampler) -> SamplerState {
    use gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let wrap = |w: WrappingMode| match w {
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::Repeat => Wrap::Repeat,
    };
    let mag = match s.mag_filter() {
        Some(MagFilter::Nearest) => Filter::Nearest,
        _ => Filter::Linear,
    };
    let (min, mipmaps) = match s.min_filter() {
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        Some(MinFilter::LinearMipmapLinear) | None => (Filter::Linear, Some(Filter::Linear)),
    };
    SamplerState { wrap: [wrap(s.wrap_s()), wrap(s.wrap_t())], mag, min, mipmaps }
}

/// The constant factors, sanitised: glTF says they are finite, a hostile file need not agree.
fn convert_factors(m: &gltf::Material) -> Material {
    let pbr = m.pbr_metallic_roughness();
    let finite = |x: f32, or: f32| if x.is_finite() { x } else { or };
    let strength = finite(m.emissive_strength().unwrap_or(1.0), 1.0).max(0.0);
    let alpha_mode = match m.alpha_mode() {
        gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
        gltf::material::AlphaMode::Mask => {
            AlphaMode::mask(m.alpha_cutoff().unwrap_or(AlphaMode::DEFAULT_CUTOFF))
        }
        gltf::material::AlphaMode::Blend => AlphaMode::Blend,
    };
    Material {
        name: m.name().map_or_else(|| format!("material {}", m.index().unwrap_or(0)), str::to_owned),
        base_color: pbr.base_color_factor().map(|c| finite(c, 1.0).clamp(0.0, 1.0)),
        metallic: finite(pbr.metallic_factor(), 1.0).clamp(0.0, 1.0),
        roughness: finite(pbr.roughness_factor(), 1.0).clamp(MIN_ROUGHNESS, 1.0),
        emissive: m.emissive_factor().map(|c| finite(c, 0.0).max(0.0) * strength),
        light_model: LightModel::Pbr,
        // Unbounded in glTF; a huge scale only saturates the bend, so keep it finite.
        normal_scale: m.normal_texture().map_or(1.0, |n| finite(n.scale(), 1.0).clamp(-1e3, 1e3)),
        occlusion_strength: m.occlusion_texture().map_or(1.0, |o| finite(o.strength(), 1.0).clamp(0.0, 1.0)),
        alpha_mode,
        double_sided: m.double_sided(),
        ..Material::default()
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
