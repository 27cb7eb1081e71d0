//! Box select: a left drag over empty viewport space selects every entity whose centre (its
//! bounds' centre, or its position when it draws nothing) falls inside the box on screen. With
//! Shift or Ctrl the boxed entities are added to the selection.

use super::EditorState;
use crate::selection::Pick;
use coal_engine::scene::Transform;
use egui::{Color32, Painter, Pos2, Rect, Stroke};
use glam::Mat4;

/// Draws the box from `start` to `at`.
pub(crate) fn draw(painter: &Painter, start: Pos2, at: Pos2) {
    let r = Rect::from_two_pos(start, at);
    painter.rect_filled(r, 0.0, Color32::from_rgba_unmultiplied(255, 170, 40, 24));
    painter.rect_stroke(r, 0.0, Stroke::new(1.0, Color32::from_rgb(255, 170, 40)), egui::StrokeKind::Inside);
}

/// Selects what the box from `start` to `end` holds, as `pick` says (Toggle adds too: a box is
/// not a toggle of each entity).
pub(crate) fn select(
    state: &mut EditorState,
    rect: Rect,
    view_proj: &Mat4,
    (start, end): (Pos2, Pos2),
    pick: Pick,
) {
    let area = Rect::from_two_pos(start, end);
    let world = &state.doc.scene.world;
    let mut inside: Vec<hecs::Entity> = world
        .query::<&Transform>()
        .iter()
        .filter_map(|(e, _)| {
            // The centre of an entity that draws nothing is its position.
            let centre = super::viewport::entity_bounds(state, e)?.center();
            let p = super::viewport::project(view_proj, rect, centre)?;
            area.contains(p).then_some(e)
        })
        .collect();
    // Oldest first, so the active one after the box is the same whatever the query order.
    inside.sort_by_key(|e| e.id());
    if pick == Pick::Replace {
        state.doc.selection.set(None);
    }
    for e in inside {
        state.doc.selection.add(e);
    }
}
