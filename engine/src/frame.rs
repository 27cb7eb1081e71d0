//! The frame description the renderer reads: what to draw this frame, as immutable data.
//!
//! Meshes, materials and textures live in [`SceneAssets`], uploaded once; a [`FrameScene`]
//! refers to them by index and carries everything that changes per frame.

use crate::camera::Camera;
use crate::light::{LightKind, ShadowSettings};
use crate::material::Material;
use crate::math::Aabb;
use crate::mesh::MeshData;
use crate::texture::sampling::TextureSampling;
use crate::texture::{ColorSpace, TextureData};
use glam::{Mat4, Vec3};
use std::sync::Arc;

/// Index of a mesh in [`SceneAssets::meshes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MeshId(pub u32);

/// Index of a material in [`SceneAssets::materials`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialId(pub u32);

/// Index of a model in [`SceneAssets::models`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ModelId(pub u32);

/// What a render component draws: one or more meshes, each with its material (an OBJ with
/// several objects or materials is one model of several parts).
#[derive(Clone, Debug, Default)]
pub struct Model {
    /// Display name (the file name for loaded models).
    pub name: String,
    /// (mesh, material) pairs.
    pub parts: Vec<(MeshId, MaterialId)>,
    /// Union of the parts' object-space bounds.
    pub aabb: Aabb,
    /// Where it came from, so a scene file can refer to it again.
    pub source: ModelSource,
}

/// The origin of a model.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum ModelSource {
    /// Built in code (not saved by reference).
    #[default]
    Generated,
    /// A unit plane (XZ, facing +Y).
    Plane,
    /// A unit cube.
    Cube,
    /// A unit-radius sphere.
    Sphere,
    /// An OBJ or glTF file, by path (a glTF as a whole: every node's meshes, placed).
    File(std::path::PathBuf),
    /// One part of a glTF file.
    GltfPart {
        /// The file, by path.
        file: std::path::PathBuf,
        /// Which part.
        part: GltfPart,
    },
}

/// A part of a glTF file a model can be made of, by name, or by `#index` when its name is
/// missing or not unique.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum GltfPart {
    /// One mesh (all its primitives), in its own object space.
    Mesh(String),
    /// One node and its descendants' meshes, placed relative to the node.
    Node(String),
}

/// A material with its textures resolved to indices into [`SceneAssets::textures`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialAsset {
    /// The material's parameters.
    pub material: Material,
    /// Base colour texture, or none for plain white.
    pub base_color_texture: Option<usize>,
    /// Tangent-space normal map (a linear texture), or none for the mesh's own normals.
    pub normal_texture: Option<usize>,
    /// Linear roughness in G and metalness in B (glTF's packing), times the factors.
    pub metallic_roughness_texture: Option<usize>,
    /// Linear ambient occlusion in R.
    pub occlusion_texture: Option<usize>,
    /// sRGB emitted colour, times the emissive factor.
    pub emissive_texture: Option<usize>,
    /// How each slot is read, indexed by [`TextureSlot`].
    pub sampling: [TextureSampling; TextureSlot::COUNT],
}

/// The texture slots of a material, in the order of [`MaterialAsset::sampling`] (and of the
/// shaders' per-slot uniforms).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TextureSlot {
    /// [`MaterialAsset::base_color_texture`].
    BaseColor,
    /// [`MaterialAsset::metallic_roughness_texture`].
    MetallicRoughness,
    /// [`MaterialAsset::normal_texture`].
    Normal,
    /// [`MaterialAsset::occlusion_texture`].
    Occlusion,
    /// [`MaterialAsset::emissive_texture`].
    Emissive,
}

impl TextureSlot {
    /// How many slots there are.
    pub const COUNT: usize = 5;
    /// Every slot, in order.
    pub const ALL: [TextureSlot; TextureSlot::COUNT] = [
        TextureSlot::BaseColor,
        TextureSlot::MetallicRoughness,
        TextureSlot::Normal,
        TextureSlot::Occlusion,
        TextureSlot::Emissive,
    ];

    /// How the slot's texels are decoded: colour and emission are authored in sRGB, the other
    /// slots hold data.
    pub fn color_space(self) -> ColorSpace {
        match self {
            TextureSlot::BaseColor | TextureSlot::Emissive => ColorSpace::Srgb,
            _ => ColorSpace::Linear,
        }
    }
}

impl MaterialAsset {
    /// `material` with no textures.
    pub fn new(material: Material) -> MaterialAsset {
        MaterialAsset { material, ..MaterialAsset::default() }
    }

    /// The texture in `slot`.
    pub fn texture(&self, slot: TextureSlot) -> Option<usize> {
        match slot {
            TextureSlot::BaseColor => self.base_color_texture,
            TextureSlot::MetallicRoughness => self.metallic_roughness_texture,
            TextureSlot::Normal => self.normal_texture,
            TextureSlot::Occlusion => self.occlusion_texture,
            TextureSlot::Emissive => self.emissive_texture,
        }
    }

    /// The texture in `slot`, to set.
    pub fn texture_mut(&mut self, slot: TextureSlot) -> &mut Option<usize> {
        match slot {
            TextureSlot::BaseColor => &mut self.base_color_texture,
            TextureSlot::MetallicRoughness => &mut self.metallic_roughness_texture,
            TextureSlot::Normal => &mut self.normal_texture,
            TextureSlot::Occlusion => &mut self.occlusion_texture,
            TextureSlot::Emissive => &mut self.emissive_texture,
        }
    }

    /// The material with every texture index moved up by `base` (its textures appended to a
    /// scene's after `base` others).
    pub fn with_texture_base(mut self, base: usize) -> MaterialAsset {
        for slot in TextureSlot::ALL {
            let t = self.texture_mut(slot);
            *t = t.map(|t| t + base);
        }
        self
    }

    /// How `slot` is read.
    pub fn sampling(&self, slot: TextureSlot) -> &TextureSampling {
        &self.sampling[slot as usize]
    }
}

/// Everything the GPU must hold for a scene: uploaded once, referenced by index.
#[derive(Clone, Debug, Default)]
pub struct SceneAssets {
    /// Triangle meshes, shared like the textures (the renderer keeps the vertex buffers of a
    /// mesh it already holds).
    pub meshes: Vec<Arc<MeshData>>,
    /// Materials.
    pub materials: Vec<MaterialAsset>,
    /// Decoded textures, shared: a copy of the assets (an undo step, a paste) costs no texels,
    /// and the renderer knows a texture it already holds by its `Arc` (see
    /// `coal_vk::GpuScene::upload`). Replace a texture to change it (`Arc::make_mut` does).
    pub textures: Vec<Arc<TextureData>>,
    /// The environment's skybox, decoded to linear equirectangular texels; shared like the
    /// textures (the renderer keeps the image of a sky it already holds).
    pub skybox: Option<Arc<crate::skybox::SkyboxImage>>,
    /// Models: what render components refer to.
    pub models: Vec<Model>,
    /// The files textures were decoded from (a texture made in code has none), so that a
    /// changed file can be decoded again ([`SceneAssets::reload_file`]).
    pub texture_files: Vec<TextureFile>,
}

/// Where a texture of [`SceneAssets::textures`] came from.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureFile {
    /// Its index in [`SceneAssets::textures`].
    pub texture: usize,
    /// The file, as the scene named it (resolved against the scene's folder).
    pub path: std::path::PathBuf,
    /// How its texels are decoded (normal maps are linear).
    pub color_space: crate::texture::ColorSpace,
}

impl SceneAssets {
    /// Adds a model made of `parts` and returns its id; bounds come from the meshes.
    pub fn add_model(
        &mut self,
        name: impl Into<String>,
        parts: Vec<(MeshId, MaterialId)>,
        source: ModelSource,
    ) -> ModelId {
        let aabb = parts
            .iter()
            .filter_map(|(m, _)| self.meshes.get(m.0 as usize))
            .fold(Aabb::EMPTY, |acc, m| acc.union(&m.aabb));
        self.models.push(Model { name: name.into(), parts, aabb, source });
        ModelId(self.models.len() as u32 - 1)
    }

    /// Adds one of the unit primitives of scene files and scripts (a 1 x 1 plane, a unit cube, a
    /// unit-radius sphere) with the default material. `source` must be `Plane`, `Cube` or
    /// `Sphere`; anything else adds the sphere.
    pub fn add_primitive(&mut self, source: ModelSource) -> ModelId {
        let (mesh, name, source) = match source {
            ModelSource::Plane => (MeshData::plane(1.0, 1.0), "plane", ModelSource::Plane),
            ModelSource::Cube => (MeshData::cuboid(Vec3::splat(0.5)), "cube", ModelSource::Cube),
            _ => (MeshData::uv_sphere(1.0, 48, 24), "sphere", ModelSource::Sphere),
        };
        self.meshes.push(Arc::new(mesh));
        self.materials.push(MaterialAsset::default());
        let parts = vec![(MeshId(self.meshes.len() as u32 - 1), MaterialId(self.materials.len() as u32 - 1))];
        self.add_model(name, parts, source)
    }

    /// Adds a loaded OBJ: its materials with their textures from `texture` (which adds the
    /// file to the assets, decoded in the colour space given, or finds it there), a default
    /// material for meshes that name none the MTL has, and its meshes as one model. An opacity
    /// texture (`map_d`) is folded into the base colour texture's alpha.
    pub fn add_obj(
        &mut self,
        file: &std::path::Path,
        model: crate::obj::ObjModel,
        texture: &mut dyn FnMut(&mut SceneAssets, &std::path::Path, ColorSpace) -> Option<usize>,
    ) -> ModelId {
        let material_base = self.materials.len() as u32;
        let count = model.materials.len() as u32;
        let mut merged = std::collections::HashMap::new();
        for m in model.materials {
            let mut resolve = |p: &Option<std::path::PathBuf>, space| texture(self, p.as_deref()?, space);
            let mut base_color_texture = resolve(&m.base_color_texture, ColorSpace::Srgb);
            let normal_texture = resolve(&m.normal_texture, ColorSpace::Linear);
            if let Some(mask) = resolve(&m.opacity_texture, ColorSpace::Linear) {
                base_color_texture = Some(*merged.entry((base_color_texture, mask)).or_insert_with(|| {
                    let base = base_color_texture.and_then(|b| self.textures.get(b)).map(|t| &**t);
                    let texture = crate::texture::with_opacity(base, &self.textures[mask]);
                    self.textures.push(Arc::new(texture));
                    self.textures.len() - 1
                }));
            }
            self.materials.push(MaterialAsset {
                base_color_texture,
                normal_texture,
                ..MaterialAsset::new(m)
            });
        }
        self.materials.push(MaterialAsset::default());
        let default = material_base + count;
        let mut parts = Vec::new();
        for mesh in model.meshes {
            let material =
                mesh.material.filter(|&m| (m as u32) < count).map_or(default, |m| material_base + m as u32);
            self.meshes.push(Arc::new(mesh));
            parts.push((MeshId(self.meshes.len() as u32 - 1), MaterialId(material)));
        }
        let name =
            file.file_name().map_or_else(|| file.display().to_string(), |n| n.to_string_lossy().into_owned());
        self.add_model(name, parts, ModelSource::File(file.to_owned()))
    }
}

/// One mesh drawn with one material at one place.
#[derive(Clone, Copy, Debug)]
pub struct DrawItem {
    /// The mesh.
    pub mesh: MeshId,
    /// Its material.
    pub material: MaterialId,
    /// Object to world.
    pub world: Mat4,
    /// The mesh's bounds in world space.
    pub world_aabb: Aabb,
    /// Drawn into shadow maps.
    pub casts_shadows: bool,
    /// Darkened by shadow maps.
    pub receives_shadows: bool,
    /// Blended over the opaque image (its material's opacity is below 1): drawn in the
    /// transparent pass, back to front, after the opaque scene and the sky.
    pub transparent: bool,
    /// Its material emits light or has an occlusion texture: on the deferred path the G-buffer
    /// then needs its emission target.
    pub emission_target: bool,
    /// Its material is alpha-masked: depth-only passes (shadow maps) bind the material and
    /// draw it through the alpha test.
    pub alpha_masked: bool,
    /// The entity this draw belongs to, for picking and outlines.
    pub entity: Option<hecs::Entity>,
}

/// A light as the renderer sees it: placed in world space, colour already times intensity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameLight {
    /// Directional, point or spot.
    pub kind: LightKind,
    /// World position (unused by directional lights).
    pub position: Vec3,
    /// Unit direction the light travels (unused by point lights).
    pub direction: Vec3,
    /// Linear RGB radiance scale: colour times intensity.
    pub radiance: Vec3,
    /// Distance where point and spot lights fade to zero.
    pub range: f32,
    /// Spot: cosine of the inner half-angle.
    pub cos_inner: f32,
    /// Spot: cosine of the outer half-angle.
    pub cos_outer: f32,
    /// Renders a shadow map.
    pub casts_shadows: bool,
    /// Its shadow settings.
    pub shadow: ShadowSettings,
}

impl FrameLight {
    /// A sun travelling along `direction` (normalised here; a zero vector points straight down).
    pub fn directional(direction: Vec3, color: Vec3, intensity: f32) -> FrameLight {
        FrameLight {
            kind: LightKind::Directional,
            position: Vec3::ZERO,
            direction: direction.normalize_or(Vec3::NEG_Y),
            radiance: color * intensity,
            range: f32::INFINITY,
            cos_inner: -1.0,
            cos_outer: -1.0,
            casts_shadows: false,
            shadow: ShadowSettings::default(),
        }
    }
}

/// The immutable snapshot of one frame.
#[derive(Clone, Debug)]
pub struct FrameScene {
    /// The viewpoint.
    pub camera: Camera,
    /// Every light, in entity order.
    pub lights: Vec<FrameLight>,
    /// Ambient radiance from above.
    pub sky_ambient: Vec3,
    /// Ambient radiance from below.
    pub ground_ambient: Vec3,
    /// Clear colour (linear RGB).
    pub background: Vec3,
    /// The scene has a skybox image (`SceneAssets::skybox`), so it calls for a sky pass.
    pub skybox: bool,
    /// What to draw.
    pub draws: Vec<DrawItem>,
}

impl FrameScene {
    /// The union of every draw's world bounds.
    pub fn bounds(&self) -> Aabb {
        self.draws.iter().fold(Aabb::EMPTY, |acc, d| acc.union(&d.world_aabb))
    }
}

impl DrawItem {
    /// The matrix that maps object normals to world normals: the cofactor of the upper 3x3
    /// (det * inverse-transpose), signed so a mirrored object keeps outward normals.
    ///
    /// Unlike the inverse transpose it exists for zero scale: a flattened axis gives the
    /// flattened surface's normal instead of a division by zero.
    pub fn normal_matrix(&self) -> glam::Mat3 {
        let m = glam::Mat3::from_mat4(self.world);
        let (c0, c1, c2) = (m.x_axis, m.y_axis, m.z_axis);
        let cofactor = glam::Mat3::from_cols(c1.cross(c2), c2.cross(c0), c0.cross(c1));
        if self.mirrored() {
            -cofactor
        } else {
            cofactor
        }
    }

    /// Whether the transform flips handedness, which flips the triangles' winding on screen.
    pub fn mirrored(&self) -> bool {
        glam::Mat3::from_mat4(self.world).determinant() < 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn item(world: Mat4) -> DrawItem {
        DrawItem {
            mesh: MeshId(0),
            material: MaterialId(0),
            world,
            world_aabb: Aabb::EMPTY,
            casts_shadows: true,
            receives_shadows: true,
            transparent: false,
            emission_target: false,
            alpha_masked: false,
            entity: None,
        }
    }

    #[test]
    fn normal_matrix_of_flattened_axis_keeps_the_surface_normal() {
        let n = item(Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0))).normal_matrix() * Vec3::Y;
        assert!(n.is_finite());
        assert!(n.normalize().abs_diff_eq(Vec3::Y, 1e-6));
    }

    #[test]
    fn mirrored_transform_keeps_outward_normals() {
        let d = item(Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
        assert!(d.mirrored());
        // The +X face of a mirrored cube ends up facing -X, and its normal must follow.
        let n = d.normal_matrix() * Vec3::X;
        assert!(n.normalize().abs_diff_eq(-Vec3::X, 1e-6));
    }

    #[test]
    fn non_uniform_scale_keeps_normals_perpendicular() {
        let d = item(Mat4::from_scale(Vec3::new(4.0, 1.0, 1.0)));
        // A surface along the (1,1,0) diagonal has normal (1,-1,0).
        let tangent = Mat3::from_mat4(d.world) * Vec3::new(1.0, 1.0, 0.0);
        let n = d.normal_matrix() * Vec3::new(1.0, -1.0, 0.0);
        assert!(tangent.dot(n).abs() < 1e-5);
    }

    use glam::Mat3;
}
