//! The components of a scene entity: the seed engine's five concepts (world transform,
//! parent-local transform, TRS animation, render, light) plus name and camera.

use crate::frame::{MaterialId, ModelId};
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

/// The kind of a light.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LightKind {
    /// Parallel rays along the entity's -Z axis (the sun).
    #[default]
    Directional,
    /// From the entity's position in every direction.
    Point,
    /// From the entity's position along its -Z axis, within a cone.
    Spot,
}

/// How a shadow map is filtered.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShadowFilter {
    /// One sample, hard edges.
    Off,
    /// One hardware 2x2 compare.
    Hardware2x2,
    /// 3x3 percentage-closer filtering.
    #[default]
    Pcf3x3,
    /// 5x5 PCF with bilinear-compare taps.
    Pcf5x5,
    /// 16 Poisson-disk taps.
    Poisson16,
    /// Percentage-closer soft shadows.
    Pcss,
}

impl ShadowFilter {
    /// Every filter, cheapest first.
    pub const ALL: [ShadowFilter; 6] = [
        ShadowFilter::Off,
        ShadowFilter::Hardware2x2,
        ShadowFilter::Pcf3x3,
        ShadowFilter::Pcf5x5,
        ShadowFilter::Poisson16,
        ShadowFilter::Pcss,
    ];

    /// Its name in `--set shadow_filter=`, Lua scripts and the editor.
    pub fn name(self) -> &'static str {
        match self {
            ShadowFilter::Off => "off",
            ShadowFilter::Hardware2x2 => "hw2x2",
            ShadowFilter::Pcf3x3 => "pcf3x3",
            ShadowFilter::Pcf5x5 => "pcf5x5",
            ShadowFilter::Poisson16 => "poisson16",
            ShadowFilter::Pcss => "pcss",
        }
    }

    /// The filter called `name` (see [`ShadowFilter::name`]).
    pub fn from_name(name: &str) -> Option<ShadowFilter> {
        ShadowFilter::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// A light's shadow-map settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    /// Shadow-map width and height in texels.
    pub resolution: u32,
    /// Constant depth bias (in depth-buffer units).
    pub constant_bias: f32,
    /// Slope-scaled depth bias factor.
    pub slope_bias: f32,
    /// Offset along the normal, in shadow-map texels, growing as the light grazes the surface.
    pub normal_offset: f32,
    /// Filter.
    pub filter: ShadowFilter,
    /// Render only back faces into the map (front faces culled): closed casters then need
    /// less bias, but open or single-sided ones (a ground plane) stop casting.
    pub cull_front_faces: bool,
    /// Size of the emitter for PCSS's soft edges: the diameter in metres of a point or spot
    /// light, the angular diameter in degrees of a directional one.
    pub source_size: f32,
}

impl Default for ShadowSettings {
    fn default() -> Self {
        ShadowSettings {
            resolution: 2048,
            constant_bias: 1.0,
            slope_bias: 1.5,
            normal_offset: 1.0,
            filter: ShadowFilter::Pcf3x3,
            cull_front_faces: false,
            source_size: 0.2,
        }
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

#[cfg(test)]
mod filter_name_tests {
    use super::ShadowFilter;

    #[test]
    fn every_shadow_filter_name_parses_back_to_it_and_others_do_not() {
        for f in ShadowFilter::ALL {
            assert_eq!(ShadowFilter::from_name(f.name()), Some(f));
        }
        assert_eq!(ShadowFilter::from_name("PCSS"), None, "names are lowercase");
        assert_eq!(ShadowFilter::from_name("pcf"), None);
    }
}
