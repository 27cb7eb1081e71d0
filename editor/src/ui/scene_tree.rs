//! The scene panel: the hierarchy as a tree. Click selects, double-click or F2 renames, a drag
//! onto another entity reparents (keeping the world transform; a cycle is refused), a drop on
//! the empty area below makes a root. Create, duplicate (Ctrl+D) and delete (Del) act on the
//! selection; the filter shows matching entities with their ancestors.
//!
//! The tree is drawn as a flat list of the visible rows, each indented by its depth, and only
//! the rows on screen are laid out: a hierarchy is user data, and a 100,000-deep chain drawn as
//! nested collapsing scopes would recurse once per level (and overflow the stack) and lay out
//! every row each frame. Building the rows and filtering them are iterative and linear too.

use super::EditorState;
use crate::console::Level;
use crate::selection::Pick;
use coal_engine::scene::Parent;
use egui::{Align, Key, Layout, Rect, Sense, UiBuilder};
use hecs::{Entity, World};
use std::collections::{HashMap, HashSet};

/// Indent levels drawn; deeper rows keep this indent and show their depth instead, so a deep
/// chain stays readable in a panel a few hundred points wide.
const MAX_INDENT_LEVELS: usize = 32;
/// Space the drop area below the rows keeps even when the rows fill the panel, so there is
/// always somewhere to drop an entity to make it a root.
const DROP_AREA_MIN_HEIGHT: f32 = 24.0;

/// The tree's own state: the rename in progress, the filter, and the collapsed entities.
#[derive(Default)]
pub(crate) struct TreeState {
    /// The entity being renamed and the text so far.
    pub renaming: Option<(Entity, String, bool)>,
    /// Only entities whose name contains this (case-insensitive), with their ancestors.
    pub filter: String,
    /// Entities whose children are hidden (every entity starts expanded).
    pub collapsed: HashSet<Entity>,
}

/// One entity of the tree.
pub(crate) struct Node {
    pub entity: Entity,
    pub name: String,
    /// Index of the parent node; `None` for a root.
    pub parent: Option<usize>,
    /// Child node indices, in entity-id order.
    pub children: Vec<usize>,
}

/// The hierarchy as nodes (in entity-id order) and the root nodes.
pub(crate) struct Tree {
    pub nodes: Vec<Node>,
    pub roots: Vec<usize>,
}

/// A row of the panel: a node and its depth in the tree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Row {
    pub node: usize,
    pub depth: usize,
}

/// Draws the panel.
pub(crate) fn show(state: &mut EditorState, ui: &mut egui::Ui) {
    ui.horizontal(|ui| {
        if ui.button("Create empty").clicked() {
            let parent = state.doc.selection.primary();
            let result = state.doc.create_empty(parent).map(|_| ());
            state.report(result, "Create");
        }
        let any = !state.doc.selection.is_empty();
        if ui.add_enabled(any, egui::Button::new("Duplicate")).clicked() {
            state.duplicate_selection();
        }
        if ui.add_enabled(any, egui::Button::new("Delete")).clicked() {
            state.delete_selection();
        }
    });
    ui.add(
        egui::TextEdit::singleline(&mut state.tree.filter).hint_text("Filter").desired_width(f32::INFINITY),
    );
    ui.separator();

    let tree = build(&state.doc.scene.world);
    let shown = filtered(&tree, &state.tree.filter);
    let rows = visible_rows(&tree, shown.as_deref(), &state.tree.collapsed);
    let mut drop: Option<(Entity, Option<Entity>)> = None;
    let row_height = ui.spacing().interact_size.y;
    let step = row_height + ui.spacing().item_spacing.y;
    // show_viewport rather than show_rows: the same virtual list, plus the drop area below the
    // rows, which must reach the bottom of the panel however few rows there are.
    egui::ScrollArea::vertical().auto_shrink([false, false]).show_viewport(ui, |ui, viewport| {
        let origin = ui.max_rect().min;
        let width = ui.max_rect().width();
        let first = ((viewport.min.y / step).floor().max(0.0) as usize).min(rows.len());
        let end = ((viewport.max.y / step).ceil().max(0.0) as usize + 1).min(rows.len());
        for k in 0..end - first {
            let top = origin.y + (first + k) as f32 * step;
            let rect = Rect::from_min_size(egui::pos2(origin.x, top), egui::vec2(width, row_height));
            let builder = UiBuilder::new().max_rect(rect).layout(Layout::left_to_right(Align::Center));
            ui.scope_builder(builder, |ui| row(state, ui, &tree, (&rows, first + k), &mut drop));
        }
        // The empty space below the tree: a drop there makes the entity a root.
        let rest_top = origin.y + rows.len() as f32 * step;
        let rest_bottom = (origin.y + viewport.max.y).max(rest_top + DROP_AREA_MIN_HEIGHT);
        let rest = Rect::from_x_y_ranges(origin.x..=origin.x + width, rest_top..=rest_bottom);
        let response = ui.allocate_rect(rest, Sense::click());
        if let Some(child) = response.dnd_release_payload::<Entity>() {
            drop = Some((*child, None));
        }
        if response.clicked() {
            state.doc.selection.set(None);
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
        if let Some(e) = state.doc.selection.primary() {
            if ui.input(|i| i.key_pressed(Key::Delete)) {
                state.delete_selection();
            } else if ui.input(|i| i.key_pressed(Key::F2)) {
                let name = state.doc.state(e).map(|s| s.display_name(e)).unwrap_or_default();
                state.tree.renaming = Some((e, name, true));
            }
        }
    }
}

/// The hierarchy of `world`: one pass to make the nodes, one to link them.
pub(crate) fn build(world: &World) -> Tree {
    let mut entities: Vec<Entity> = world.iter().map(|e| e.entity()).collect();
    entities.sort_by_key(|e| e.id());
    let index: HashMap<Entity, usize> = entities.iter().enumerate().map(|(i, e)| (*e, i)).collect();
    let mut nodes: Vec<Node> = entities
        .iter()
        .map(|&e| Node {
            entity: e,
            name: crate::document::entity_name(world, e),
            parent: None,
            children: Vec::new(),
        })
        .collect();
    let mut roots = Vec::new();
    for (i, &e) in entities.iter().enumerate() {
        let parent = world.get::<&Parent>(e).ok().and_then(|p| index.get(&p.0).copied());
        match parent {
            // A parent link into a loop would hide both; set_parent refuses those, so any
            // left by a broken file just show as roots.
            Some(p) if p != i => {
                nodes[p].children.push(i);
                nodes[i].parent = Some(p);
            }
            _ => roots.push(i),
        }
    }
    Tree { nodes, roots }
}

/// Which nodes to show: matches and their ancestors (`None`, everything, when the filter is
/// empty). Each match marks its ancestors up to the first one already marked, so every node is
/// marked once whatever the depth.
pub(crate) fn filtered(tree: &Tree, filter: &str) -> Option<Vec<bool>> {
    if filter.is_empty() {
        return None;
    }
    let needle = filter.to_lowercase();
    let mut shown = vec![false; tree.nodes.len()];
    for (i, node) in tree.nodes.iter().enumerate() {
        if !node.name.to_lowercase().contains(&needle) {
            continue;
        }
        let mut at = Some(i);
        // A loop of parent links ends here too: its nodes are marked on the first lap.
        while let Some(n) = at.filter(|&n| !shown[n]) {
            shown[n] = true;
            at = tree.nodes[n].parent;
        }
    }
    Some(shown)
}

/// The rows the panel lists, in tree order: every shown node whose ancestors are all expanded.
/// A depth-first walk with an explicit stack, so no depth overflows the call stack.
pub(crate) fn visible_rows(tree: &Tree, shown: Option<&[bool]>, collapsed: &HashSet<Entity>) -> Vec<Row> {
    let is_shown = |i: usize| shown.is_none_or(|s| s[i]);
    let mut rows = Vec::new();
    let mut stack: Vec<Row> = tree.roots.iter().rev().map(|&node| Row { node, depth: 0 }).collect();
    while let Some(r) = stack.pop() {
        if !is_shown(r.node) {
            continue;
        }
        rows.push(r);
        let node = &tree.nodes[r.node];
        if !collapsed.contains(&node.entity) {
            stack.extend(node.children.iter().rev().map(|&c| Row { node: c, depth: r.depth + 1 }));
        }
    }
    rows
}

/// One row: indent, the expand arrow of an entity with children, and the name (or the rename
/// field).
fn row(
    state: &mut EditorState,
    ui: &mut egui::Ui,
    tree: &Tree,
    (rows, at): (&[Row], usize),
    drop: &mut Option<(Entity, Option<Entity>)>,
) {
    let r = rows[at];
    let node = &tree.nodes[r.node];
    let e = node.entity;
    let selected = state.doc.selection.contains(e);
    let id = ui.make_persistent_id(("tree", e.to_bits()));
    let renaming = state.tree.renaming.as_ref().is_some_and(|(r, _, _)| *r == e);
    let indent = ui.spacing().indent;
    ui.add_space(indent * r.depth.min(MAX_INDENT_LEVELS) as f32);
    let icon = egui::vec2(indent, ui.spacing().interact_size.y);
    if node.children.is_empty() {
        ui.add_space(icon.x);
    } else {
        let open = !state.tree.collapsed.contains(&e);
        let (_, rect) = ui.allocate_space(icon);
        let response = ui.interact(rect, id.with("toggle"), Sense::click());
        egui::collapsing_header::paint_default_icon(ui, if open { 1.0 } else { 0.0 }, &response);
        if response.clicked() && !state.tree.collapsed.remove(&e) {
            state.tree.collapsed.insert(e);
        }
    }
    if r.depth > MAX_INDENT_LEVELS {
        ui.weak(format!("{}", r.depth));
    }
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
        click(state, tree, rows, at, ui.input(Pick::of_click));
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
}

/// A click on row `at`: Ctrl toggles it, Shift selects the rows from the active entity's row to
/// it (as file lists do), a plain click selects it alone.
fn click(state: &mut EditorState, tree: &Tree, rows: &[Row], at: usize, pick: Pick) {
    let e = tree.nodes[rows[at].node].entity;
    let anchor =
        state.doc.selection.primary().and_then(|p| rows.iter().position(|r| tree.nodes[r.node].entity == p));
    match (pick, anchor) {
        (Pick::Add, Some(from)) => {
            // The clicked row ends up active, so a second Shift-click extends from it.
            let range: Vec<usize> =
                if from <= at { (from..=at).collect() } else { (at..=from).rev().collect() };
            for i in range {
                state.doc.selection.add(tree.nodes[rows[i].node].entity);
            }
        }
        _ => state.doc.selection.click(Some(e), pick),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coal_engine::scene::{Name, Transform};

    /// A chain `0 <- 1 <- ... <- n-1` of entities named `node {i}`; returns them root first.
    fn chain(world: &mut World, n: usize) -> Vec<Entity> {
        let mut out: Vec<Entity> = Vec::with_capacity(n);
        for i in 0..n {
            let e = world.spawn((Transform::IDENTITY, Name(format!("node {i}"))));
            if let Some(&p) = out.last() {
                let _ = world.insert_one(e, Parent(p));
            }
            out.push(e);
        }
        out
    }

    #[test]
    fn hundred_thousand_deep_chain_builds_filters_and_lists_rows_without_stack_overflow() {
        const DEPTH: usize = 100_000;
        let mut world = World::new();
        let chain = chain(&mut world, DEPTH);
        let tree = build(&world);
        assert_eq!(tree.roots.len(), 1);
        let rows = visible_rows(&tree, None, &HashSet::new());
        assert_eq!(rows.len(), DEPTH);
        assert!(rows.iter().enumerate().all(|(i, r)| r.depth == i && tree.nodes[r.node].entity == chain[i]));

        // The deepest node matches alone: it is listed with every ancestor.
        let shown = filtered(&tree, &format!("node {}", DEPTH - 1));
        assert_eq!(visible_rows(&tree, shown.as_deref(), &HashSet::new()).len(), DEPTH);
        let shown = filtered(&tree, "no such name");
        assert!(visible_rows(&tree, shown.as_deref(), &HashSet::new()).is_empty());

        // Collapsing half way down hides everything below that row.
        let collapsed = HashSet::from([chain[DEPTH / 2]]);
        assert_eq!(visible_rows(&tree, None, &collapsed).len(), DEPTH / 2 + 1);
    }

    #[test]
    fn the_filter_lists_matches_with_their_ancestors_in_tree_order() {
        let mut world = World::new();
        let root = world.spawn((Name("Root".into()),));
        let a = world.spawn((Name("Lamp".into()), Parent(root)));
        let b = world.spawn((Name("Crate".into()), Parent(root)));
        let c = world.spawn((Name("lamp shade".into()), Parent(b)));
        let other = world.spawn((Name("Ground".into()),));
        let tree = build(&world);
        let listed = |filter: &str, collapsed: &HashSet<Entity>| -> Vec<(Entity, usize)> {
            let shown = filtered(&tree, filter);
            let rows = visible_rows(&tree, shown.as_deref(), collapsed);
            rows.iter().map(|r| (tree.nodes[r.node].entity, r.depth)).collect()
        };
        let none = HashSet::new();
        assert_eq!(listed("LAMP", &none), vec![(root, 0), (a, 1), (b, 1), (c, 2)]);
        assert_eq!(listed("", &none), vec![(root, 0), (a, 1), (b, 1), (c, 2), (other, 0)]);
        assert_eq!(listed("", &HashSet::from([root])), vec![(root, 0), (other, 0)]);
    }
}
