//! The ECS scene: a hecs world of entities with [`components`], the assets they refer to, and
//! the environment; the transform hierarchy, systems and frame extraction live beside it.

pub mod animate;
pub mod bench;
pub mod commands;
pub mod components;
#[cfg(test)]
mod deep_tests;
pub mod extract;
pub mod hierarchy;
pub mod propagate;
#[cfg(test)]
mod tests;

pub use components::*;

use crate::frame::SceneAssets;
use glam::Vec3;

/// Lighting and background that belong to the scene rather than to an entity.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// Ambient radiance from above.
    pub sky_ambient: Vec3,
    /// Ambient radiance from below.
    pub ground_ambient: Vec3,
    /// Clear colour (linear RGB).
    pub background: Vec3,
    /// Where the skybox came from (kept for saving); its texels are in the scene's assets.
    pub skybox: Option<crate::skybox::SkyboxSource>,
}

impl Default for Environment {
    fn default() -> Self {
        Environment {
            sky_ambient: Vec3::new(0.16, 0.18, 0.22),
            ground_ambient: Vec3::new(0.06, 0.05, 0.04),
            background: Vec3::new(0.02, 0.025, 0.035),
            skybox: None,
        }
    }
}

/// A scene: entities, the assets their render components refer to, and the environment.
#[derive(Default)]
pub struct Scene {
    /// The entities and their components.
    pub world: hecs::World,
    /// Meshes, materials, textures and models, referenced by id from components.
    pub assets: SceneAssets,
    /// Ambient light and background.
    pub environment: Environment,
}
