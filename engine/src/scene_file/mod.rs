//! Scene files: RON documents (serde) with a version, the environment, and entities with their
//! components; assets are referred to by paths relative to the file.
//!
//! Loading resolves every asset first (OBJ files and textures, each once, in parallel) into a
//! fresh [`Scene`]: a broken file or a missing model gives an error naming the file (with line
//! and column for syntax errors) and never a half-loaded scene. Saving writes a temporary file
//! and renames it over the target, so a crash mid-save never destroys the previous file.

mod load;
mod patch;
mod ron_text;
mod save;
mod source;

pub use load::{load_scene, load_scene_file, load_scene_source, load_scene_str, LoadProgress};
pub use save::{
    save_scene, save_scene_file, scene_file_text, scene_to_doc, scene_to_string, write_file_atomic,
};
pub use source::{apply_settings, settings_map, LoadedScene, SaveExtras, SceneSource, ScriptAttachment};

use crate::light::{LightKind, ShadowFilter};
use crate::material::{AlphaMode, LightModel};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The version this build writes (and the newest it reads).
///
/// Version 2 added scripts attached to entities and the scene's render settings; version 1
/// files still load (they have neither).
pub const SCENE_VERSION: u32 = 2;

/// The oldest version this build reads.
pub const OLDEST_SCENE_VERSION: u32 = 1;

/// Why a scene file could not be loaded or saved.
#[derive(Debug, thiserror::Error)]
pub enum SceneFileError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The scene file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not valid RON for a scene.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Syntax {
        /// The scene file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser expected.
        message: String,
    },
    /// Valid RON with contents that make no scene (bad version, a parent id that doesn't exist).
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The scene file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A model the scene refers to failed to load.
    #[error(transparent)]
    Asset(#[from] crate::AssetError),
}

/// A whole scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDoc {
    /// Format version ([`SCENE_VERSION`]).
    pub version: u32,
    /// Ambient light and background.
    #[serde(default)]
    pub environment: EnvironmentDoc,
    /// Render settings the scene was tuned with, as `--set` keys and values (only those that
    /// differ from the defaults; version 2).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub settings: BTreeMap<String, String>,
    /// Every entity; parents are referred to by `id`.
    pub entities: Vec<EntityDoc>,
}

/// [`crate::scene::Environment`] in a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDoc {
    /// Ambient from above (linear RGB).
    pub sky_ambient: [f32; 3],
    /// Ambient from below.
    pub ground_ambient: [f32; 3],
    /// Clear colour.
    pub background: [f32; 3],
    /// A skybox drawn where nothing else is (paths relative to the scene file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skybox: Option<SkyboxDoc>,
}

/// A skybox in a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SkyboxDoc {
    /// One equirectangular image (an `.hdr`, or an sRGB image).
    Equirect(String),
    /// Six square images, in the order +X, -X, +Y, -Y, +Z, -Z.
    Cube(Vec<String>),
}

impl Default for EnvironmentDoc {
    fn default() -> Self {
        let e = crate::scene::Environment::default();
        EnvironmentDoc {
            sky_ambient: e.sky_ambient.into(),
            ground_ambient: e.ground_ambient.into(),
            background: e.background.into(),
            skybox: None,
        }
    }
}

/// One entity and its components.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntityDoc {
    /// File-local id that children name as their `parent`.
    pub id: u32,
    /// Display name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Id of the parent entity; the transform is relative to it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<u32>,
    /// Local transform.
    #[serde(default, skip_serializing_if = "TransformDoc::is_identity")]
    pub transform: TransformDoc,
    /// TRS animation rates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<AnimationDoc>,
    /// Drawn geometry.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub render: Option<RenderDoc>,
    /// A light.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light: Option<LightDoc>,
    /// A camera.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraDoc>,
    /// A script the entity runs in play mode (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub script: Option<ScriptDoc>,
}

/// A script attached to an entity: its file (relative to the scene file) and the parameters
/// it is started with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScriptDoc {
    /// The Lua file.
    pub path: String,
    /// What the script sees as its parameters (a table), when it has any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<ParamDoc>,
}

/// A script parameter: plain Lua data, with entities named by their file id.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ParamDoc {
    /// `nil`.
    Nil,
    /// A boolean.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A number.
    Number(f64),
    /// A string.
    String(String),
    /// An entity of this file, by id.
    Entity(u32),
    /// A table: key and value pairs.
    Table(Vec<(ParamDoc, ParamDoc)>),
}

/// A local transform: translation, rotation quaternion (x, y, z, w), scale.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformDoc {
    /// Position.
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub translation: [f32; 3],
    /// Unit quaternion (x, y, z, w); normalised on load.
    #[serde(default = "identity_rotation", skip_serializing_if = "is_identity_rotation")]
    pub rotation: [f32; 4],
    /// Scale.
    #[serde(default = "unit_scale", skip_serializing_if = "is_one3")]
    pub scale: [f32; 3],
}

impl TransformDoc {
    fn is_identity(&self) -> bool {
        *self == TransformDoc::default()
    }
}

// What files leave out: fields at their defaults are not written (and read back as defaults).
fn is_zero3(v: &[f32; 3]) -> bool {
    *v == [0.0; 3]
}
fn is_one3(v: &[f32; 3]) -> bool {
    *v == [1.0; 3]
}
fn is_identity_rotation(q: &[f32; 4]) -> bool {
    *q == identity_rotation()
}
fn is_true(b: &bool) -> bool {
    *b
}
fn is_false(b: &bool) -> bool {
    !*b
}
fn is_zero(x: &f32) -> bool {
    *x == 0.0
}

fn identity_rotation() -> [f32; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

fn unit_scale() -> [f32; 3] {
    [1.0; 3]
}

impl Default for TransformDoc {
    fn default() -> Self {
        TransformDoc { translation: [0.0; 3], rotation: identity_rotation(), scale: unit_scale() }
    }
}

/// TRS animation rates per second.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationDoc {
    /// Units per second.
    #[serde(default)]
    pub translation_rate: [f32; 3],
    /// Radians per second about the local axes.
    #[serde(default)]
    pub rotation_rate: [f32; 3],
    /// Scale change per second.
    #[serde(default)]
    pub scale_rate: [f32; 3],
}

/// What a render component draws.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ModelDoc {
    /// A unit plane in XZ facing +Y.
    Plane,
    /// A unit cube.
    Cube,
    /// A sphere of radius 1.
    Sphere,
    /// An OBJ file, relative to the scene file.
    Obj(String),
    /// A glTF file (`.gltf` or `.glb`), relative to the scene file: every mesh of its scene,
    /// placed by its nodes, as one model.
    Gltf(String),
    /// One mesh of a glTF file (file, mesh name or `#index`), in its own object space.
    GltfMesh(String, String),
    /// One node of a glTF file and its descendants (file, node name or `#index`), placed
    /// relative to the node.
    GltfNode(String, String),
}

impl ModelDoc {
    /// The glTF file it reads, relative to the scene file.
    pub fn gltf_file(&self) -> Option<&str> {
        match self {
            ModelDoc::Gltf(f) | ModelDoc::GltfMesh(f, _) | ModelDoc::GltfNode(f, _) => Some(f),
            _ => None,
        }
    }
}

/// A render component.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDoc {
    /// The geometry.
    pub model: ModelDoc,
    /// Replaces the model's own materials when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialDoc>,
    /// Drawn into shadow maps.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub casts_shadows: bool,
    /// Darkened by shadows.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub receives_shadows: bool,
    /// Drawn at all.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub visible: bool,
}

fn yes() -> bool {
    true
}

/// Material parameters, with textures relative to the scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDoc {
    /// Linear RGBA base colour (multiplies the texture).
    #[serde(default = "white", skip_serializing_if = "is_white")]
    pub base_color: [f32; 4],
    /// 0 dielectric, 1 metal.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub metallic: f32,
    /// Perceptual roughness.
    #[serde(default = "half", skip_serializing_if = "is_half")]
    pub roughness: f32,
    /// Emitted radiance (linear RGB).
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub emissive: [f32; 3],
    /// PBR or Blinn-Phong.
    #[serde(default, skip_serializing_if = "LightModelDoc::is_pbr")]
    pub light_model: LightModelDoc,
    /// Base colour texture (sRGB).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_color_texture: Option<String>,
    /// Tangent-space normal map (linear).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_texture: Option<String>,
    /// Roughness in G, metalness in B (linear, glTF's packing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metallic_roughness_texture: Option<String>,
    /// Ambient occlusion in R (linear).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub occlusion_texture: Option<String>,
    /// Emitted colour (sRGB), times `emissive`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emissive_texture: Option<String>,
    /// How alpha is used. Absent: blended when `base_color`'s alpha is below 1, else opaque
    /// (what files written before alpha modes meant).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_mode: Option<AlphaModeDoc>,
    /// Back faces drawn, not culled.
    #[serde(default, skip_serializing_if = "is_false")]
    pub double_sided: bool,
}

impl MaterialDoc {
    /// Every texture the material names, with the colour space it is decoded in.
    pub fn textures(&self) -> [(Option<&String>, crate::texture::ColorSpace); 5] {
        use crate::frame::TextureSlot;
        [
            (self.base_color_texture.as_ref(), TextureSlot::BaseColor),
            (self.normal_texture.as_ref(), TextureSlot::Normal),
            (self.metallic_roughness_texture.as_ref(), TextureSlot::MetallicRoughness),
            (self.occlusion_texture.as_ref(), TextureSlot::Occlusion),
            (self.emissive_texture.as_ref(), TextureSlot::Emissive),
        ]
        .map(|(t, slot)| (t, slot.color_space()))
    }
}

/// [`AlphaMode`] in a file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum AlphaModeDoc {
    /// Alpha ignored.
    Opaque,
    /// Drawn where alpha reaches the cutoff.
    Mask(f32),
    /// Blended by alpha.
    Blend,
}

impl AlphaModeDoc {
    /// The mode, with a non-finite or out-of-range cutoff made safe.
    pub fn mode(self) -> AlphaMode {
        match self {
            AlphaModeDoc::Opaque => AlphaMode::Opaque,
            AlphaModeDoc::Mask(cutoff) => AlphaMode::mask(cutoff),
            AlphaModeDoc::Blend => AlphaMode::Blend,
        }
    }

    /// What to write for `mode` on a material of `base_color`: nothing when loading would
    /// imply it anyway.
    pub fn saved(mode: AlphaMode, base_color: [f32; 4]) -> Option<AlphaModeDoc> {
        (mode != AlphaMode::implied(base_color[3])).then_some(match mode {
            AlphaMode::Opaque => AlphaModeDoc::Opaque,
            AlphaMode::Mask { cutoff } => AlphaModeDoc::Mask(cutoff),
            AlphaMode::Blend => AlphaModeDoc::Blend,
        })
    }
}

fn white() -> [f32; 4] {
    [1.0; 4]
}

fn half() -> f32 {
    0.5
}
fn is_white(c: &[f32; 4]) -> bool {
    *c == [1.0; 4]
}
fn is_half(x: &f32) -> bool {
    *x == 0.5
}

impl LightModelDoc {
    fn is_pbr(&self) -> bool {
        *self == LightModelDoc::Pbr
    }
}

/// [`LightModel`] in a file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum LightModelDoc {
    /// Cook-Torrance GGX.
    #[default]
    Pbr,
    /// Blinn-Phong.
    BlinnPhong,
}

impl From<LightModelDoc> for LightModel {
    fn from(m: LightModelDoc) -> Self {
        match m {
            LightModelDoc::Pbr => LightModel::Pbr,
            LightModelDoc::BlinnPhong => LightModel::BlinnPhong,
        }
    }
}

impl From<LightModel> for LightModelDoc {
    fn from(m: LightModel) -> Self {
        match m {
            LightModel::Pbr => LightModelDoc::Pbr,
            LightModel::BlinnPhong => LightModelDoc::BlinnPhong,
        }
    }
}

/// A light component; cones in degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDoc {
    /// Directional, Point or Spot.
    pub kind: LightKindDoc,
    /// Linear RGB colour.
    #[serde(default = "white3", skip_serializing_if = "is_one3")]
    pub color: [f32; 3],
    /// Multiplier of the colour.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub intensity: f32,
    /// Fade-out distance of point and spot lights.
    #[serde(default = "ten", skip_serializing_if = "is_ten")]
    pub range: f32,
    /// Spot: half-angle of full intensity, degrees.
    #[serde(default = "inner_default", skip_serializing_if = "is_inner_default")]
    pub inner_cone_degrees: f32,
    /// Spot: half-angle where the light reaches zero, degrees.
    #[serde(default = "outer_default", skip_serializing_if = "is_outer_default")]
    pub outer_cone_degrees: f32,
    /// Renders a shadow map.
    #[serde(default, skip_serializing_if = "is_false")]
    pub casts_shadows: bool,
    /// Shadow map settings (defaults when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow: Option<ShadowDoc>,
}

fn white3() -> [f32; 3] {
    [1.0; 3]
}
fn one() -> f32 {
    1.0
}
fn ten() -> f32 {
    10.0
}
fn inner_default() -> f32 {
    20.0
}
fn outer_default() -> f32 {
    30.0
}
fn is_one(x: &f32) -> bool {
    *x == 1.0
}
fn is_ten(x: &f32) -> bool {
    *x == 10.0
}
// Cones are stored in radians and written in degrees: compare after the same round trip.
fn is_inner_default(x: &f32) -> bool {
    *x == inner_default().to_radians().to_degrees()
}
fn is_outer_default(x: &f32) -> bool {
    *x == outer_default().to_radians().to_degrees()
}

/// [`LightKind`] in a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LightKindDoc {
    /// Parallel rays along the entity's -Z.
    Directional,
    /// From the entity's position.
    Point,
    /// A cone along the entity's -Z.
    Spot,
}

impl From<LightKindDoc> for LightKind {
    fn from(k: LightKindDoc) -> Self {
        match k {
            LightKindDoc::Directional => LightKind::Directional,
            LightKindDoc::Point => LightKind::Point,
            LightKindDoc::Spot => LightKind::Spot,
        }
    }
}

impl From<LightKind> for LightKindDoc {
    fn from(k: LightKind) -> Self {
        match k {
            LightKind::Directional => LightKindDoc::Directional,
            LightKind::Point => LightKindDoc::Point,
            LightKind::Spot => LightKindDoc::Spot,
        }
    }
}

/// Shadow map settings in a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShadowDoc {
    /// Texels per side.
    pub resolution: u32,
    /// Constant depth bias.
    pub constant_bias: f32,
    /// Slope-scaled depth bias.
    pub slope_bias: f32,
    /// Normal offset in texels.
    pub normal_offset: f32,
    /// Filter.
    pub filter: ShadowFilterDoc,
    /// Cull front faces when rendering the map.
    #[serde(default, skip_serializing_if = "is_false")]
    pub cull_front_faces: bool,
    /// Emitter size for PCSS (metres; degrees for directional lights); the default when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source_size: Option<f32>,
}

/// [`ShadowFilter`] in a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum ShadowFilterDoc {
    Off,
    Hardware2x2,
    Pcf3x3,
    Pcf5x5,
    Poisson16,
    Pcss,
}

impl From<ShadowFilterDoc> for ShadowFilter {
    fn from(f: ShadowFilterDoc) -> Self {
        match f {
            ShadowFilterDoc::Off => ShadowFilter::Off,
            ShadowFilterDoc::Hardware2x2 => ShadowFilter::Hardware2x2,
            ShadowFilterDoc::Pcf3x3 => ShadowFilter::Pcf3x3,
            ShadowFilterDoc::Pcf5x5 => ShadowFilter::Pcf5x5,
            ShadowFilterDoc::Poisson16 => ShadowFilter::Poisson16,
            ShadowFilterDoc::Pcss => ShadowFilter::Pcss,
        }
    }
}

impl From<ShadowFilter> for ShadowFilterDoc {
    fn from(f: ShadowFilter) -> Self {
        match f {
            ShadowFilter::Off => ShadowFilterDoc::Off,
            ShadowFilter::Hardware2x2 => ShadowFilterDoc::Hardware2x2,
            ShadowFilter::Pcf3x3 => ShadowFilterDoc::Pcf3x3,
            ShadowFilter::Pcf5x5 => ShadowFilterDoc::Pcf5x5,
            ShadowFilter::Poisson16 => ShadowFilterDoc::Poisson16,
            ShadowFilter::Pcss => ShadowFilterDoc::Pcss,
        }
    }
}

/// A camera component.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDoc {
    /// Vertical field of view, degrees.
    pub fov_y_degrees: f32,
    /// Near plane distance.
    pub near: f32,
    /// Frames render from the first active camera.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub active: bool,
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod save_tests;
