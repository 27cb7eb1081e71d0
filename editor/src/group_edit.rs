//! Edits of several entities at once, each one undo step: duplicate and delete (with
//! descendants), a gizmo drag of the whole selection, and copies inserted from states (the
//! clipboard's paste).

use crate::document::{Document, EditError, EntityState, Selection};
use coal_engine::scene::hierarchy::SceneError;
use coal_engine::scene::Parent;
use glam::{Mat4, Vec3};
use hecs::Entity;
use std::collections::{HashMap, HashSet};

impl Document {
    /// `entity` and every descendant, parents before children; empty if it doesn't exist.
    pub fn subtree(&self, entity: Entity) -> Vec<Entity> {
        self.subtrees(&[entity])
    }

    /// Each of `roots` (that exists) followed by its descendants, parents before children, each
    /// entity once.
    ///
    /// One pass over the parent links builds the children of every entity, then a breadth-first
    /// walk with an explicit queue: linear in entity count and with no recursion whatever the
    /// depth (scanning every link for each entity of a 100,000-deep chain was quadratic).
    pub fn subtrees(&self, roots: &[Entity]) -> Vec<Entity> {
        let mut children: HashMap<Entity, Vec<Entity>> = HashMap::new();
        for (child, p) in self.scene.world.query::<&Parent>().iter() {
            children.entry(p.0).or_default().push(child);
        }
        let mut out = Vec::new();
        // A loop of Parent links (only by inserting them directly) must not be walked forever.
        let mut seen: HashSet<Entity> = HashSet::new();
        for &root in roots {
            if !self.scene.world.contains(root) || !seen.insert(root) {
                continue;
            }
            let mut i = out.len();
            out.push(root);
            while i < out.len() {
                for &child in children.get(&out[i]).map_or(&[][..], Vec::as_slice) {
                    if seen.insert(child) {
                        out.push(child);
                    }
                }
                i += 1;
            }
        }
        out
    }

    /// The states of `roots` and their descendants, parents first: what a copy takes.
    pub fn states_of(&self, roots: &[Entity]) -> Vec<(Entity, EntityState)> {
        self.subtrees(roots).into_iter().filter_map(|e| self.state(e).map(|s| (e, s))).collect()
    }

    /// Copies `entity` and its descendants (same parent, names marked) and selects the copy.
    pub fn duplicate(&mut self, entity: Entity) -> Result<Entity, EditError> {
        let copies = self.duplicate_all(&[entity])?;
        copies.primary().ok_or_else(|| SceneError::NoSuchEntity(entity).into())
    }

    /// Copies each of `roots` with its descendants (under the same parents, root names marked
    /// "copy") as one step, and selects the copies of the roots.
    pub fn duplicate_all(&mut self, roots: &[Entity]) -> Result<Selection, EditError> {
        let mut states = self.states_of(roots);
        if states.is_empty() {
            return Err(EditError::Other("nothing to duplicate".into()));
        }
        for (e, s) in states.iter_mut().filter(|(e, _)| roots.contains(e)) {
            s.name = Some(format!("{} copy", s.display_name(*e)));
        }
        let label = self.group_label("Duplicate", roots);
        self.insert_copies(&label, states)
    }

    /// Spawns copies of `states` (entity, state; parents before children) as one step: a parent
    /// inside `states` becomes its copy's, one outside stays (when it still exists). Selects the
    /// copies of those whose parent is not copied with them.
    pub fn insert_copies(
        &mut self,
        label: &str,
        states: Vec<(Entity, EntityState)>,
    ) -> Result<Selection, EditError> {
        // Spawned together so the handles are distinct, then freed for `change` to fill.
        let handles: Vec<Entity> = states.iter().map(|_| self.scene.world.spawn(())).collect();
        for &h in &handles {
            let _ = self.scene.world.despawn(h);
        }
        // Entity -> its copy's handle: looked up once per entity, not searched for.
        let copy_of: HashMap<Entity, Entity> =
            states.iter().map(|(e, _)| *e).zip(handles.iter().copied()).collect();
        let mut roots = Vec::new();
        let states: Vec<EntityState> = states
            .into_iter()
            .zip(&handles)
            .map(|((_, mut s), &h)| {
                match s.parent.map(|p| copy_of.get(&p).copied().ok_or(p)) {
                    Some(Ok(copy)) => s.parent = Some(copy),
                    Some(Err(outside)) => {
                        s.parent = self.scene.world.contains(outside).then_some(outside);
                        roots.push(h);
                    }
                    None => roots.push(h),
                }
                s
            })
            .collect();
        self.change(label, None, &handles, |scene| {
            for (s, &h) in states.iter().zip(&handles) {
                s.restore(&mut scene.world, h);
            }
            Ok(())
        })?;
        let selection = Selection::of(roots);
        self.select_in_step(selection.clone());
        Ok(selection)
    }

    /// Deletes `entity` and its descendants.
    pub fn delete(&mut self, entity: Entity) -> Result<(), EditError> {
        self.delete_all(&[entity])
    }

    /// Deletes each of `roots` with its descendants, as one step.
    pub fn delete_all(&mut self, roots: &[Entity]) -> Result<(), EditError> {
        let subtree = self.subtrees(roots);
        if subtree.is_empty() {
            return Err(EditError::Other("nothing to delete".into()));
        }
        let label = self.group_label("Delete", roots);
        self.change(&label, None, &subtree, |scene| {
            for &e in &subtree {
                let _ = scene.world.despawn(e);
            }
            Ok(())
        })?;
        let mut kept = self.selection.clone();
        kept.retain(|e| self.scene.world.contains(*e));
        self.select_in_step(kept);
        Ok(())
    }

    /// Sets each entity's local transform so that its world matrix becomes the one given (a
    /// gizmo drag of the selection), as one step; same-`merge` steps merge until sealed. The
    /// entities must not be each other's ancestors (see [`Selection::roots`]).
    pub fn set_world_transforms(
        &mut self,
        moves: &[(Entity, Mat4)],
        merge: Option<String>,
    ) -> Result<(), EditError> {
        let mut locals = Vec::with_capacity(moves.len());
        for &(e, world) in moves {
            let inverse = self.parent_inverse(e)?;
            let local = coal_engine::scene::hierarchy::decompose(&(inverse * world))
                .ok_or_else(|| EditError::Other("the transform is not finite".into()))?;
            locals.push((e, local));
        }
        let entities: Vec<Entity> = moves.iter().map(|m| m.0).collect();
        let label = self.group_label("Transform", &entities);
        self.change(&label, merge, &entities, |scene| {
            for (e, local) in &locals {
                if let Ok(mut t) = scene.world.get::<&mut coal_engine::scene::Transform>(*e) {
                    *t = *local;
                }
            }
            Ok(())
        })
    }

    /// Gives `primary` the state `after` and carries the fields that changed to each of
    /// `others` (the inspector's edit of a multiple selection), as one step named after the
    /// change: "Intensity of 3 entities".
    pub fn set_state_shared(
        &mut self,
        primary: Entity,
        after: EntityState,
        others: &[Entity],
        merge: Option<String>,
    ) -> Result<(), EditError> {
        let before = self.state(primary).ok_or(SceneError::NoSuchEntity(primary))?;
        let mut states = vec![(primary, after.clone())];
        for &o in others.iter().filter(|&&o| o != primary) {
            if let Some(mut s) = self.state(o) {
                crate::shared_edit::carry_over(&before, &after, &mut s);
                states.push((o, s));
            }
        }
        let label = format!("Edit {} entities", states.len());
        let entities: Vec<Entity> = states.iter().map(|s| s.0).collect();
        self.change(&label, merge, &entities, |scene| {
            for (e, s) in &states {
                s.restore(&mut scene.world, *e);
            }
            Ok(())
        })
    }

    /// Moves each entity by its world-space offset (a gizmo's move of the selection), as one
    /// step; same-`merge` steps merge until sealed. Only the translations change, exactly: no
    /// round trip through a matrix leaves float noise in rotation or scale.
    pub fn translate_world(
        &mut self,
        moves: &[(Entity, Vec3)],
        merge: Option<String>,
    ) -> Result<(), EditError> {
        let mut offsets = Vec::with_capacity(moves.len());
        for &(e, by) in moves {
            let local = self.parent_inverse(e)?.transform_vector3(by);
            offsets.push((e, local));
        }
        let entities: Vec<Entity> = moves.iter().map(|m| m.0).collect();
        let label = self.group_label("Move", &entities);
        self.change(&label, merge, &entities, |scene| {
            for (e, by) in &offsets {
                if let Ok(mut t) = scene.world.get::<&mut coal_engine::scene::Transform>(*e) {
                    t.translation += *by;
                }
            }
            Ok(())
        })
    }

    /// The inverse of `e`'s parent's world matrix (identity for a root): what turns a world
    /// placement into `e`'s local one. A singular parent is refused.
    fn parent_inverse(&self, e: Entity) -> Result<Mat4, EditError> {
        let parent_world = match self.scene.parent(e) {
            Some(p) => self.scene.world_matrix(p)?,
            None => Mat4::IDENTITY,
        };
        let inverse = parent_world.inverse();
        if !inverse.is_finite() || parent_world.determinant() == 0.0 {
            return Err(EditError::Other(format!(
                "{}: the parent's transform is singular",
                self.display_name(e)
            )));
        }
        Ok(inverse)
    }

    /// "Delete Crate" for one entity, "Delete 3 entities" for several.
    fn group_label(&self, verb: &str, entities: &[Entity]) -> String {
        match entities {
            [e] => format!("{verb} {}", self.display_name(*e)),
            _ => format!("{verb} {} entities", entities.len()),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::document::{Document, EntityState, Selection};
    use coal_engine::scene::{Scene, Transform};
    use glam::{Mat4, Vec3};

    fn named(d: &mut Document, name: &str, x: f32, parent: Option<hecs::Entity>) -> hecs::Entity {
        let s = EntityState {
            name: Some(name.into()),
            transform: Some(Transform::from_translation(Vec3::new(x, 0.0, 0.0))),
            parent,
            ..EntityState::default()
        };
        d.spawn("Add", s).unwrap()
    }

    #[test]
    fn a_group_duplicate_is_one_step_that_copies_children_and_selects_the_copies() {
        let mut d = Document::new(Scene::default(), None);
        let a = named(&mut d, "A", 0.0, None);
        let child = named(&mut d, "Child", 1.0, Some(a));
        let b = named(&mut d, "B", 2.0, None);
        let steps = d.undo_len();
        let copies = d.duplicate_all(&[a, b]).unwrap();
        assert_eq!(d.undo_len(), steps + 1);
        assert_eq!(d.undo_label(), Some("Duplicate 2 entities"));
        assert_eq!(copies.len(), 2);
        assert_eq!(d.selection, copies);
        let names: Vec<String> = copies.entities().iter().map(|e| d.display_name(*e)).collect();
        assert_eq!(names, ["A copy", "B copy"]);
        let copied_child = d.subtree(copies.entities()[0])[1];
        assert_ne!(copied_child, child);
        assert_eq!(d.display_name(copied_child), "Child");
        assert!(d.undo());
        assert_eq!(d.scene.world.len(), 3);
    }

    #[test]
    fn a_group_move_is_one_step_and_undo_puts_both_back() {
        let mut d = Document::new(Scene::default(), None);
        let a = named(&mut d, "A", 0.0, None);
        let p = named(&mut d, "P", 10.0, None);
        let b = named(&mut d, "B", 2.0, Some(p));
        d.seal();
        let steps = d.undo_len();
        // b's parent is not moved: b gets the local transform that lands it where asked.
        let moves =
            [(a, Mat4::from_translation(Vec3::Y)), (b, Mat4::from_translation(Vec3::new(5.0, 1.0, 0.0)))];
        d.set_world_transforms(&moves, Some("drag".into())).unwrap();
        assert_eq!((d.undo_len(), d.undo_label()), (steps + 1, Some("Move 2 entities")));
        let at = |d: &Document, e| d.world_transform(e).unwrap().w_axis.truncate();
        assert!(at(&d, a).abs_diff_eq(Vec3::Y, 1e-5));
        assert!(at(&d, b).abs_diff_eq(Vec3::new(5.0, 1.0, 0.0), 1e-5), "{}", at(&d, b));
        d.undo();
        assert!(at(&d, a).abs_diff_eq(Vec3::ZERO, 1e-5));
        assert!(at(&d, b).abs_diff_eq(Vec3::new(12.0, 0.0, 0.0), 1e-5));
    }

    #[test]
    fn an_inspector_edit_of_two_lamps_sets_the_field_in_both_and_keeps_the_rest() {
        let mut d = Document::new(Scene::default(), None);
        let lamp = |range| EntityState {
            light: Some(coal_engine::scene::Light { range, ..Default::default() }),
            ..EntityState::default()
        };
        let a = d.spawn("Add", lamp(1.0)).unwrap();
        let b = d.spawn("Add", lamp(2.0)).unwrap();
        let mut after = d.state(a).unwrap();
        after.light.as_mut().unwrap().intensity = 9.0;
        d.set_state_shared(a, after, &[b], None).unwrap();
        assert_eq!(d.undo_label(), Some("Intensity of 2 entities"));
        let light = |e| d.state(e).unwrap().light.unwrap();
        assert_eq!((light(a).intensity, light(b).intensity), (9.0, 9.0));
        assert_eq!((light(a).range, light(b).range), (1.0, 2.0));
    }

    #[test]
    fn a_group_delete_is_one_step_and_undo_restores_the_selection() {
        let mut d = Document::new(Scene::default(), None);
        let a = named(&mut d, "A", 0.0, None);
        let b = named(&mut d, "B", 1.0, None);
        d.selection = Selection::of([a, b]);
        d.delete_all(&[a, b]).unwrap();
        assert_eq!((d.scene.world.len(), d.undo_label()), (0, Some("Delete 2 entities")));
        assert!(d.selection.is_empty());
        d.undo();
        assert_eq!(d.selection, Selection::of([a, b]));
    }
}
