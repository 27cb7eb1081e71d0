//! Deferred world edits and the update that applies them.
//!
//! During the update the world is shared (`&World`) by systems running on several threads, so
//! nothing may add or remove entities or components. Such edits go into a [`SceneCommands`]
//! queue, from any thread, and are applied when the update ends: the seed engine's "safe memory
//! space moved to the main space at end of frame".

use super::propagate::PropagationReport;
use super::Scene;
use hecs::{Bundle, CommandBuffer, Component, DynamicBundle, Entity, World};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// A queue of world edits, applied at the end of [`Scene::update_with`] (or by
/// [`SceneCommands::apply`]). Cheap to clone; every clone feeds the same queue, from any thread.
///
/// Entities spawned through it get their handle at once (reserved in the world, which is
/// thread-safe through `&World`) but have no components until the queue is applied. A queue
/// must be applied to the world its entities were reserved in; a reserved entity whose edits
/// are never applied stays in that world as an empty entity.
#[derive(Clone, Default)]
pub struct SceneCommands {
    inner: Arc<Queue>,
}

#[derive(Default)]
struct Queue {
    buffer: Mutex<CommandBuffer>,
    len: AtomicUsize,
}

impl SceneCommands {
    /// An empty queue.
    pub fn new() -> SceneCommands {
        SceneCommands::default()
    }

    fn buffer(&self) -> MutexGuard<'_, CommandBuffer> {
        self.inner.len.fetch_add(1, Ordering::Relaxed);
        // A panic while pushing cannot leave the buffer half-written (each push is one call
        // that completes before the guard drops), so a poisoned lock is still sound to use.
        self.inner.buffer.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Spawns an entity with `components` when the queue is applied; the returned handle is
    /// valid at once (for parenting, or for further queued edits) and in `world` afterwards.
    pub fn spawn(&self, world: &World, components: impl DynamicBundle) -> Entity {
        let entity = world.reserve_entity();
        self.buffer().insert(entity, components);
        entity
    }

    /// Adds (or replaces) `components` on `entity`; ignored if it is gone by then.
    pub fn insert(&self, entity: Entity, components: impl DynamicBundle) {
        self.buffer().insert(entity, components);
    }

    /// Adds (or replaces) one component on `entity`; ignored if it is gone by then.
    pub fn insert_one(&self, entity: Entity, component: impl Component) {
        self.buffer().insert_one(entity, component);
    }

    /// Removes the components `T` (a bundle type) from `entity`, where present.
    pub fn remove<T: Bundle + 'static>(&self, entity: Entity) {
        self.buffer().remove::<T>(entity);
    }

    /// Removes one component from `entity`, where present.
    pub fn remove_one<T: Component>(&self, entity: Entity) {
        self.buffer().remove_one::<T>(entity);
    }

    /// Despawns `entity`; ignored if it is gone by then.
    pub fn despawn(&self, entity: Entity) {
        self.buffer().despawn(entity);
    }

    /// Number of edits queued since the last apply.
    pub fn len(&self) -> usize {
        self.inner.len.load(Ordering::Relaxed)
    }

    /// True when nothing is queued.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Applies every queued edit to `world`, in the order they were queued (per thread; edits
    /// from different threads interleave in lock order), and returns how many there were.
    pub fn apply(&self, world: &mut World) -> usize {
        let mut buffer = self.inner.buffer.lock().unwrap_or_else(PoisonError::into_inner);
        let applied = self.inner.len.swap(0, Ordering::Relaxed);
        buffer.run_on(world);
        // Entities reserved without a queued edit (none from this type, but `World` allows it)
        // become real here too, so the world is never left with pending reservations.
        world.flush();
        applied
    }
}

/// What one update did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UpdateReport {
    /// Queued edits applied at the end of the update.
    pub applied_commands: usize,
    /// The transform propagation.
    pub propagation: PropagationReport,
}

impl Scene {
    /// One update without systems of the caller: TRS animation, then transform propagation.
    pub fn update(&mut self, dt: f32) -> UpdateReport {
        self.update_with(dt, &SceneCommands::new(), |_, _| {})
    }

    /// One update: `systems` (scripts, game logic: they get the shared world and the queue,
    /// and may fan out on rayon), then TRS animation, then the queued edits are applied, then
    /// transform propagation.
    ///
    /// Propagation runs once, after the edits, rather than before and again after: the
    /// second run would overwrite everything the first computed, and this way entities spawned
    /// during the update are placed correctly in this very frame (no frame of latency).
    pub fn update_with(
        &mut self,
        dt: f32,
        commands: &SceneCommands,
        systems: impl FnOnce(&World, &SceneCommands),
    ) -> UpdateReport {
        systems(&self.world, commands);
        self.animate(dt);
        let applied_commands = commands.apply(&mut self.world);
        let propagation = self.propagate_transforms();
        UpdateReport { applied_commands, propagation }
    }
}
