//! Component writes of one update, staged so scripts read their own writes, then queued.
//!
//! During the update the world is shared with other systems, so scripts never write it.
//! Each write lands here instead, one slot per component type; a read looks here first and
//! then in the world. That lets two partial writes (`set_position`, then `set_rotation`)
//! compose, and lets a later script in the same update see an earlier one's write. When the
//! scripts are done, [`Staging::flush`] turns every staged write into a [`SceneCommands`] edit,
//! applied at the end of the update with every other system's.

use crate::script::Script;
use coal_engine::scene::commands::SceneCommands;
use coal_engine::scene::{CameraComponent, Light, Name, Parent, Render, Transform, TrsAnimation};
use hecs::{Entity, World};
use std::collections::hash_map::Entry;
use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// A hasher for entity keys: hecs ids are small and dense, so a multiply spreads them well, and
/// it is several times cheaper than SipHash on the per-entity path.
#[derive(Default)]
pub(crate) struct EntityHasher(u64);

impl Hasher for EntityHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u32(&mut self, n: u32) {
        self.write_u64(n as u64);
    }
    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(29) ^ n).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

/// A map keyed by entity.
pub(crate) type EntityMap<T> = HashMap<Entity, T, BuildHasherDefault<EntityHasher>>;
/// A set of entities.
pub(crate) type EntitySet = HashSet<Entity, BuildHasherDefault<EntityHasher>>;

/// A component type scripts may write: where its staged writes live.
pub(crate) trait Staged: hecs::Component + Clone {
    fn slot(staging: &Staging) -> &EntityMap<Option<Self>>;
    fn slot_mut(staging: &mut Staging) -> &mut EntityMap<Option<Self>>;
}

macro_rules! staged {
    ($($ty:ty => $field:ident),* $(,)?) => {
        /// Staged writes of one update (`None`: the component is removed).
        #[derive(Default)]
        pub(crate) struct Staging {
            $($field: EntityMap<Option<$ty>>,)*
            /// Entities scripts spawned this update: alive, though not in the world yet.
            spawned: EntitySet,
            /// Entities scripts despawned this update: dead to scripts at once.
            despawned: EntitySet,
        }
        $(impl Staged for $ty {
            fn slot(staging: &Staging) -> &EntityMap<Option<Self>> { &staging.$field }
            fn slot_mut(staging: &mut Staging) -> &mut EntityMap<Option<Self>> { &mut staging.$field }
        })*
        impl Staging {
            fn flush_components(&mut self, commands: &SceneCommands) {
                $(flush_slot(&mut self.$field, &self.despawned, commands);)*
            }
            fn forget(&mut self, entity: Entity) {
                $(self.$field.remove(&entity);)*
            }
        }
    };
}

staged! {
    Transform => transforms,
    Name => names,
    Render => renders,
    Light => lights,
    CameraComponent => cameras,
    TrsAnimation => animations,
    Parent => parents,
    Script => scripts,
}

fn flush_slot<T: Staged>(slot: &mut EntityMap<Option<T>>, despawned: &EntitySet, commands: &SceneCommands) {
    for (entity, component) in slot.drain() {
        if despawned.contains(&entity) {
            continue;
        }
        match component {
            Some(c) => commands.insert_one(entity, c),
            None => commands.remove_one::<T>(entity),
        }
    }
}

impl Staging {
    /// Whether scripts may still use `entity`: spawned this update, or in the world and not
    /// despawned since.
    pub fn alive(&self, world: &World, entity: Entity) -> bool {
        !self.despawned.contains(&entity) && (self.spawned.contains(&entity) || world.contains(entity))
    }

    /// `entity`'s component `T` as scripts see it: the staged write, else the world's.
    pub fn get<T: Staged>(&self, world: &World, entity: Entity) -> Option<T> {
        match T::slot(self).get(&entity) {
            Some(staged) => staged.clone(),
            None => world.get::<&T>(entity).ok().map(|c| (*c).clone()),
        }
    }

    /// Whether `get` would find a component, without cloning it.
    pub fn has<T: Staged>(&self, world: &World, entity: Entity) -> bool {
        match T::slot(self).get(&entity) {
            Some(staged) => staged.is_some(),
            None => world.satisfies::<&T>(entity).unwrap_or(false),
        }
    }

    /// Stages `component` (or its removal) on `entity`.
    pub fn set<T: Staged>(&mut self, entity: Entity, component: Option<T>) {
        T::slot_mut(self).insert(entity, component);
    }

    /// Edits `entity`'s `T` in place, starting from the staged value, else the world's, else
    /// `default`: one map lookup for the read and the write.
    pub fn edit<T: Staged>(&mut self, world: &World, entity: Entity, default: T, edit: impl FnOnce(&mut T)) {
        match T::slot_mut(self).entry(entity) {
            Entry::Occupied(mut staged) => edit(staged.get_mut().get_or_insert(default)),
            Entry::Vacant(slot) => {
                let mut c = world.get::<&T>(entity).map_or(default, |c| (*c).clone());
                edit(&mut c);
                slot.insert(Some(c));
            }
        }
    }

    /// Spawns an entity: reserved in the world now (so the handle is final), with a
    /// `WorldTransform` queued so propagation places it this very update.
    pub fn spawn(&mut self, world: &World, commands: &SceneCommands) -> Entity {
        let entity = commands.spawn(world, (coal_engine::scene::WorldTransform::default(),));
        self.spawned.insert(entity);
        self.set(entity, Some(Transform::IDENTITY));
        entity
    }

    /// Despawns `entity` for scripts now and for the world at the end of the update.
    pub fn despawn(&mut self, entity: Entity) {
        self.forget(entity);
        self.spawned.remove(&entity);
        self.despawned.insert(entity);
    }

    /// Entities spawned this update and still alive.
    pub fn spawned(&self) -> impl Iterator<Item = Entity> + '_ {
        self.spawned.iter().copied()
    }

    /// The staged write of `T` on `entity`, if any (`Some(None)`: staged removal).
    pub fn staged_one<T: Staged>(&self, entity: Entity) -> Option<Option<&T>> {
        T::slot(self).get(&entity).map(Option::as_ref)
    }

    /// Staged writes of component `T`.
    pub fn staged<T: Staged>(&self) -> impl Iterator<Item = (Entity, Option<&T>)> + '_ {
        T::slot(self).iter().map(|(e, c)| (*e, c.as_ref()))
    }

    /// Drops every staged edit; entities spawned this update are despawned again (they are
    /// already reserved in the world).
    pub fn discard(&mut self, commands: &SceneCommands) {
        for entity in self.spawned.drain() {
            commands.despawn(entity);
        }
        let _ = std::mem::take(self);
    }

    /// Queues every staged edit into `commands` and empties the stage (keeping its memory).
    pub fn flush(&mut self, commands: &SceneCommands) {
        self.flush_components(commands);
        for entity in self.despawned.drain() {
            commands.despawn(entity);
        }
        self.spawned.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn reads_see_staged_writes_and_the_world_sees_them_after_apply() {
        let mut world = World::new();
        let e = world.spawn((Transform::IDENTITY,));
        let commands = SceneCommands::new();
        let mut staging = Staging::default();
        let moved = Transform::from_translation(Vec3::X);
        staging.set(e, Some(moved));
        assert_eq!(staging.get::<Transform>(&world, e), Some(moved));
        assert_eq!(*world.get::<&Transform>(e).unwrap(), Transform::IDENTITY);
        staging.flush(&commands);
        commands.apply(&mut world);
        assert_eq!(*world.get::<&Transform>(e).unwrap(), moved);
    }

    #[test]
    fn despawned_entities_are_dead_at_once_and_their_writes_dropped() {
        let mut world = World::new();
        let e = world.spawn((Transform::IDENTITY,));
        let commands = SceneCommands::new();
        let mut staging = Staging::default();
        staging.set(e, Some(Name("x".into())));
        staging.despawn(e);
        assert!(!staging.alive(&world, e));
        staging.flush(&commands);
        commands.apply(&mut world);
        assert!(!world.contains(e));
    }
}
