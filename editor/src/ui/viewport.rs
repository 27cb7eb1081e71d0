//! The viewport panel: the render graph's image, picking, the selection's bounds, the transform
//! gizmo, and OBJ files dropped from the assets panel (the camera controls: `view_camera.rs`; the
//! gizmo: `gizmo.rs`).

use super::gizmo::GizmoKind;
use super::EditorState;
use crate::console::Level;
use crate::document::EntityState;
use crate::selection::Pick;
use coal_engine::math::Aabb;
use coal_engine::picking::{pick, Ray};
use coal_engine::scene::{Render, Transform, WorldBounds};
use egui::{Color32, Key, PointerButton, Pos2, Rect, Sense, Stroke};
use glam::{Mat4, Vec3};
use std::path::PathBuf;

/// Draws the viewport and handles its input.
pub(crate) fn show(state: &mut EditorState, ui: &mut egui::Ui) {
    let rect = ui.available_rect_before_wrap();
    let ppp = ui.ctx().pixels_per_point();
    state.viewport_size =
        [((rect.width() * ppp).round() as u32).max(1), ((rect.height() * ppp).round() as u32).max(1)];
    state.viewport_rect = rect;
    let response = ui.allocate_rect(rect, Sense::click_and_drag());
    if response.clicked() || response.drag_started() {
        // Keys (W/E/R, F, fly) go to the viewport, not to a text field focused before.
        response.request_focus();
    }
    let painter = ui.painter_at(rect);
    match state.viewport_texture {
        Some(texture) => {
            painter.image(texture, rect, Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)), Color32::WHITE);
        }
        None => {
            painter.rect_filled(rect, 0.0, Color32::from_rgb(24, 26, 30));
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no device: the viewport image appears in the window",
                egui::FontId::proportional(14.0),
                Color32::GRAY,
            );
        }
    }
    let aspect = rect.width() / rect.height().max(1.0);
    let camera = state.camera.camera();
    let view_proj = camera.view_projection(aspect);

    for &selected in state.doc.selection.entities() {
        draw_selection(state, &painter, rect, &view_proj, selected);
    }
    super::icons::draw(state, &painter, rect, &view_proj);
    let axes = super::axis_widget::draw(state, &painter, rect);
    state.frame.widgets.extend(axes);
    let gizmo_active = super::gizmo::show(state, ui, rect, aspect);

    // The pointer is read from the raw input: the gizmo lays a widget under the cursor each
    // frame, which would take the viewport's clicks and drags from its response.
    let over = ui.rect_contains_pointer(rect);
    let (alt, pos) = ui.input(|i| (i.modifiers.alt, i.pointer.interact_pos()));
    let pressed = |b| ui.input(|i| i.pointer.button_pressed(b));
    let down = |b| ui.input(|i| i.pointer.button_down(b));
    // A drag belongs to the viewport when its button went down over it (and, for the primary
    // button, not on the gizmo).
    for b in [PointerButton::Primary, PointerButton::Secondary, PointerButton::Middle] {
        if pressed(b) && over && !(b == PointerButton::Primary && gizmo_active && !alt) {
            state.gizmo.viewport_drag = Some((b, pos.unwrap_or_default(), alt));
        }
    }
    let drag = state.gizmo.viewport_drag;
    let moved = drag.zip(pos).is_some_and(|((_, start, _), p)| start.distance(p) > 4.0);
    let flying = super::view_camera::controls(state, ui, rect, drag, over);
    let typing = ui.ctx().text_edit_focused();
    // W/E/R pick the gizmo, unless they fly the camera.
    if over && !typing && !flying {
        ui.input(|i| {
            if i.key_pressed(Key::W) {
                state.gizmo.kind = GizmoKind::Translate;
            }
            if i.key_pressed(Key::E) {
                state.gizmo.kind = GizmoKind::Rotate;
            }
            if i.key_pressed(Key::R) {
                state.gizmo.kind = GizmoKind::Scale;
            }
        });
    }
    if !typing && over && ui.input(|i| i.key_pressed(Key::F)) {
        focus_selection(state);
    }

    select(
        state,
        ui,
        (rect, &painter, &view_proj),
        drag.filter(|(b, _, alt)| *b == PointerButton::Primary && !alt),
        moved,
    );
    if drag.is_some_and(|(b, _, _)| !down(b)) {
        state.gizmo.viewport_drag = None;
    }

    spawn_drops(state, ui, rect, &response);
}

/// A model dragged from the assets panel spawns where the cursor ray meets the scene; so do
/// files dropped onto the window from outside.
fn spawn_drops(state: &mut EditorState, ui: &egui::Ui, rect: Rect, response: &egui::Response) {
    if let Some(path) = response.dnd_release_payload::<PathBuf>() {
        if let Some(pos) = ui.input(|i| i.pointer.interact_pos()) {
            spawn_dropped(state, pos, &path);
        }
    }
    let dropped: Vec<PathBuf> =
        ui.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
    if !dropped.is_empty() {
        // Over the viewport where the pointer is, else its centre (winit gives drops no position).
        let pos = ui.input(|i| i.pointer.hover_pos()).filter(|p| rect.contains(*p)).unwrap_or(rect.center());
        for path in dropped {
            spawn_dropped(state, pos, &path);
        }
    }
}

/// Picking: a click (a press and release without moving) selects what is under the cursor
/// (Ctrl toggles it, Shift adds it); a plain click on nothing deselects. A left drag from empty
/// space draws a box that selects what it holds. `drag`: the viewport's left drag without Alt.
fn select(
    state: &mut EditorState,
    ui: &egui::Ui,
    (rect, painter, view_proj): (Rect, &egui::Painter, &Mat4),
    drag: Option<(PointerButton, Pos2, bool)>,
    moved: bool,
) {
    let Some((_, start, _)) = drag else { return };
    let released = ui.input(|i| i.pointer.button_released(PointerButton::Primary));
    let pick = ui.input(Pick::of_click);
    match (moved, released, ui.input(|i| i.pointer.interact_pos())) {
        (true, true, Some(at)) => super::box_select::select(state, rect, view_proj, (start, at), pick),
        (true, false, Some(at)) => super::box_select::draw(painter, start, at),
        // The axis widget is over everything; a light's or camera's icon is in front of
        // whatever mesh is behind it.
        (false, true, _) if !super::axis_widget::click(state, rect, start) => {
            let hit = match super::icons::pick(state, rect, view_proj, start) {
                Some(e) => Some(e),
                None => pick_at(state, rect, start).and_then(|(e, _)| e),
            };
            state.doc.selection.click(hit, pick);
        }
        _ => {}
    }
}

/// The entity and point the ray through `pos` (screen points) hits first.
pub(crate) fn pick_at(
    state: &mut EditorState,
    rect: Rect,
    pos: Pos2,
) -> Option<(Option<hecs::Entity>, Vec3)> {
    let ray = screen_ray(state, rect, pos)?;
    // Extracted now (a click is rare), so the pick sees the scene as it is this frame.
    let frame = state.frame_scene(rect.width() / rect.height().max(1.0));
    let hit = pick(&frame, &state.doc.scene.assets, &mut state.bvh, &ray)?;
    Some((hit.entity, hit.point))
}

pub(crate) fn screen_ray(state: &EditorState, rect: Rect, pos: Pos2) -> Option<Ray> {
    let camera = state.camera.camera();
    let aspect = rect.width() / rect.height().max(1.0);
    Ray::from_screen(
        pos.x - rect.min.x,
        pos.y - rect.min.y,
        rect.width(),
        rect.height(),
        &camera.view(),
        &camera.projection(aspect),
    )
}

fn focus_selection(state: &mut EditorState) {
    if let Some(b) = selection_bounds(state) {
        state.camera.focus(&b);
    }
}

/// The selection's world bounds (see [`entity_bounds`]); `None` when nothing selected has a
/// place.
pub(crate) fn selection_bounds(state: &EditorState) -> Option<Aabb> {
    state.doc.selection.entities().iter().filter_map(|&e| entity_bounds(state, e)).reduce(|a, b| a.union(&b))
}

/// `e`'s world bounds, or a unit box around its position when it draws nothing.
pub(crate) fn entity_bounds(state: &EditorState, e: hecs::Entity) -> Option<Aabb> {
    let bounds = state.doc.scene.world.get::<&WorldBounds>(e).map(|b| b.0).ok().filter(|b| !b.is_empty());
    bounds.or_else(|| {
        let p = state.doc.world_transform(e)?.w_axis.truncate();
        Some(Aabb { min: p - Vec3::splat(0.5), max: p + Vec3::splat(0.5) })
    })
}

/// Screen position (points) of a world point, or None behind the camera.
pub(crate) fn project(view_proj: &Mat4, rect: Rect, p: Vec3) -> Option<Pos2> {
    let clip = *view_proj * p.extend(1.0);
    if clip.w <= 1e-6 || !clip.is_finite() {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    // Clip y points down like the screen's (see Camera::projection).
    Some(Pos2::new(
        rect.min.x + (ndc.x * 0.5 + 0.5) * rect.width(),
        rect.min.y + (ndc.y * 0.5 + 0.5) * rect.height(),
    ))
}

fn draw_selection(
    state: &EditorState,
    painter: &egui::Painter,
    rect: Rect,
    view_proj: &Mat4,
    e: hecs::Entity,
) {
    let stroke = Stroke::new(1.5, Color32::from_rgb(255, 170, 40));
    let bounds = state.doc.scene.world.get::<&WorldBounds>(e).map(|b| b.0).ok().filter(|b| !b.is_empty());
    if let Some(b) = bounds {
        let c = b.corners();
        for (i, j) in
            [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)]
        {
            if let (Some(a), Some(b)) = (project(view_proj, rect, c[i]), project(view_proj, rect, c[j])) {
                painter.line_segment([a, b], stroke);
            }
        }
    } else if let Some(p) =
        state.doc.world_transform(e).and_then(|m| project(view_proj, rect, m.w_axis.truncate()))
    {
        painter.circle_stroke(p, 8.0, stroke);
    }
}

fn spawn_dropped(state: &mut EditorState, pos: Pos2, path: &std::path::Path) {
    if coal_engine::gltf::is_gltf_path(path) {
        return state.add_gltf(path, Some(pos));
    }
    let is_obj = path.extension().is_some_and(|x| x.eq_ignore_ascii_case("obj"));
    if !is_obj {
        let message = format!("{}: only OBJ and glTF (.gltf, .glb) files can be dropped", path.display());
        state.console.push(Level::Warn, message, None);
        return;
    }
    match loaded_obj(state, path) {
        Some(model) => spawn_obj(state, pos, path, model),
        None => state.start_import(path, Some(pos)),
    }
}

/// An entity drawing OBJ `model` (of `path`), one undo step, resting on what is under `pos` in
/// the viewport or in front of the camera.
pub(crate) fn spawn_obj(
    state: &mut EditorState,
    pos: Pos2,
    path: &std::path::Path,
    model: coal_engine::frame::ModelId,
) {
    let bounds = state.doc.scene.assets.models.get(model.0 as usize).map_or(Aabb::EMPTY, |m| m.aabb);
    let rect = state.viewport_rect;
    let point =
        super::placement::drop_translation(state, rect, pos, &bounds).unwrap_or(state.camera.orbit.target);
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    let label = format!("Add {}", name.as_deref().unwrap_or("model"));
    let entity_state = EntityState {
        name,
        transform: Some(Transform::from_translation(point)),
        render: Some(Render::new(model)),
        ..EntityState::default()
    };
    let result = state.doc.spawn(&label, entity_state).map(|_| ());
    state.report(result, "Spawn");
    state.console.push(Level::Info, format!("Spawned {} at {:.2?}", path.display(), point), None);
}

/// The OBJ model the scene already has from `path`'s file.
fn loaded_obj(state: &EditorState, path: &std::path::Path) -> Option<coal_engine::frame::ModelId> {
    let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    let models = &state.doc.scene.assets.models;
    let found = models.iter().position(|m| match &m.source {
        coal_engine::frame::ModelSource::File(p) => p.canonicalize().ok().as_ref() == Some(&canonical),
        _ => false,
    });
    found.map(|i| coal_engine::frame::ModelId(i as u32))
}
