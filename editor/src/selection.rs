//! The selection: the entities picked, in the order they were picked. The last one is the active
//! entity: the inspector shows its fields, the local gizmo takes its axes, and a plain click
//! replaces the whole set with one.

use hecs::{Entity, World};
use std::collections::HashSet;

/// The selected entities, oldest pick first, each once.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Selection(Vec<Entity>);

/// How a click combines with the selection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pick {
    /// A plain click: the clicked entity alone (nothing, on empty space).
    Replace,
    /// Ctrl-click: in or out of the selection.
    Toggle,
    /// Shift-click: added (made active when already in).
    Add,
}

impl Pick {
    /// The pick this frame's left click makes: the modifiers held when the button went up (a
    /// quick Ctrl-click can press and let go of Ctrl within one frame), else those held now.
    pub fn of_click(input: &egui::InputState) -> Pick {
        let released = input.events.iter().rev().find_map(|e| match e {
            egui::Event::PointerButton {
                button: egui::PointerButton::Primary,
                pressed: false,
                modifiers,
                ..
            } => Some(*modifiers),
            _ => None,
        });
        Pick::from_modifiers(released.unwrap_or(input.modifiers))
    }

    /// The pick a click with these modifiers makes.
    pub fn from_modifiers(m: egui::Modifiers) -> Pick {
        if m.command || m.ctrl {
            Pick::Toggle
        } else if m.shift {
            Pick::Add
        } else {
            Pick::Replace
        }
    }
}

impl Selection {
    /// Nothing selected.
    pub const NONE: Selection = Selection(Vec::new());

    /// `entity` alone, or nothing.
    pub fn one(entity: Option<Entity>) -> Selection {
        Selection(entity.into_iter().collect())
    }

    /// These entities, in this order (repeats dropped).
    pub fn of(entities: impl IntoIterator<Item = Entity>) -> Selection {
        let mut s = Selection::NONE;
        for e in entities {
            s.add(e);
        }
        s
    }

    /// The active entity: the last picked.
    pub fn primary(&self) -> Option<Entity> {
        self.0.last().copied()
    }

    /// Whether `entity` is selected.
    pub fn contains(&self, entity: Entity) -> bool {
        self.0.contains(&entity)
    }

    /// How many are selected.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether nothing is selected.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The selected entities, oldest pick first.
    pub fn entities(&self) -> &[Entity] {
        &self.0
    }

    /// Selects `entity` alone (`None`: nothing).
    pub fn set(&mut self, entity: Option<Entity>) {
        *self = Selection::one(entity);
    }

    /// Adds `entity` as the active one (moved to the end when already in).
    pub fn add(&mut self, entity: Entity) {
        self.0.retain(|e| *e != entity);
        self.0.push(entity);
    }

    /// Takes `entity` out when it is in, else adds it.
    pub fn toggle(&mut self, entity: Entity) {
        if self.contains(entity) {
            self.0.retain(|e| *e != entity);
        } else {
            self.0.push(entity);
        }
    }

    /// Applies a click on `entity` (`None`: on nothing) made as `pick`.
    pub fn click(&mut self, entity: Option<Entity>, pick: Pick) {
        match (pick, entity) {
            (Pick::Replace, e) => self.set(e),
            (Pick::Toggle, Some(e)) => self.toggle(e),
            (Pick::Add, Some(e)) => self.add(e),
            // A Ctrl- or Shift-click on nothing keeps what is selected.
            (_, None) => {}
        }
    }

    /// Keeps only the entities for which `keep` holds.
    pub fn retain(&mut self, keep: impl FnMut(&Entity) -> bool) {
        self.0.retain(keep);
    }

    /// The selected entities no other selected entity is an ancestor of, in selection order: a
    /// group edit moves, copies or deletes these, and their descendants come along.
    pub fn roots(&self, world: &World) -> Vec<Entity> {
        let set: HashSet<Entity> = self.0.iter().copied().collect();
        self.0.iter().copied().filter(|&e| !has_selected_ancestor(world, e, &set)).collect()
    }
}

/// Whether an ancestor of `e` is in `set`; a loop of parent links (only a broken file makes one)
/// ends the walk.
fn has_selected_ancestor(world: &World, e: Entity, set: &HashSet<Entity>) -> bool {
    let mut seen = HashSet::from([e]);
    let mut at = e;
    while let Ok(p) = world.get::<&coal_engine::scene::Parent>(at).map(|p| p.0) {
        // Back where the walk has been (`e` itself included): a loop, not an ancestor.
        if !seen.insert(p) {
            return false;
        }
        if set.contains(&p) {
            return true;
        }
        at = p;
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use coal_engine::scene::Parent;

    #[test]
    fn clicks_replace_toggle_and_add_with_the_last_pick_active() {
        let mut world = World::new();
        let [a, b, c] = [(), (), ()].map(|_| world.spawn(()));
        let mut s = Selection::NONE;
        s.click(Some(a), Pick::Replace);
        s.click(Some(b), Pick::Toggle);
        assert_eq!((s.entities(), s.primary()), (&[a, b][..], Some(b)));
        s.click(Some(a), Pick::Add);
        assert_eq!((s.entities(), s.primary()), (&[b, a][..], Some(a)), "Shift makes a picked one active");
        s.click(Some(b), Pick::Toggle);
        assert_eq!(s.entities(), &[a]);
        s.click(None, Pick::Toggle);
        assert_eq!(s.entities(), &[a], "Ctrl-click on nothing keeps the selection");
        s.click(Some(c), Pick::Replace);
        assert_eq!(s.entities(), &[c]);
        s.click(None, Pick::Replace);
        assert!(s.is_empty());
    }

    #[test]
    fn roots_leave_out_entities_whose_ancestor_is_selected_even_through_a_loop() {
        let mut world = World::new();
        let parent = world.spawn(());
        let child = world.spawn((Parent(parent),));
        let grandchild = world.spawn((Parent(child),));
        let other = world.spawn(());
        let s = Selection::of([grandchild, other, parent]);
        assert_eq!(s.roots(&world), vec![other, parent]);
        // A loop of parent links, as a broken file could leave: neither is the other's root, and
        // the walk ends.
        let x = world.spawn(());
        let y = world.spawn((Parent(x),));
        world.insert_one(x, Parent(y)).unwrap();
        assert_eq!(Selection::of([x]).roots(&world), vec![x]);
        assert_eq!(Selection::of([x, y]).roots(&world), Vec::<Entity>::new());
    }
}
