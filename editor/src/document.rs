//! The edited scene and its history.
//!
//! Every change the editor makes goes through [`Document::change`]: the states of the entities it
//! touches are captured before and after, and the pair becomes one undo step. An entity's state
//! is the set of components the editor knows ([`EntityState`]); undoing restores the same
//! [`hecs::Entity`] handle (`spawn_at`), so later steps that name it stay valid. The derived
//! components (world transform and bounds) are rebuilt by the next transform propagation.

pub use crate::selection::{Pick, Selection};
use coal_engine::frame::MaterialAsset;
use coal_engine::math::Aabb;
use coal_engine::scene::hierarchy::SceneError;
use coal_engine::scene::{
    CameraComponent, Light, Name, Parent, Render, Scene, Transform, TrsAnimation, WorldBounds, WorldTransform,
};
use coal_lua::Script;
use hecs::{Entity, EntityBuilder, World};
use std::collections::VecDeque;
use std::path::PathBuf;

/// Undo steps kept; the oldest go first.
pub const HISTORY_LIMIT: usize = 1024;

/// Everything the editor knows about one entity: the components scene files save.
#[derive(Clone, Debug, Default)]
pub struct EntityState {
    /// Display name.
    pub name: Option<String>,
    /// Parent-local transform.
    pub transform: Option<Transform>,
    /// Parent entity.
    pub parent: Option<Entity>,
    /// TRS animation rates.
    pub animation: Option<TrsAnimation>,
    /// Drawn model.
    pub render: Option<Render>,
    /// Light source.
    pub light: Option<Light>,
    /// Camera.
    pub camera: Option<CameraComponent>,
    /// Attached Lua script.
    pub script: Option<Script>,
}

impl PartialEq for EntityState {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
            && self.transform == other.transform
            && self.parent == other.parent
            && self.animation == other.animation
            && self.render == other.render
            && self.light == other.light
            && self.camera == other.camera
            && self.script.as_ref().map(|s| s.path().to_path_buf())
                == other.script.as_ref().map(|s| s.path().to_path_buf())
    }
}

impl EntityState {
    /// The state of `entity`, or `None` when it does not exist.
    pub fn capture(world: &World, entity: Entity) -> Option<EntityState> {
        let e = world.entity(entity).ok()?;
        Some(EntityState {
            name: e.get::<&Name>().map(|n| n.0.clone()),
            transform: e.get::<&Transform>().map(|t| *t),
            parent: e.get::<&Parent>().map(|p| p.0),
            animation: e.get::<&TrsAnimation>().map(|a| *a),
            render: e.get::<&Render>().map(|r| *r),
            light: e.get::<&Light>().map(|l| *l),
            camera: e.get::<&CameraComponent>().map(|c| *c),
            script: e.get::<&Script>().map(|s| (*s).clone()),
        })
    }

    /// Makes `entity` exist with exactly this state (same handle).
    pub(crate) fn restore(&self, world: &mut World, entity: Entity) {
        let mut b = EntityBuilder::new();
        if let Some(n) = &self.name {
            b.add(Name(n.clone()));
        }
        if let Some(t) = self.transform {
            b.add(t);
            b.add(WorldTransform::default());
        }
        if let Some(p) = self.parent {
            b.add(Parent(p));
        }
        if let Some(a) = self.animation {
            b.add(a);
        }
        if let Some(r) = self.render {
            b.add(r);
            b.add(WorldBounds(Aabb::EMPTY));
        }
        if let Some(l) = self.light {
            b.add(l);
        }
        if let Some(c) = self.camera {
            b.add(c);
        }
        if let Some(s) = &self.script {
            b.add(s.clone());
        }
        world.spawn_at(entity, b.build());
    }

    /// The name shown for an entity without one.
    pub fn display_name(&self, entity: Entity) -> String {
        shown_name(self.name.as_deref(), entity)
    }
}

/// The name shown for `entity`: `name`, or its id when it has none (or an empty one).
pub fn shown_name(name: Option<&str>, entity: Entity) -> String {
    match name {
        Some(n) if !n.is_empty() => n.to_string(),
        _ => format!("Entity {}", entity.id()),
    }
}

/// The name shown for `entity` of `world` (see [`shown_name`]).
pub fn entity_name(world: &World, entity: Entity) -> String {
    shown_name(world.get::<&Name>(entity).ok().as_deref().map(|n| n.0.as_str()), entity)
}

/// Whether two material assets are the same: parameters and textures.
pub(crate) fn same_material(a: &MaterialAsset, b: &MaterialAsset) -> bool {
    a == b
}

/// A component the inspector can add or remove.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ComponentKind {
    /// [`Transform`].
    Transform,
    /// [`TrsAnimation`].
    Animation,
    /// [`Render`].
    Render,
    /// [`Light`].
    Light,
    /// [`CameraComponent`].
    Camera,
    /// [`Script`].
    Script,
}

impl ComponentKind {
    /// Every kind, in inspector order.
    pub const ALL: [ComponentKind; 6] = [
        ComponentKind::Transform,
        ComponentKind::Animation,
        ComponentKind::Render,
        ComponentKind::Light,
        ComponentKind::Camera,
        ComponentKind::Script,
    ];

    /// The name the inspector shows.
    pub fn label(self) -> &'static str {
        match self {
            ComponentKind::Transform => "Transform",
            ComponentKind::Animation => "TRS animation",
            ComponentKind::Render => "Render",
            ComponentKind::Light => "Light",
            ComponentKind::Camera => "Camera",
            ComponentKind::Script => "Script",
        }
    }

    /// Gives `state` a default component of this kind; `render_model` is what a new render
    /// component draws.
    pub fn add_default_to(self, s: &mut EntityState, render_model: coal_engine::frame::ModelId) {
        match self {
            ComponentKind::Transform => s.transform = Some(Transform::IDENTITY),
            ComponentKind::Animation => s.animation = Some(TrsAnimation::default()),
            ComponentKind::Render => s.render = Some(Render::new(render_model)),
            ComponentKind::Light => s.light = Some(Light { intensity: 3.0, ..Light::default() }),
            ComponentKind::Camera => s.camera = Some(CameraComponent::default()),
            ComponentKind::Script => s.script = Some(Script::new("script.lua")),
        }
    }

    /// Takes this component out of `state`.
    pub fn remove_from(self, s: &mut EntityState) {
        match self {
            ComponentKind::Transform => s.transform = None,
            ComponentKind::Animation => s.animation = None,
            ComponentKind::Render => s.render = None,
            ComponentKind::Light => s.light = None,
            ComponentKind::Camera => s.camera = None,
            ComponentKind::Script => s.script = None,
        }
    }

    /// Whether `state` has this component.
    pub fn present(self, state: &EntityState) -> bool {
        match self {
            ComponentKind::Transform => state.transform.is_some(),
            ComponentKind::Animation => state.animation.is_some(),
            ComponentKind::Render => state.render.is_some(),
            ComponentKind::Light => state.light.is_some(),
            ComponentKind::Camera => state.camera.is_some(),
            ComponentKind::Script => state.script.is_some(),
        }
    }
}

/// One undo step: the touched entities' states before and after (`None`: absent).
#[derive(Clone, Debug)]
struct Edit {
    label: String,
    before: Vec<(Entity, Option<EntityState>)>,
    after: Vec<(Entity, Option<EntityState>)>,
    /// Consecutive edits with the same key merge into one step until the history is sealed
    /// (one slider drag, one gizmo drag).
    merge: Option<String>,
    id: u64,
    /// Material assets changed: (index, before, after).
    materials: Vec<(usize, MaterialAsset, MaterialAsset)>,
    /// The selection before the step and after it: undo and redo put it back.
    selection: [Selection; 2],
}

impl Edit {
    /// Whether the step changes nothing the user could see (a drag back to where it started).
    fn is_empty(&self) -> bool {
        let same = |(e, a): &(Entity, Option<EntityState>), (f, b): &(Entity, Option<EntityState>)| {
            e == f
                && match (a, b) {
                    (Some(a), Some(b)) => crate::step_name::same_to_the_eye(a, b),
                    (a, b) => a.is_none() && b.is_none(),
                }
        };
        let states = self.before.len() == self.after.len()
            && self.before.iter().zip(&self.after).all(|(a, b)| same(a, b));
        states && self.materials.iter().all(|(_, before, after)| same_material(before, after))
    }
}

/// Why an edit was refused; nothing changed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EditError {
    /// The hierarchy refused it (a cycle, a singular parent, a despawned entity).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Anything else.
    #[error("{0}")]
    Other(String),
}

/// The scene being edited, where it is saved, and its undo history.
pub struct Document {
    /// The scene.
    pub scene: Scene,
    /// Its file, once saved or opened.
    pub path: Option<PathBuf>,
    /// The selected entities.
    pub selection: Selection,
    undo: VecDeque<Edit>,
    redo: Vec<Edit>,
    sealed: bool,
    next_id: u64,
    /// Id of the undo step that was on top when last saved (0: the state as opened).
    saved: u64,
    /// While set, changes apply but are not recorded (play mode: Stop restores the scene).
    pub recording: bool,
    /// Bumped whenever a material asset changes, so the GPU copy can be refreshed.
    pub assets_version: u64,
    /// The scene file as opened or last saved: a save edits its text where the scene changed
    /// (None: a new scene, or one restored from a recovery file, is written anew).
    pub source: Option<coal_engine::scene_file::SceneSource>,
    /// The shipped or read-only file this scene was opened from as a template: never written
    /// (`path` stays None, so the first save asks where to).
    pub template: Option<PathBuf>,
}

impl Document {
    /// A document for `scene`, unsaved (`path` None) or from a file.
    pub fn new(scene: Scene, path: Option<PathBuf>) -> Document {
        Document {
            scene,
            path,
            selection: Selection::NONE,
            undo: VecDeque::new(),
            redo: Vec::new(),
            sealed: true,
            next_id: 1,
            saved: 0,
            recording: true,
            assets_version: 0,
            source: None,
            template: None,
        }
    }

    /// Whether there are changes since the last save (or since opening).
    pub fn dirty(&self) -> bool {
        self.undo.back().map_or(0, |e| e.id) != self.saved
    }

    /// Marks the current state as saved.
    pub fn mark_saved(&mut self) {
        self.saved = self.undo.back().map_or(0, |e| e.id);
        self.seal();
    }

    /// Marks the document as having unsaved changes (a restored recovery file).
    pub fn mark_unsaved(&mut self) {
        self.saved = u64::MAX;
    }

    /// Ends the current merge run: the next edit starts a new undo step.
    pub fn seal(&mut self) {
        self.sealed = true;
    }

    /// Undo steps available.
    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    /// Redo steps available.
    pub fn redo_len(&self) -> usize {
        self.redo.len()
    }

    /// The label of the step Undo would revert.
    pub fn undo_label(&self) -> Option<&str> {
        self.undo.back().map(|e| e.label.as_str())
    }

    /// The name shown for `entity` (its name, or its id).
    pub fn display_name(&self, entity: Entity) -> String {
        entity_name(&self.scene.world, entity)
    }

    /// The state of `entity`.
    pub fn state(&self, entity: Entity) -> Option<EntityState> {
        EntityState::capture(&self.scene.world, entity)
    }

    /// Runs `f` on the scene as one undo step touching `entities` (every entity whose state `f`
    /// may change, including ones it creates). Nothing is recorded when nothing changed, and a
    /// merged run that ends where it started (a drag let go at its start) takes its step back.
    /// A one-entity step is named after what changed ([`crate::step_name`]), else `label`.
    pub fn change<R>(
        &mut self,
        label: &str,
        merge: Option<String>,
        entities: &[Entity],
        f: impl FnOnce(&mut Scene) -> Result<R, EditError>,
    ) -> Result<R, EditError> {
        let before: Vec<_> = entities.iter().map(|&e| (e, self.state(e))).collect();
        let result = f(&mut self.scene)?;
        let after: Vec<_> = entities.iter().map(|&e| (e, self.state(e))).collect();
        if before == after || !self.recording {
            return Ok(result);
        }
        self.redo.clear();
        if let (false, Some(key), Some(top)) = (self.sealed, &merge, self.undo.back_mut()) {
            if top.merge.as_ref() == Some(key) && same_entities(&top.after, &after) {
                top.after = after;
                top.selection[1] = self.selection.clone();
                if top.is_empty() {
                    self.undo.pop_back();
                    return Ok(result);
                }
                // A merged step is a new state: it must not compare equal to a save point.
                top.id = self.next_id;
                self.next_id += 1;
                return Ok(result);
            }
        }
        let label = step_label(&before, &after).unwrap_or_else(|| label.to_string());
        let selection = [self.selection.clone(), self.selection.clone()];
        self.push(Edit { label, before, after, merge, id: 0, materials: Vec::new(), selection });
        Ok(result)
    }

    /// Selects `selection` as part of the step just recorded (a spawn or a duplicate selects
    /// what it made): redo selects it again.
    pub(crate) fn select_in_step(&mut self, selection: Selection) {
        if let Some(top) = self.undo.back_mut().filter(|_| !self.sealed) {
            top.selection[1] = selection.clone();
        }
        self.selection = selection;
    }

    fn push(&mut self, mut edit: Edit) {
        edit.id = self.next_id;
        self.next_id += 1;
        self.undo.push_back(edit);
        if self.undo.len() > HISTORY_LIMIT {
            self.undo.pop_front();
        }
        self.sealed = false;
    }

    /// Replaces material `index` of the scene's assets (one undo step; same-key edits merge).
    pub fn set_material(
        &mut self,
        index: usize,
        material: MaterialAsset,
        merge: Option<String>,
    ) -> Result<(), EditError> {
        let Some(old) = self.scene.assets.materials.get(index).cloned() else {
            return Err(EditError::Other(format!("material {index} does not exist")));
        };
        self.scene.assets.materials[index] = material.clone();
        self.assets_version += 1;
        if !self.recording {
            return Ok(());
        }
        self.redo.clear();
        if let (false, Some(key), Some(top)) = (self.sealed, &merge, self.undo.back_mut()) {
            if top.merge.as_ref() == Some(key) && top.materials.len() == 1 && top.materials[0].0 == index {
                top.materials[0].2 = material;
                if top.is_empty() {
                    self.undo.pop_back();
                    return Ok(());
                }
                top.id = self.next_id;
                self.next_id += 1;
                return Ok(());
            }
        }
        let label = format!("Edit material {}", old.material.name);
        self.push(Edit {
            label,
            before: Vec::new(),
            after: Vec::new(),
            merge,
            id: 0,
            materials: vec![(index, old, material)],
            selection: [self.selection.clone(), self.selection.clone()],
        });
        Ok(())
    }

    /// Replaces `entity`'s whole state (the inspector's edits).
    pub fn set_state(
        &mut self,
        entity: Entity,
        state: EntityState,
        label: &str,
        merge: Option<String>,
    ) -> Result<(), EditError> {
        self.change(label, merge, &[entity], |scene| {
            state.restore(&mut scene.world, entity);
            Ok(())
        })
    }

    /// Reverts the last step; false when there is none.
    pub fn undo(&mut self) -> bool {
        let Some(edit) = self.undo.pop_back() else { return false };
        apply(&mut self.scene.world, &edit.before);
        for (i, before, _) in &edit.materials {
            self.scene.assets.materials[*i] = before.clone();
            self.assets_version += 1;
        }
        self.selection = edit.selection[0].clone();
        self.fix_selection();
        self.redo.push(edit);
        self.sealed = true;
        true
    }

    /// Re-applies the last undone step; false when there is none.
    pub fn redo(&mut self) -> bool {
        let Some(edit) = self.redo.pop() else { return false };
        apply(&mut self.scene.world, &edit.after);
        for (i, _, after) in &edit.materials {
            self.scene.assets.materials[*i] = after.clone();
            self.assets_version += 1;
        }
        self.selection = edit.selection[1].clone();
        self.fix_selection();
        self.undo.push_back(edit);
        self.sealed = true;
        true
    }

    fn fix_selection(&mut self) {
        let world = &self.scene.world;
        self.selection.retain(|e| world.contains(*e));
    }

    /// Renames `entity` (an empty name removes it).
    pub fn rename(&mut self, entity: Entity, name: &str) -> Result<(), EditError> {
        let mut state = self.state(entity).ok_or(SceneError::NoSuchEntity(entity))?;
        state.name = (!name.is_empty()).then(|| name.to_string());
        self.set_state(entity, state, "Rename", None)
    }

    /// Makes `parent` the parent of `child` (`None`: a root), keeping its world transform. A
    /// parent that would make a cycle is refused.
    pub fn reparent(&mut self, child: Entity, parent: Option<Entity>) -> Result<(), EditError> {
        self.change("Reparent", None, &[child], |scene| Ok(scene.set_parent(child, parent, true)?))
    }

    /// Creates an empty entity (a transform and a name) under `parent` and selects it.
    pub fn create_empty(&mut self, parent: Option<Entity>) -> Result<Entity, EditError> {
        let state = EntityState {
            name: Some("Empty".into()),
            transform: Some(Transform::IDENTITY),
            parent: parent.filter(|p| self.scene.world.contains(*p)),
            ..EntityState::default()
        };
        self.spawn("Create empty", state)
    }

    /// Spawns `state` as a new entity (one undo step) and selects it.
    pub fn spawn(&mut self, label: &str, state: EntityState) -> Result<Entity, EditError> {
        let entity = self.fresh_handle();
        self.change(label, None, &[entity], |scene| {
            state.restore(&mut scene.world, entity);
            Ok(())
        })?;
        self.select_in_step(Selection::one(Some(entity)));
        Ok(entity)
    }

    /// A handle no live entity uses (spawned and despawned, so its id is free again).
    pub(crate) fn fresh_handle(&mut self) -> Entity {
        let e = self.scene.world.spawn(());
        let _ = self.scene.world.despawn(e);
        // hecs hands the freed id back with a newer generation next time, so spawn_at with
        // this handle cannot collide with an entity spawned later.
        e
    }

    /// Adds a default `kind` component to `entity`; `render_model` is the model a new render
    /// component draws.
    pub fn add_component(
        &mut self,
        entity: Entity,
        kind: ComponentKind,
        render_model: coal_engine::frame::ModelId,
    ) -> Result<(), EditError> {
        let mut s = self.state(entity).ok_or(SceneError::NoSuchEntity(entity))?;
        kind.add_default_to(&mut s, render_model);
        let label = format!("Add {} to {}", kind.label(), self.display_name(entity));
        self.set_state(entity, s, &label, None)
    }

    /// Removes `kind` from `entity`.
    pub fn remove_component(&mut self, entity: Entity, kind: ComponentKind) -> Result<(), EditError> {
        let mut s = self.state(entity).ok_or(SceneError::NoSuchEntity(entity))?;
        kind.remove_from(&mut s);
        let label = format!("Remove {} from {}", kind.label(), self.display_name(entity));
        self.set_state(entity, s, &label, None)
    }

    /// Every entity's state (for play mode's restore point).
    pub fn snapshot(&self) -> Vec<(Entity, EntityState)> {
        let entities: Vec<Entity> = self.scene.world.iter().map(|e| e.entity()).collect();
        entities.into_iter().filter_map(|e| self.state(e).map(|s| (e, s))).collect()
    }

    /// Replaces every entity with `snapshot` (the same handles).
    pub fn restore_snapshot(&mut self, snapshot: &[(Entity, EntityState)]) {
        self.scene.world.clear();
        for (e, s) in snapshot {
            s.restore(&mut self.scene.world, *e);
        }
        self.fix_selection();
    }

    /// The world-space transform of `entity` now (from the hierarchy, not last frame's).
    pub fn world_transform(&self, entity: Entity) -> Option<glam::Mat4> {
        self.scene.world_matrix(entity).ok()
    }

    /// Sets `entity`'s local transform so that its world matrix becomes `world` (a gizmo
    /// drag); steps with the same `merge` key merge until sealed.
    pub fn set_world_transform(
        &mut self,
        entity: Entity,
        world: glam::Mat4,
        merge: Option<String>,
    ) -> Result<(), EditError> {
        self.set_world_transforms(&[(entity, world)], merge)
    }
}

/// The name of a step that edits entities that exist before and after it, from what changed:
/// "Move Crate", or for several "Move 2 entities" (named after the first one changed).
fn step_label(
    before: &[(Entity, Option<EntityState>)],
    after: &[(Entity, Option<EntityState>)],
) -> Option<String> {
    let mut changed = Vec::new();
    for ((e, b), (_, a)) in before.iter().zip(after) {
        match (b, a) {
            (Some(b), Some(a)) if b != a => changed.push((*e, b, a)),
            (Some(_), Some(_)) => {}
            _ => return None,
        }
    }
    let &(e, b, a) = changed.first()?;
    let name = if before.len() == 1 { b.display_name(e) } else { format!("{} entities", before.len()) };
    crate::step_name::step_name(&name, b, a)
}

fn same_entities(a: &[(Entity, Option<EntityState>)], b: &[(Entity, Option<EntityState>)]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.0 == y.0)
}

fn apply(world: &mut World, states: &[(Entity, Option<EntityState>)]) {
    for (e, s) in states {
        match s {
            Some(s) => s.restore(world, *e),
            None => {
                let _ = world.despawn(*e);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coal_engine::frame::ModelSource;
    use glam::{Mat4, Quat, Vec3};
    use std::collections::HashSet;

    fn doc() -> (Document, Entity, Entity) {
        let mut scene = Scene::default();
        let model = scene.assets.add_primitive(ModelSource::Cube);
        let parent = scene.spawn_model(
            model,
            Transform {
                translation: Vec3::new(1.0, 2.0, 3.0),
                rotation: Quat::from_rotation_y(0.7),
                scale: Vec3::splat(2.0),
            },
        );
        let _ = scene.world.insert_one(parent, Name("Parent".into()));
        let child = scene.spawn_node(Transform::from_translation(Vec3::X), Some(parent)).unwrap();
        let _ = scene.world.insert_one(child, Name("Child".into()));
        scene.propagate_transforms();
        (Document::new(scene, None), parent, child)
    }

    fn world(doc: &Document, e: Entity) -> Mat4 {
        doc.world_transform(e).unwrap()
    }

    #[test]
    fn every_edit_undoes_and_redoes_to_the_same_states() {
        let (mut d, parent, child) = doc();
        let start = d.snapshot();
        d.rename(child, "Renamed").unwrap();
        d.add_component(child, ComponentKind::Light, coal_engine::frame::ModelId(0)).unwrap();
        d.remove_component(parent, ComponentKind::Render).unwrap();
        let created = d.create_empty(Some(parent)).unwrap();
        let copy = d.duplicate(parent).unwrap();
        d.reparent(child, None).unwrap();
        d.delete(parent).unwrap();
        assert_eq!(d.undo_len(), 7);
        let end = d.snapshot();
        assert!(!d.scene.world.contains(parent) && !d.scene.world.contains(created));
        assert!(d.scene.world.contains(copy));
        while d.undo() {}
        assert_eq!(sorted(d.snapshot()), sorted(start.clone()));
        assert!(!d.dirty(), "back at the opened state");
        while d.redo() {}
        assert_eq!(sorted(d.snapshot()), sorted(end));
        assert!(d.dirty());
    }

    fn sorted(mut s: Vec<(Entity, EntityState)>) -> Vec<(Entity, EntityState)> {
        s.sort_by_key(|(e, _)| e.to_bits());
        s
    }

    #[test]
    fn reparenting_keeps_the_world_transform_and_refuses_cycles() {
        let (mut d, parent, child) = doc();
        let before = world(&d, child);
        d.reparent(child, None).unwrap();
        assert!(world(&d, child).abs_diff_eq(before, 1e-5));
        d.reparent(child, Some(parent)).unwrap();
        assert!(world(&d, child).abs_diff_eq(before, 1e-5));
        let steps = d.undo_len();
        let err = d.reparent(parent, Some(child)).unwrap_err();
        assert!(matches!(err, EditError::Scene(SceneError::Cycle { .. })), "{err}");
        assert_eq!(d.undo_len(), steps, "a refused edit is not a step");
        assert_eq!(d.scene.parent(child), Some(parent));
        assert!(d.reparent(parent, Some(parent)).is_err());
    }

    #[test]
    fn deleting_takes_the_subtree_and_undo_brings_back_the_same_handles() {
        let (mut d, parent, child) = doc();
        d.selection.set(Some(child));
        d.delete(parent).unwrap();
        assert!(!d.scene.world.contains(child));
        assert!(d.selection.is_empty());
        d.undo();
        assert!(d.scene.world.contains(parent) && d.scene.world.contains(child));
        assert_eq!(d.scene.parent(child), Some(parent));
        assert_eq!(d.state(child).unwrap().name.as_deref(), Some("Child"));
    }

    #[test]
    fn duplicates_copy_the_subtree_with_links_inside_the_copy() {
        let (mut d, parent, child) = doc();
        let copy = d.duplicate(parent).unwrap();
        assert_ne!(copy, parent);
        let copies = d.subtree(copy);
        assert_eq!(copies.len(), 2);
        assert_ne!(copies[1], child);
        assert_eq!(d.scene.parent(copies[1]), Some(copy));
        assert_eq!(d.state(copy).unwrap().name.as_deref(), Some("Parent copy"));
        d.undo();
        assert!(!d.scene.world.contains(copy) && !d.scene.world.contains(copies[1]));
    }

    #[test]
    fn a_drag_is_one_step_until_sealed() {
        let (mut d, parent, _) = doc();
        let start = world(&d, parent);
        for i in 1..=20 {
            let m = Mat4::from_translation(Vec3::new(i as f32 * 0.1, 0.0, 0.0)) * start;
            d.set_world_transform(parent, m, Some("gizmo 1".into())).unwrap();
        }
        assert_eq!(d.undo_len(), 1);
        d.seal();
        d.set_world_transform(parent, start, Some("gizmo 1".into())).unwrap();
        assert_eq!(d.undo_len(), 2, "a new drag after the pointer let go is a new step");
        d.undo();
        d.undo();
        assert!(world(&d, parent).abs_diff_eq(start, 1e-5));
    }

    #[test]
    fn a_drag_that_ends_where_it_started_leaves_no_step() {
        let (mut d, parent, _) = doc();
        let start = world(&d, parent);
        for i in [1, 2, 3, 2, 1, 0] {
            let m = Mat4::from_translation(Vec3::new(i as f32 * 0.1, 0.0, 0.0)) * start;
            d.set_world_transform(parent, m, Some("gizmo 1".into())).unwrap();
        }
        assert_eq!(d.undo_len(), 0, "back at the start (decomposed and composed again): no step");
        assert!(!d.dirty());
        d.seal();
        let mut s = d.state(parent).unwrap();
        s.name = Some("Box".into());
        d.set_state(parent, s, "Edit component", None).unwrap();
        assert_eq!(d.undo_label(), Some("Rename Parent to Box"));
    }

    #[test]
    fn undo_and_redo_put_the_selection_back() {
        let (mut d, parent, child) = doc();
        d.selection.set(Some(child));
        let copy = d.duplicate(parent).unwrap();
        assert_eq!((d.selection.primary(), d.undo_label()), (Some(copy), Some("Duplicate Parent")));
        d.selection.set(Some(parent));
        d.undo();
        assert_eq!(d.selection.primary(), Some(child), "as it was before the duplicate");
        d.redo();
        assert_eq!(d.selection.primary(), Some(copy), "as the duplicate left it");
        d.set_world_transform(child, Mat4::IDENTITY, None).unwrap();
        assert_eq!(d.undo_label(), Some("Transform Child"));
    }

    #[test]
    fn a_gizmo_move_of_a_child_sets_the_local_transform_under_its_parent() {
        let (mut d, parent, child) = doc();
        let target = Mat4::from_translation(Vec3::new(5.0, -1.0, 2.0));
        d.set_world_transform(child, target, None).unwrap();
        assert!(world(&d, child).abs_diff_eq(target, 1e-4));
        assert_eq!(d.scene.parent(child), Some(parent));
        // A parent with zero scale has no inverse: refused, nothing changed.
        let mut s = d.state(parent).unwrap();
        s.transform.as_mut().unwrap().scale = Vec3::ZERO;
        d.set_state(parent, s, "Scale", None).unwrap();
        let steps = d.undo_len();
        assert!(d.set_world_transform(child, target, None).is_err());
        assert_eq!(d.undo_len(), steps);
        let bad = Mat4::from_translation(Vec3::new(f32::NAN, 0.0, 0.0));
        d.undo();
        assert!(d.set_world_transform(child, bad, None).is_err(), "non-finite transforms are refused");
    }

    #[test]
    fn history_keeps_the_newest_thousand_steps() {
        let (mut d, parent, _) = doc();
        for i in 0..(HISTORY_LIMIT + 100) {
            d.rename(parent, &format!("name {i}")).unwrap();
        }
        assert_eq!(d.undo_len(), HISTORY_LIMIT);
        let mut undone = 0;
        while d.undo() {
            undone += 1;
        }
        assert_eq!(undone, HISTORY_LIMIT);
        assert!(undone >= 512);
        assert_eq!(d.state(parent).unwrap().name.as_deref(), Some("name 99"));
    }

    #[test]
    fn material_edits_undo_and_count_as_changes() {
        let (mut d, _, _) = doc();
        let mut m = d.scene.assets.materials[0].clone();
        m.material.roughness = 0.9;
        let v = d.assets_version;
        d.set_material(0, m, Some("material 0".into())).unwrap();
        assert!(d.dirty());
        assert!(d.assets_version > v);
        d.undo();
        assert_eq!(d.scene.assets.materials[0].material.roughness, 0.5);
        assert!(!d.dirty());
        assert!(d.set_material(99, MaterialAsset::default(), None).is_err());
    }

    #[test]
    fn saving_marks_clean_and_a_later_edit_dirty_again() {
        let (mut d, parent, _) = doc();
        d.rename(parent, "A").unwrap();
        d.mark_saved();
        assert!(!d.dirty());
        d.rename(parent, "B").unwrap();
        assert!(d.dirty());
        d.undo();
        assert!(!d.dirty(), "undoing back to the saved state is clean");
        d.undo();
        assert!(d.dirty(), "undoing past the save is a change");
    }

    #[test]
    fn play_mode_changes_are_not_recorded_and_a_snapshot_restores_them() {
        let (mut d, parent, child) = doc();
        let snapshot = d.snapshot();
        d.recording = false;
        d.delete(parent).unwrap();
        d.rename(child, "x").ok();
        let spawned = d.create_empty(None).unwrap();
        assert_eq!(d.undo_len(), 0);
        d.restore_snapshot(&snapshot);
        d.recording = true;
        assert!(d.scene.world.contains(parent) && d.scene.world.contains(child));
        assert!(!d.scene.world.contains(spawned));
        assert_eq!(d.state(child).unwrap().name.as_deref(), Some("Child"));
    }

    #[test]
    fn deleting_and_duplicating_the_root_of_a_hundred_thousand_deep_chain_is_linear_and_undoes() {
        const DEPTH: usize = 100_000;
        // A 2 MiB stack whatever RUST_MIN_STACK says: a recursive subtree walk would overflow.
        let thread = std::thread::Builder::new().stack_size(2 << 20).spawn(|| {
            let mut scene = Scene::default();
            let mut chain: Vec<Entity> = Vec::with_capacity(DEPTH);
            for _ in 0..DEPTH {
                let e =
                    scene.spawn_node(Transform::from_translation(Vec3::X), chain.last().copied()).unwrap();
                chain.push(e);
            }
            let mut d = Document::new(scene, None);
            assert_eq!(d.subtree(chain[0]), chain, "parents before children");
            assert_eq!(d.subtree(chain[DEPTH / 2]), chain[DEPTH / 2..]);

            d.delete(chain[0]).unwrap();
            assert_eq!(d.scene.world.len(), 0);
            assert!(d.undo());
            assert_eq!(d.scene.world.len() as usize, DEPTH);
            assert!(chain.windows(2).all(|w| d.scene.parent(w[1]) == Some(w[0])));

            let copy = d.duplicate(chain[0]).unwrap();
            let copies = d.subtree(copy);
            assert_eq!(copies.len(), DEPTH);
            assert!(
                copies.windows(2).all(|w| d.scene.parent(w[1]) == Some(w[0])),
                "links stay inside the copy"
            );
            let originals: HashSet<Entity> = chain.iter().copied().collect();
            assert!(copies.iter().all(|c| !originals.contains(c)));
        });
        thread.expect("spawn a test thread").join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
    }
}
