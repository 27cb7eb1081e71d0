//! Surface descriptions, and their mapping from Wavefront MTL.

use std::path::{Path, PathBuf};

/// Which shading model a material was authored for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LightModel {
    /// Metallic/roughness physically based shading.
    #[default]
    Pbr,
    /// Classic Blinn-Phong (a plain MTL without PBR extensions). `roughness`
    /// is still filled in from `Ns`, so a PBR path can render it as well.
    BlinnPhong,
}

/// A surface: constant factors plus optional texture files.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name from the source file.
    pub name: String,
    /// Linear RGBA base color; alpha is opacity.
    pub base_color: [f32; 4],
    /// 0 = dielectric, 1 = metal.
    pub metallic: f32,
    /// Perceptual roughness in [0.045, 1].
    pub roughness: f32,
    /// Linear emitted radiance.
    pub emissive: [f32; 3],
    /// The shading model the source was authored for.
    pub light_model: LightModel,
    /// sRGB base color texture.
    pub base_color_texture: Option<PathBuf>,
    /// Linear tangent-space normal map (or a bump map, see the MTL mapping).
    pub normal_texture: Option<PathBuf>,
    /// Linear roughness texture.
    pub roughness_texture: Option<PathBuf>,
    /// Linear metallic texture.
    pub metallic_texture: Option<PathBuf>,
    /// Linear roughness (G) and metalness (B) texture, glTF's packing (scene files).
    pub metallic_roughness_texture: Option<PathBuf>,
    /// Linear ambient occlusion texture (R) (scene files).
    pub occlusion_texture: Option<PathBuf>,
    /// sRGB emissive texture (scene files).
    pub emissive_texture: Option<PathBuf>,
    /// Linear opacity texture (MTL `map_d`): its first channel becomes the base colour's alpha.
    pub opacity_texture: Option<PathBuf>,
    /// How far the normal map bends the normal (glTF `normalTexture.scale`).
    pub normal_scale: f32,
    /// How much an occlusion texture darkens ambient light, 0 to 1.
    pub occlusion_strength: f32,
    /// How the base colour's alpha is used.
    pub alpha_mode: AlphaMode,
    /// Back faces are drawn (and lit from their own side) instead of culled.
    pub double_sided: bool,
}

/// How a material's alpha (base colour factor times texture) decides what is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored; the surface is solid.
    #[default]
    Opaque,
    /// Solid where alpha reaches `cutoff`, absent elsewhere (foliage, fences): drawn with the
    /// opaque scene and into shadow maps, through a discard.
    Mask {
        /// Alpha at and above which a texel is drawn.
        cutoff: f32,
    },
    /// Blended over what lies behind by alpha, in the transparent pass, back to front.
    Blend,
}

impl AlphaMode {
    /// glTF's default `alphaCutoff`.
    pub const DEFAULT_CUTOFF: f32 = 0.5;

    /// The mode a material given no mode has: blended when its alpha is below 1 (what scene
    /// files written before alpha modes, scripts and MTL's `d` mean), else opaque.
    pub fn implied(alpha: f32) -> AlphaMode {
        if alpha < 1.0 {
            AlphaMode::Blend
        } else {
            AlphaMode::Opaque
        }
    }

    /// A mask with `cutoff` made safe: a non-finite one is the default, and it is kept in
    /// [0, 1] (0 draws everything; 1 only fully opaque texels).
    pub fn mask(cutoff: f32) -> AlphaMode {
        let cutoff = if cutoff.is_finite() { cutoff.clamp(0.0, 1.0) } else { Self::DEFAULT_CUTOFF };
        AlphaMode::Mask { cutoff }
    }
}

impl Material {
    /// The file named for texture `slot`.
    pub fn texture_path(&self, slot: crate::frame::TextureSlot) -> Option<&PathBuf> {
        use crate::frame::TextureSlot;
        match slot {
            TextureSlot::BaseColor => self.base_color_texture.as_ref(),
            TextureSlot::MetallicRoughness => self.metallic_roughness_texture.as_ref(),
            TextureSlot::Normal => self.normal_texture.as_ref(),
            TextureSlot::Occlusion => self.occlusion_texture.as_ref(),
            TextureSlot::Emissive => self.emissive_texture.as_ref(),
        }
    }

    /// Drawn blended in the transparent pass.
    pub fn blends(&self) -> bool {
        self.alpha_mode == AlphaMode::Blend
    }

    /// The cutoff of an alpha-masked material.
    pub fn alpha_cutoff(&self) -> Option<f32> {
        match self.alpha_mode {
            AlphaMode::Mask { cutoff } => Some(cutoff),
            _ => None,
        }
    }
}

impl Default for Material {
    /// Matte white dielectric.
    fn default() -> Self {
        Material {
            name: String::from("default"),
            base_color: [1.0; 4],
            metallic: 0.0,
            roughness: 0.5,
            emissive: [0.0; 3],
            light_model: LightModel::Pbr,
            base_color_texture: None,
            normal_texture: None,
            roughness_texture: None,
            metallic_texture: None,
            metallic_roughness_texture: None,
            occlusion_texture: None,
            emissive_texture: None,
            opacity_texture: None,
            normal_scale: 1.0,
            occlusion_strength: 1.0,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
        }
    }
}

/// Below this GGX roughness the specular lobe aliases and fp16 underflows
/// (the Filament clamp).
const MIN_ROUGHNESS: f32 = 0.045;

/// Blinn-Phong exponent to GGX roughness via the Beckmann equivalence
/// (Walter et al. 2007): `alpha = sqrt(2 / (Ns + 2))`.
pub(crate) fn roughness_from_shininess(ns: f32) -> f32 {
    let ns = if ns.is_finite() { ns.max(0.0) } else { 0.0 };
    (2.0 / (ns + 2.0)).sqrt().clamp(MIN_ROUGHNESS, 1.0)
}

/// Maps one MTL material, resolving texture files against `base_dir` (the
/// directory of the MTL file). Problems become `warnings`, never errors.
pub(crate) fn from_mtl(m: &tobj::Material, base_dir: &Path, warnings: &mut Vec<String>) -> Material {
    let mut warn = |what: &str| warnings.push(format!("material '{}': {what}", m.name));
    let mut number = |key: &str| -> Option<f32> {
        let raw = m.unknown_param.get(key)?;
        match raw.split_whitespace().next().and_then(|s| s.parse::<f32>().ok()) {
            Some(x) if x.is_finite() => Some(x),
            _ => {
                warn(&format!("ignoring unreadable '{key} {raw}'"));
                None
            }
        }
    };
    let pr = number("Pr");
    let pm = number("Pm");
    let tr = number("Tr");

    let finite3 = |c: Option<[f32; 3]>| c.filter(|c| c.iter().all(|x| x.is_finite()));
    let kd = finite3(m.diffuse).unwrap_or([1.0; 3]).map(|c| c.max(0.0));
    // `d` wins over `Tr` when both are given, as in tinyobjloader.
    let alpha = match (m.dissolve.filter(|d| d.is_finite()), tr) {
        (Some(d), _) => d,
        (None, Some(tr)) => 1.0 - tr,
        (None, None) => 1.0,
    }
    .clamp(0.0, 1.0);

    let ks_black = finite3(m.specular).is_some_and(|ks| ks.iter().all(|&c| c <= 0.0));
    let roughness = match (pr, m.shininess.filter(|s| s.is_finite())) {
        (Some(pr), _) => pr.clamp(MIN_ROUGHNESS, 1.0),
        // No specular color, or illum 0/1 (no highlight): fully rough.
        _ if ks_black || matches!(m.illumination_model, Some(0 | 1)) => 1.0,
        (None, Some(ns)) => roughness_from_shininess(ns),
        (None, None) => Material::default().roughness,
    };

    let key = |k: &str| m.unknown_param.get(k).map(String::as_str);
    let pbr_keys = ["Pr", "Pm", "map_Pr", "map_Pm", "Ps", "Pc", "Pcr", "aniso", "anisor"];
    let light_model = if pbr_keys.iter().any(|k| m.unknown_param.contains_key(*k)) {
        LightModel::Pbr
    } else {
        LightModel::BlinnPhong
    };

    let mut texture = |value: Option<&str>, slot: &str| -> Option<PathBuf> {
        let value = value?;
        match texture_file_name(value) {
            Some(name) => Some(base_dir.join(name)),
            None => {
                warnings.push(format!("material '{}': no file name in '{slot} {value}'", m.name));
                None
            }
        }
    };
    // `norm` is a real normal map; `bump`/`map_Bump` are nominally height
    // maps but are used for normal maps by most exporters.
    let normal_source = key("norm").map(|n| (n, "norm")).or(m.normal_texture.as_deref().map(|n| (n, "bump")));
    let opacity_texture = texture(m.dissolve_texture.as_deref(), "map_d");
    // A cut-out map masks (foliage, fences, as the exporters of such scenes mean it); a uniform
    // `d` below 1 blends (glass).
    let alpha_mode = if opacity_texture.is_some() {
        AlphaMode::mask(AlphaMode::DEFAULT_CUTOFF)
    } else {
        AlphaMode::implied(alpha)
    };
    Material {
        name: m.name.clone(),
        base_color: [kd[0], kd[1], kd[2], alpha],
        metallic: pm.unwrap_or(0.0).clamp(0.0, 1.0),
        roughness,
        emissive: finite3(m.emissive).unwrap_or([0.0; 3]).map(|c| c.max(0.0)),
        light_model,
        base_color_texture: texture(m.diffuse_texture.as_deref(), "map_Kd"),
        normal_texture: normal_source.and_then(|(n, slot)| texture(Some(n), slot)),
        roughness_texture: texture(key("map_Pr"), "map_Pr"),
        metallic_texture: texture(key("map_Pm"), "map_Pm"),
        opacity_texture,
        alpha_mode,
        ..Material::default()
    }
}

/// Number of arguments each MTL texture option takes; `None` means one to
/// three numbers (`-o`, `-s`, `-t`).
fn option_arity(option: &str) -> Option<Option<usize>> {
    Some(match option {
        "-blendu" | "-blendv" | "-boost" | "-cc" | "-clamp" | "-texres" | "-bm" | "-imfchan" | "-type"
        | "-colorspace" => Some(1),
        "-mm" => Some(2),
        "-o" | "-s" | "-t" => None,
        _ => return None,
    })
}

/// The file name in an MTL texture statement's arguments, with options such
/// as `-bm 1.0` or `-o 0 0 0` removed wherever they appear (some exporters
/// write them after the name). File names may contain spaces.
pub(crate) fn texture_file_name(args: &str) -> Option<String> {
    let tokens: Vec<&str> = args.split_whitespace().collect();
    let mut name = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        match option_arity(tokens[i]) {
            Some(Some(n)) => i += 1 + n,
            Some(None) => {
                i += 1;
                let mut taken = 0;
                while taken < 3 && tokens.get(i).is_some_and(|t| t.parse::<f32>().is_ok()) {
                    i += 1;
                    taken += 1;
                }
            }
            None => {
                name.push(tokens[i]);
                i += 1;
            }
        }
    }
    (!name.is_empty()).then(|| name.join(" "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_options_are_stripped_before_and_after_the_file_name() {
        let cases = [
            ("-clamp on ambient.jpg", "ambient.jpg"),
            ("-o 0.1 diffuse.jpg", "diffuse.jpg"),
            ("-s 0.1 0.2 specular.jpg", "specular.jpg"),
            ("-t 0.1 0.2 0.3 specular_highlight.jpg", "specular_highlight.jpg"),
            ("-bm 3 bumpmap.jpg", "bumpmap.jpg"),
            ("-imfchan r bumpmap2.jpg -bm 1.5", "bumpmap2.jpg"),
            ("-mm 0.1 0.3 specular_highlight.jpg", "specular_highlight.jpg"),
            ("-type cube_top specular.jpg", "specular.jpg"),
            ("-texres 512 input.jpg", "input.jpg"),
            ("-colorspace sRGB -o 0.1 diffuse.jpg", "diffuse.jpg"),
            ("texture 01.png", "texture 01.png"),
            ("-bm 2 bump 01.png", "bump 01.png"),
            ("-o -0.5 0.5 tex.png", "tex.png"),
        ];
        for (args, expected) in cases {
            assert_eq!(texture_file_name(args).as_deref(), Some(expected), "{args}");
        }
        assert_eq!(texture_file_name("-bm 2"), None);
    }

    #[test]
    fn shininess_maps_to_roughness_through_beckmann_equivalence() {
        assert_eq!(roughness_from_shininess(0.0), 1.0);
        assert!((roughness_from_shininess(98.0) - (2.0f32 / 100.0).sqrt()).abs() < 1e-6);
        assert_eq!(roughness_from_shininess(1e9), MIN_ROUGHNESS);
        assert_eq!(roughness_from_shininess(-5.0), 1.0);
        assert_eq!(roughness_from_shininess(f32::NAN), 1.0);
    }

    fn mtl(lines: &str) -> tobj::Material {
        let (mut mats, _) = tobj::load_mtl_buf(&mut lines.as_bytes()).expect("test MTL parses");
        mats.remove(0)
    }

    #[test]
    fn pbr_extension_sets_roughness_metallic_emissive_and_textures() {
        let m = mtl("newmtl p\nKd 0.5 0.25 1\nKe 0.1 0.2 0.3\nPr 0.2\nPm 0.3\nNs 10\nmap_Pr r.png\nmap_Pm m.png\nnorm -bm 2 n.png\nbump b.png\n");
        let mut w = Vec::new();
        let out = from_mtl(&m, Path::new("dir"), &mut w);
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(out.base_color, [0.5, 0.25, 1.0, 1.0]);
        assert_eq!(out.roughness, 0.2);
        assert_eq!(out.metallic, 0.3);
        assert_eq!(out.emissive, [0.1, 0.2, 0.3]);
        assert_eq!(out.light_model, LightModel::Pbr);
        assert_eq!(out.roughness_texture, Some(PathBuf::from("dir/r.png")));
        assert_eq!(out.metallic_texture, Some(PathBuf::from("dir/m.png")));
        assert_eq!(out.normal_texture, Some(PathBuf::from("dir/n.png")));
    }

    #[test]
    fn classic_mtl_is_blinn_phong_with_roughness_from_ns_and_alpha_from_d_or_tr() {
        let m = mtl("newmtl c\nKd 1 0 0\nKs 1 1 1\nNs 98\nTr 0.25\nmap_Kd -bm 1 tex/a b.png\n");
        let mut w = Vec::new();
        let out = from_mtl(&m, Path::new("models"), &mut w);
        assert_eq!(out.light_model, LightModel::BlinnPhong);
        assert!((out.roughness - 0.2f32.sqrt() / 10f32.sqrt()).abs() < 1e-5);
        assert_eq!(out.base_color, [1.0, 0.0, 0.0, 0.75]);
        assert_eq!(out.base_color_texture, Some(PathBuf::from("models/tex/a b.png")));

        let both = from_mtl(&mtl("newmtl c\nTr 0.5\nd 0.75\n"), Path::new(""), &mut w);
        assert_eq!(both.base_color[3], 0.75);
    }

    #[test]
    fn map_d_masks_and_a_uniform_d_below_one_blends() {
        let mut w = Vec::new();
        let fence =
            from_mtl(&mtl("newmtl f\nmap_Kd leaf.png\nmap_d leaf_mask.png\n"), Path::new("m"), &mut w);
        assert_eq!(fence.alpha_mode, AlphaMode::Mask { cutoff: 0.5 });
        assert_eq!(fence.opacity_texture, Some(PathBuf::from("m/leaf_mask.png")));
        let glass = from_mtl(&mtl("newmtl g\nd 0.3\n"), Path::new(""), &mut w);
        assert_eq!(glass.alpha_mode, AlphaMode::Blend);
        let solid = from_mtl(&mtl("newmtl s\nd 1\n"), Path::new(""), &mut w);
        assert_eq!(solid.alpha_mode, AlphaMode::Opaque);
        assert!(w.is_empty(), "{w:?}");
    }

    #[test]
    fn a_mask_cutoff_is_kept_finite_and_in_range() {
        assert_eq!(AlphaMode::mask(f32::NAN), AlphaMode::Mask { cutoff: 0.5 });
        assert_eq!(AlphaMode::mask(-1.0), AlphaMode::Mask { cutoff: 0.0 });
        assert_eq!(AlphaMode::mask(7.0), AlphaMode::Mask { cutoff: 1.0 });
    }

    #[test]
    fn black_specular_means_fully_rough() {
        let out = from_mtl(&mtl("newmtl c\nKs 0 0 0\nNs 500\n"), Path::new(""), &mut Vec::new());
        assert_eq!(out.roughness, 1.0);
    }

    #[test]
    fn unreadable_extension_values_warn_and_fall_back() {
        let mut w = Vec::new();
        let out = from_mtl(&mtl("newmtl c\nPr abc\nPm nan\n"), Path::new(""), &mut w);
        assert_eq!(w.len(), 2, "{w:?}");
        assert_eq!(out.metallic, 0.0);
        assert!(out.roughness.is_finite());
    }
}
