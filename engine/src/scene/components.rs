//! The components of a scene entity: the seed engine's five concepts (world transform,
//! parent-local transform, TRS animation, render, light) plus name and camera.

use crate::frame::{MaterialId, ModelId};
pub use crate::light::{LightKind, ShadowFilter, ShadowSettings};
use glam::{Mat4, Quat, Vec3};

/// A human-readable name, unique or not.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Name(pub String);

/// Translation, rotation and scale relative to the parent (or to the world without one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Position.
    pub translation: Vec3,
    /// Orientation (unit quaternion).
    pub rotation: Quat,
    /// Per-axis scale; zero and negative are legal.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    /// No translation, rotation or scale.
    pub const IDENTITY: Transform =
        Transform { translation: Vec3::ZERO, rotation: Quat::IDENTITY, scale: Vec3::ONE };

    /// A translation only.
    pub fn from_translation(translation: Vec3) -> Transform {
        Transform { translation, ..Transform::IDENTITY }
    }

    /// The local-to-parent matrix.
    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// The parent-local transform's link: this entity's [`Transform`] is relative to `0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Parent(pub hecs::Entity);

/// Derived each update from the hierarchy: object to world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldTransform(pub Mat4);

impl Default for WorldTransform {
    fn default() -> Self {
        WorldTransform(Mat4::IDENTITY)
    }
}

/// Derived each update: the entity's model bounds in world space (Arvo's transformed AABB).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldBounds(pub crate::math::Aabb);

/// TRS animation: the transform changes every frame by these rates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrsAnimation {
    /// Units per second added to the translation.
    pub translation_rate: Vec3,
    /// Radians per second about each local axis (applied as a rotation by `rate * dt`).
    pub rotation_rate: Vec3,
    /// Added to the scale per second.
    pub scale_rate: Vec3,
}

/// Drawn geometry: a model (one or more mesh + material parts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Render {
    /// The model.
    pub model: ModelId,
    /// Replaces every part's material when set.
    pub material_override: Option<MaterialId>,
    /// Drawn into shadow maps.
    pub casts_shadows: bool,
    /// Darkened by shadow maps.
    pub receives_shadows: bool,
    /// Drawn at all.
    pub visible: bool,
}

impl Render {
    /// A visible model that casts and receives shadows.
    pub fn new(model: ModelId) -> Render {
        Render { model, material_override: None, casts_shadows: true, receives_shadows: true, visible: true }
    }
}

/// A light source, placed and aimed by the entity's world transform (it shines along -Z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Directional, point or spot.
    pub kind: LightKind,
    /// Linear RGB colour.
    pub color: Vec3,
    /// Multiplier of `color`.
    pub intensity: f32,
    /// Distance where point and spot lights fade to zero (a smooth window, not a cut).
    pub range: f32,
    /// Spot: half-angle of full intensity, radians.
    pub inner_cone: f32,
    /// Spot: half-angle where intensity reaches zero, radians.
    pub outer_cone: f32,
    /// Renders a shadow map.
    pub casts_shadows: bool,
    /// Its shadow map's settings.
    pub shadow: ShadowSettings,
}

impl Default for Light {
    fn default() -> Self {
        Light {
            kind: LightKind::Directional,
            color: Vec3::ONE,
            intensity: 1.0,
            range: 10.0,
            inner_cone: 0.3,
            outer_cone: 0.5,
            casts_shadows: false,
            shadow: ShadowSettings::default(),
        }
    }
}

/// A perspective camera placed by the entity's world transform, looking along -Z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraComponent {
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Near plane distance (the far plane is at infinity).
    pub near: f32,
    /// The camera frames are rendered from (the first active one wins).
    pub active: bool,
}

impl Default for CameraComponent {
    fn default() -> Self {
        CameraComponent { fov_y: 0.8, near: 0.05, active: true }
    }
}

/// Marker set by transform propagation on an entity whose world matrix cannot be used: not
/// finite, or its determinant under- or overflows `f32` (uniform scale 1e-20 or 1e20), so the
/// renderer's normal matrix would silently become zero or infinite. Extraction skips it; it is
/// removed again once the transform is usable.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Degenerate;
