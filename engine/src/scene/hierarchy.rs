//! The transform hierarchy: spawning placed entities, re-parenting with or without keeping the
//! world transform, and walking an entity's ancestors.
//!
//! An entity's [`Parent`] counts only while the parent exists and has a [`Transform`]; otherwise
//! the entity is a root. Propagation ([`super::propagate`]) and [`Scene::world_matrix`] agree on
//! that rule, so a child re-parented with `keep_world` lands exactly where propagation puts it.

use super::components::{CameraComponent, Light, Parent, Render, Transform, WorldBounds, WorldTransform};
use super::Scene;
use crate::frame::ModelId;
use crate::math::Aabb;
use glam::{Mat3, Mat4, Quat, Vec3};
use hecs::Entity;

/// What a hierarchy edit can refuse; on every error nothing has changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SceneError {
    /// The entity was despawned (or never existed).
    #[error("entity {0:?} does not exist")]
    NoSuchEntity(Entity),
    /// Making `parent` the parent of `child` would close a loop (`parent` is `child` or one of
    /// its descendants).
    #[error("making {parent:?} the parent of {child:?} would make a cycle")]
    Cycle {
        /// The entity being re-parented.
        child: Entity,
        /// The refused parent.
        parent: Entity,
    },
    /// The entity's world matrix has no inverse (a zero scale) or is not finite, so a child
    /// cannot keep its world transform under it (or the child's own cannot be kept).
    #[error("the world matrix of {0:?} is not invertible")]
    Singular(Entity),
}

impl Scene {
    /// Spawns a placed entity (`Transform` and `WorldTransform`), under `parent` if given.
    pub fn spawn_node(&mut self, transform: Transform, parent: Option<Entity>) -> Result<Entity, SceneError> {
        if let Some(p) = parent.filter(|p| !self.world.contains(*p)) {
            return Err(SceneError::NoSuchEntity(p));
        }
        let e = self.world.spawn((transform, WorldTransform::default()));
        if let Some(p) = parent {
            // A fresh entity has no descendants, so this cannot make a cycle.
            let _ = self.world.insert_one(e, Parent(p));
        }
        Ok(e)
    }

    /// Spawns a root entity drawing `model` at `transform` (bounds are filled in by propagation).
    pub fn spawn_model(&mut self, model: ModelId, transform: Transform) -> Entity {
        self.world.spawn((transform, WorldTransform::default(), WorldBounds(Aabb::EMPTY), Render::new(model)))
    }

    /// Spawns a root light placed and aimed by `transform` (it shines along its -Z).
    pub fn spawn_light(&mut self, light: Light, transform: Transform) -> Entity {
        self.world.spawn((transform, WorldTransform::default(), light))
    }

    /// Spawns a root camera placed by `transform` (it looks along its -Z).
    pub fn spawn_camera(&mut self, camera: CameraComponent, transform: Transform) -> Entity {
        self.world.spawn((transform, WorldTransform::default(), camera))
    }

    /// The parent that counts for propagation: it exists and has a [`Transform`].
    pub fn parent(&self, entity: Entity) -> Option<Entity> {
        let parent = self.world.get::<&Parent>(entity).ok()?.0;
        self.world.satisfies::<&Transform>(parent).unwrap_or(false).then_some(parent)
    }

    /// The entities whose [`Parent`] is `entity`. A scan of every parented entity: for editors
    /// and tools, not for per-frame systems.
    pub fn children(&self, entity: Entity) -> Vec<Entity> {
        let mut query = self.world.query::<&Parent>();
        query.iter().filter(|(_, p)| p.0 == entity).map(|(e, _)| e).collect()
    }

    /// Object-to-world matrix computed now from the local transforms up the hierarchy (not the
    /// possibly stale [`WorldTransform`]). An entity without a `Transform` is at the origin.
    pub fn world_matrix(&self, entity: Entity) -> Result<Mat4, SceneError> {
        if !self.world.contains(entity) {
            return Err(SceneError::NoSuchEntity(entity));
        }
        let mut chain = Vec::new();
        let mut at = Some(entity);
        // The bound stops a cycle made by inserting `Parent` directly (set_parent refuses them).
        while let Some(e) = at.filter(|_| chain.len() <= self.world.len() as usize) {
            match self.world.get::<&Transform>(e) {
                Ok(t) => chain.push(t.matrix()),
                Err(_) => break,
            }
            at = self.parent(e);
        }
        Ok(chain.iter().rev().fold(Mat4::IDENTITY, |world, local| world * *local))
    }

    /// Makes `parent` the parent of `child` (`None`: a root).
    ///
    /// With `keep_world` the child's local [`Transform`] is recomputed so its world matrix stays
    /// the same; without, the local transform is kept and the child moves with its new parent.
    /// A shear (a rotated child under a non-uniformly scaled parent) has no TRS form, so then
    /// the closest TRS is kept. Refuses, changing nothing, a despawned entity, a parent that
    /// would make a cycle (including `child` itself), and with `keep_world` a parent whose
    /// world matrix is singular.
    pub fn set_parent(
        &mut self,
        child: Entity,
        parent: Option<Entity>,
        keep_world: bool,
    ) -> Result<(), SceneError> {
        if !self.world.contains(child) {
            return Err(SceneError::NoSuchEntity(child));
        }
        if let Some(p) = parent {
            if !self.world.contains(p) {
                return Err(SceneError::NoSuchEntity(p));
            }
            if self.is_ancestor_or_self(child, p) {
                return Err(SceneError::Cycle { child, parent: p });
            }
        }
        let new_local = if keep_world {
            let child_world = self.world_matrix(child)?;
            if !child_world.is_finite() {
                return Err(SceneError::Singular(child));
            }
            let parent_world = match parent {
                Some(p) if self.world.satisfies::<&Transform>(p).unwrap_or(false) => {
                    Some((p, self.world_matrix(p)?))
                }
                _ => None,
            };
            let local = match parent_world {
                Some((p, m)) => {
                    let det = Mat3::from_mat4(m).determinant();
                    let inverse = m.inverse();
                    if det == 0.0 || !det.is_finite() || !inverse.is_finite() {
                        return Err(SceneError::Singular(p));
                    }
                    inverse * child_world
                }
                None => child_world,
            };
            Some(decompose(&local).ok_or(SceneError::Singular(parent.unwrap_or(child)))?)
        } else {
            None
        };

        // Every check passed: from here on the edit cannot fail.
        match parent {
            Some(p) => {
                let _ = self.world.insert_one(child, Parent(p));
            }
            None => {
                let _ = self.world.remove_one::<Parent>(child);
            }
        }
        if let Some(local) = new_local {
            let _ = self.world.insert_one(child, local);
        }
        Ok(())
    }

    /// Whether `ancestor` is `entity` or reached from it through `Parent` links.
    fn is_ancestor_or_self(&self, ancestor: Entity, entity: Entity) -> bool {
        let mut at = Some(entity);
        let mut steps = 0usize;
        while let Some(e) = at {
            // A pre-existing loop not through `ancestor` would spin forever; it is broken data,
            // and refusing to attach to it is the safe answer.
            if e == ancestor || steps > self.world.len() as usize {
                return true;
            }
            steps += 1;
            at = self.world.get::<&Parent>(e).ok().map(|p| p.0);
        }
        false
    }
}

/// `m` as translation, rotation and scale (a shear is dropped), or `None` when not finite.
///
/// glam's `to_scale_rotation_translation` divides by each axis length, so a zero-scale axis
/// would give a NaN rotation; such an axis is rebuilt from the others so the rotation stays a
/// unit quaternion and the zero scale is kept.
pub fn decompose(m: &Mat4) -> Option<Transform> {
    if !m.is_finite() {
        return None;
    }
    let (scale, rotation, translation) = m.to_scale_rotation_translation();
    if scale.is_finite() && rotation.is_finite() {
        return Some(Transform { translation, rotation: rotation.normalize(), scale });
    }
    let axes = [m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate()];
    let lengths = Vec3::new(axes[0].length(), axes[1].length(), axes[2].length());
    // Anything this short relative to the longest axis is a flattened axis.
    let tiny = lengths.max_element() * 1e-6;
    let unit: Vec<Option<Vec3>> =
        axes.iter().zip(lengths.to_array()).map(|(a, l)| (l > tiny).then(|| *a / l)).collect();
    let basis = match (unit[0], unit[1], unit[2]) {
        (Some(x), Some(y), Some(z)) => [x, y, z],
        (None, Some(y), Some(z)) => [y.cross(z).normalize_or(Vec3::X), y, z],
        (Some(x), None, Some(z)) => [x, z.cross(x).normalize_or(Vec3::Y), z],
        (Some(x), Some(y), None) => [x, y, x.cross(y).normalize_or(Vec3::Z)],
        (Some(x), None, None) => {
            let (y, z) = x.any_orthonormal_pair();
            [x, y, z]
        }
        (None, Some(y), None) => {
            let (z, x) = y.any_orthonormal_pair();
            [x, y, z]
        }
        (None, None, Some(z)) => {
            let (x, y) = z.any_orthonormal_pair();
            [x, y, z]
        }
        (None, None, None) => [Vec3::X, Vec3::Y, Vec3::Z],
    };
    // Gram-Schmidt, so a slightly sheared input still yields a rotation.
    let x = basis[0];
    let y = (basis[1] - x * x.dot(basis[1])).normalize_or(x.any_orthonormal_vector());
    let z = x.cross(y);
    let rotation = Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize();
    let flip = if z.dot(basis[2]) < 0.0 { -1.0 } else { 1.0 };
    let scale = Vec3::new(
        if unit[0].is_some() { lengths.x } else { 0.0 },
        if unit[1].is_some() { lengths.y } else { 0.0 },
        if unit[2].is_some() { lengths.z * flip } else { 0.0 },
    );
    let t = Transform { translation: m.w_axis.truncate(), rotation, scale };
    (t.rotation.is_finite() && t.scale.is_finite()).then_some(t)
}
