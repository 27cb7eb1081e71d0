//! The scene panel: the hierarchy as a tree. Click selects, double-click or F2 renames, a drag
//! onto another entity reparents (keeping the world transform; a cycle is refused), a drop on
//! the empty area below makes a root. Create, duplicate (Ctrl+D) and delete (Del) act on the
//! selection; the filter shows matching entities with their ancestors.

use super::EditorState;
use crate::console::Level;
use coal_engine::scene::{Name, Parent};
use egui::{Key, Sense};
use hecs::Entity;
use std::collections::{HashMap, HashSet};

/// The tree's own state: the rename in progress and the filter.
#[derive(Default)]
pub(crate) struct TreeState {
    /// The entity being renamed and the text so far.
    pub renaming: Option<(Entity, String, bool)>,
    /// Only entities whose name contains this (case-insensitive), with their ancestors.
    pub filter: String,
}

struct Node {
    entity: Entity,
    name: String,
    children: Vec<usize>,
}

/// Draws the panel.
pub(crate) fn show(state: &mut EditorState, ui: &mut egui::Ui) {
    ui.horizontal(|ui| {
        if ui.button("Create empty").clicked() {
            let parent = state.doc.selection;
            let result = state.doc.create_empty(parent).map(|_| ());
            state.report(result, "Create");
        }
        let selected = state.doc.selection;
        if ui.add_enabled(selected.is_some(), egui::Button::new("Duplicate")).clicked() {
            if let Some(e) = selected {
                let result = state.doc.duplicate(e).map(|_| ());
                state.report(result, "Duplicate");
            }
        }
        if ui.add_enabled(selected.is_some(), egui::Button::new("Delete")).clicked() {
            if let Some(e) = selected {
                let result = state.doc.delete(e);
                state.report(result, "Delete");
            }
        }
    });
    ui.add(
        egui::TextEdit::singleline(&mut state.tree.filter).hint_text("Filter").desired_width(f32::INFINITY),
    );
    ui.separator();

    let (nodes, roots) = build(state);
    let shown = filtered(&nodes, &roots, &state.tree.filter);
    let mut drop: Option<(Entity, Option<Entity>)> = None;
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        for &r in &roots {
            row(state, ui, &nodes, r, &shown, &mut drop);
        }
        // The empty space below the tree: a drop there makes the entity a root.
        let rest = ui.available_rect_before_wrap();
        let rest = egui::Rect::from_min_size(rest.min, egui::vec2(rest.width(), rest.height().max(24.0)));
        let response = ui.allocate_rect(rest, Sense::click());
        if let Some(child) = response.dnd_release_payload::<Entity>() {
            drop = Some((*child, None));
        }
        if response.clicked() {
            state.doc.selection = None;
        }
    });
    if let Some((child, parent)) = drop {
        if Some(child) != parent {
            if let Err(e) = state.doc.reparent(child, parent) {
                state.console.push(Level::Warn, format!("Reparent refused: {e}"), Some(child));
            }
        }
    }

    // Keys act on the selection while the pointer is over the panel and nothing is typed into.
    let typing = ui.ctx().text_edit_focused();
    if !typing && ui.ui_contains_pointer() {
        if let Some(e) = state.doc.selection {
            if ui.input(|i| i.key_pressed(Key::Delete)) {
                let result = state.doc.delete(e);
                state.report(result, "Delete");
            } else if ui.input(|i| i.key_pressed(Key::F2)) {
                let name = state.doc.state(e).map(|s| s.display_name(e)).unwrap_or_default();
                state.tree.renaming = Some((e, name, true));
            }
        }
    }
}

fn build(state: &EditorState) -> (Vec<Node>, Vec<usize>) {
    let world = &state.doc.scene.world;
    let mut entities: Vec<Entity> = world.iter().map(|e| e.entity()).collect();
    entities.sort_by_key(|e| e.id());
    let index: HashMap<Entity, usize> = entities.iter().enumerate().map(|(i, e)| (*e, i)).collect();
    let mut nodes: Vec<Node> = entities
        .iter()
        .map(|&e| Node {
            entity: e,
            name: world
                .get::<&Name>(e)
                .ok()
                .map(|n| n.0.clone())
                .filter(|n| !n.is_empty())
                .unwrap_or_else(|| format!("Entity {}", e.id())),
            children: Vec::new(),
        })
        .collect();
    let mut roots = Vec::new();
    for (i, &e) in entities.iter().enumerate() {
        let parent = world.get::<&Parent>(e).ok().and_then(|p| index.get(&p.0).copied());
        match parent {
            // A parent link into a loop would hide both; set_parent refuses those, so any
            // left by a broken file just show as roots.
            Some(p) if p != i => nodes[p].children.push(i),
            _ => roots.push(i),
        }
    }
    (nodes, roots)
}

/// The nodes to show: matches and their ancestors (everything when the filter is empty).
fn filtered(nodes: &[Node], roots: &[usize], filter: &str) -> Option<HashSet<usize>> {
    if filter.is_empty() {
        return None;
    }
    let needle = filter.to_lowercase();
    let mut shown = HashSet::new();
    fn visit(nodes: &[Node], i: usize, needle: &str, shown: &mut HashSet<usize>, depth: usize) -> bool {
        if depth > nodes.len() {
            return false;
        }
        let mut any = nodes[i].name.to_lowercase().contains(needle);
        for &c in &nodes[i].children {
            any |= visit(nodes, c, needle, shown, depth + 1);
        }
        if any {
            shown.insert(i);
        }
        any
    }
    for &r in roots {
        visit(nodes, r, &needle, &mut shown, 0);
    }
    Some(shown)
}

fn row(
    state: &mut EditorState,
    ui: &mut egui::Ui,
    nodes: &[Node],
    i: usize,
    shown: &Option<HashSet<usize>>,
    drop: &mut Option<(Entity, Option<Entity>)>,
) {
    if shown.as_ref().is_some_and(|s| !s.contains(&i)) {
        return;
    }
    let node = &nodes[i];
    let e = node.entity;
    let selected = state.doc.selection == Some(e);
    let id = ui.make_persistent_id(("tree", e.to_bits()));
    let renaming = state.tree.renaming.as_ref().is_some_and(|(r, _, _)| *r == e);
    let mut header = |state: &mut EditorState, ui: &mut egui::Ui| {
        if renaming {
            let Some((_, text, first)) = state.tree.renaming.as_mut() else { return };
            let response = ui.add(egui::TextEdit::singleline(text).desired_width(140.0));
            if *first {
                response.request_focus();
                *first = false;
            }
            let cancel = ui.input(|i| i.key_pressed(Key::Escape));
            if response.lost_focus() || cancel {
                let (_, text, _) = state.tree.renaming.take().unwrap_or((e, String::new(), false));
                if !cancel {
                    let result = state.doc.rename(e, text.trim());
                    state.report(result, "Rename");
                }
            }
            return;
        }
        let response =
            ui.dnd_drag_source(id.with("drag"), e, |ui| ui.selectable_label(selected, &node.name)).response;
        let response = ui.interact(response.rect, id.with("row"), Sense::click());
        if response.clicked() {
            state.doc.selection = Some(e);
        }
        if response.double_clicked() {
            state.tree.renaming = Some((e, node.name.clone(), true));
        }
        if let Some(child) = response.dnd_release_payload::<Entity>() {
            *drop = Some((*child, Some(e)));
        }
        if response.dnd_hover_payload::<Entity>().is_some() {
            ui.painter().rect_stroke(
                response.rect,
                2.0,
                egui::Stroke::new(1.0, ui.visuals().selection.stroke.color),
                egui::StrokeKind::Outside,
            );
        }
    };
    if node.children.is_empty() {
        ui.horizontal(|ui| {
            ui.add_space(18.0);
            header(state, ui);
        });
    } else {
        egui::collapsing_header::CollapsingState::load_with_default_open(ui.ctx(), id, true)
            .show_header(ui, |ui| header(state, ui))
            .body(|ui| {
                for &c in &node.children {
                    row(state, ui, nodes, c, shown, drop);
                }
            });
    }
}
