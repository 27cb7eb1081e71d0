//! The transform gizmo on the selection: it moves, rotates and scales every selected entity (the
//! topmost of each selected hierarchy) about their median point, in world axes or the active
//! entity's, as one undo step per drag.

use super::EditorState;
use egui::{PointerButton, Pos2, Rect};
use glam::{Mat4, Quat, Vec3};
use transform_gizmo_egui::math::Transform as GizmoTransform;
use transform_gizmo_egui::{
    Gizmo, GizmoConfig, GizmoExt, GizmoMode, GizmoOrientation, GizmoResult, GizmoVisuals,
};

/// Which transform the gizmo edits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GizmoKind {
    /// Move (W).
    #[default]
    Translate,
    /// Rotate (E).
    Rotate,
    /// Scale (R).
    Scale,
}

/// The gizmo's axes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GizmoSpace {
    /// World axes.
    #[default]
    World,
    /// The entity's own axes.
    Local,
}

/// The gizmo and its options.
pub struct GizmoState {
    pub(crate) gizmo: Gizmo,
    /// Translate, rotate or scale.
    pub kind: GizmoKind,
    /// World or local axes.
    pub space: GizmoSpace,
    /// Snapping steps while Ctrl is held: metres, degrees, scale units.
    pub snap: (f32, f32, f32),
    drags: u64,
    /// The targets' world translations and the pivot when the drag began (a scale of several
    /// entities spreads them about the pivot from there).
    start: Option<(Vec<Vec3>, Vec3)>,
    /// The viewport's own drag: its button, where it started, and whether Alt was held.
    pub(crate) viewport_drag: Option<(PointerButton, Pos2, bool)>,
}

impl Default for GizmoState {
    fn default() -> Self {
        GizmoState {
            gizmo: Gizmo::default(),
            kind: GizmoKind::Translate,
            space: GizmoSpace::World,
            snap: (0.25, 15.0, 0.1),
            drags: 0,
            start: None,
            viewport_drag: None,
        }
    }
}

fn row_major(m: Mat4) -> transform_gizmo_egui::mint::RowMatrix4<f64> {
    let c = m.transpose().to_cols_array_2d();
    let r = |i: usize| c[i].map(f64::from);
    [r(0), r(1), r(2), r(3)].into()
}

/// The entities a drag moves, active one last (the local axes are the last target's), with
/// their world transforms.
fn targets(state: &EditorState) -> Vec<(hecs::Entity, coal_engine::scene::Transform)> {
    let mut roots = state.doc.selection.roots(&state.doc.scene.world);
    if let Some(i) = roots.iter().position(|e| Some(*e) == state.doc.selection.primary()) {
        let active = roots.remove(i);
        roots.push(active);
    }
    roots
        .into_iter()
        .filter(|&e| state.doc.scene.world.get::<&coal_engine::scene::Transform>(e).is_ok())
        .filter_map(|e| {
            let world = state.doc.world_transform(e)?;
            Some((e, coal_engine::scene::hierarchy::decompose(&world)?))
        })
        .collect()
}

fn to_gizmo(t: &coal_engine::scene::Transform) -> GizmoTransform {
    let v =
        |v: Vec3| -> transform_gizmo_egui::mint::Vector3<f64> { [v.x as f64, v.y as f64, v.z as f64].into() };
    GizmoTransform {
        scale: v(t.scale),
        rotation: transform_gizmo_egui::mint::Quaternion {
            v: v(Vec3::new(t.rotation.x, t.rotation.y, t.rotation.z)),
            s: t.rotation.w as f64,
        },
        translation: v(t.translation),
    }
}

fn from_gizmo(t: &GizmoTransform) -> (Vec3, Quat, Vec3) {
    let v = |v: &transform_gizmo_egui::mint::Vector3<f64>| Vec3::new(v.x as f32, v.y as f32, v.z as f32);
    let r = &t.rotation;
    let rotation = Quat::from_xyzw(r.v.x as f32, r.v.y as f32, r.v.z as f32, r.s as f32).normalize();
    (v(&t.scale), rotation, v(&t.translation))
}

fn configure(state: &mut EditorState, ui: &egui::Ui, rect: Rect, aspect: f32) {
    let camera = state.camera.camera();
    // The gizmo unprojects with OpenGL's conventions (clip y up, depth -1..1, a far plane), so
    // it gets an ordinary projection of the same view rather than the renderer's reversed-Z one.
    let projection = if camera.orthographic {
        let (h, depth) = (camera.ortho_half_height(), camera.ortho_depth());
        Mat4::orthographic_rh_gl(-h * aspect, h * aspect, -h, h, -depth, depth)
    } else {
        Mat4::perspective_rh_gl(camera.fov_y, aspect, camera.near.max(1e-3), 1e5)
    };
    let snapping = ui.input(|i| i.modifiers.command);
    let (snap_distance, snap_angle, snap_scale) = state.gizmo.snap;
    let modes = GizmoMode::all_from_kind(match state.gizmo.kind {
        GizmoKind::Translate => transform_gizmo_egui::config::GizmoModeKind::Translate,
        GizmoKind::Rotate => transform_gizmo_egui::config::GizmoModeKind::Rotate,
        GizmoKind::Scale => transform_gizmo_egui::config::GizmoModeKind::Scale,
    });
    state.gizmo.gizmo.update_config(GizmoConfig {
        view_matrix: row_major(camera.view()),
        projection_matrix: row_major(projection),
        viewport: transform_gizmo_egui::Rect::from_min_max(
            transform_gizmo_egui::math::Pos2::new(rect.min.x, rect.min.y),
            transform_gizmo_egui::math::Pos2::new(rect.max.x, rect.max.y),
        ),
        modes,
        orientation: match state.gizmo.space {
            GizmoSpace::World => GizmoOrientation::Global,
            GizmoSpace::Local => GizmoOrientation::Local,
        },
        snapping,
        snap_distance,
        snap_angle: snap_angle.to_radians(),
        snap_scale,
        visuals: GizmoVisuals { gizmo_size: 90.0, ..GizmoVisuals::default() },
        ..GizmoConfig::default()
    });
}

/// Where a scale by `total` along `axes` takes a point that was at `start` before the drag:
/// away from (or towards) `pivot` as far as the scale says, along each axis.
fn spread(start: Vec3, pivot: Vec3, total: Vec3, axes: Quat) -> Vec3 {
    pivot + axes * (total * (axes.inverse() * (start - pivot)))
}

/// The gizmo on the selection; true while it is hovered or dragged (the camera and picking
/// leave the pointer to it).
pub(crate) fn show(state: &mut EditorState, ui: &mut egui::Ui, rect: Rect, aspect: f32) -> bool {
    let targets = targets(state);
    if targets.is_empty() {
        state.gizmo.start = None;
        return false;
    }
    configure(state, ui, rect, aspect);
    // Where the handles' centre is, for tests that drive the window.
    let pivot = targets.iter().map(|(_, t)| t.translation).sum::<Vec3>() / targets.len() as f32;
    let view_proj = state.camera.camera().view_projection(aspect);
    if let Some(at) = super::viewport::project(&view_proj, rect, pivot) {
        state.frame.widgets.push(("gizmo.centre", at));
    }
    let gizmo_targets: Vec<GizmoTransform> = targets.iter().map(|(_, t)| to_gizmo(t)).collect();
    let hovered =
        ui.input(|i| i.pointer.hover_pos()).is_some_and(|p| state.gizmo.gizmo.pick_preview((p.x, p.y)));
    let result = state.gizmo.gizmo.interact(ui, &gizmo_targets);
    let Some((result, transforms)) = result else {
        // A held drag that did not move this frame is still the same drag (the same step).
        if !ui.input(|i| i.pointer.primary_down()) {
            state.gizmo.start = None;
        }
        return hovered || state.gizmo.start.is_some();
    };
    if state.gizmo.start.is_none() {
        state.gizmo.drags += 1;
        let at: Vec<Vec3> = targets.iter().map(|(_, t)| t.translation).collect();
        let pivot = at.iter().copied().sum::<Vec3>() / at.len() as f32;
        state.gizmo.start = Some((at, pivot));
    }
    let key = format!("gizmo {}", state.gizmo.drags);
    if let GizmoResult::Translation { .. } = result {
        let offsets: Vec<(hecs::Entity, Vec3)> = targets
            .iter()
            .zip(&transforms)
            .map(|((e, before), t)| (*e, from_gizmo(t).2 - before.translation))
            .filter(|(_, by)| by.is_finite())
            .collect();
        let result = state.doc.translate_world(&offsets, Some(key));
        state.report(result, "Move");
        return true;
    }
    let axes = targets.last().map_or(Quat::IDENTITY, |(_, t)| t.rotation);
    let mut moves = Vec::with_capacity(targets.len());
    for (i, ((e, _), t)) in targets.iter().zip(&transforms).enumerate() {
        let (s, r, mut p) = from_gizmo(t);
        // The gizmo scales each target in place; several spread out from the pivot as well.
        if let (GizmoResult::Scale { total }, Some((start, pivot)), true) =
            (result, &state.gizmo.start, targets.len() > 1)
        {
            let total = Vec3::new(total.x as f32, total.y as f32, total.z as f32);
            let axes = if state.gizmo.space == GizmoSpace::Local { axes } else { Quat::IDENTITY };
            p = spread(start[i], *pivot, total, axes);
        }
        let m = Mat4::from_scale_rotation_translation(s, r, p);
        if m.is_finite() {
            moves.push((*e, m));
        }
    }
    // A parented entity gets the local transform that puts it where the handle is.
    let result = state.doc.set_world_transforms(&moves, Some(key));
    state.report(result, "Transform");
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scale_of_several_spreads_them_from_the_pivot_along_the_chosen_axes() {
        let pivot = Vec3::new(1.0, 0.0, 0.0);
        // Twice as wide along world X: one metre either side becomes two; Y and Z stay.
        let world = |p| spread(p, pivot, Vec3::new(2.0, 1.0, 1.0), Quat::IDENTITY);
        assert!(world(Vec3::new(2.0, 3.0, 0.0)).abs_diff_eq(Vec3::new(3.0, 3.0, 0.0), 1e-6));
        assert!(world(Vec3::new(0.0, 0.0, 5.0)).abs_diff_eq(Vec3::new(-1.0, 0.0, 5.0), 1e-6));
        // Local axes turned a quarter about Y: their X is world -Z, so the spread is along Z.
        let turned = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        let local = spread(Vec3::new(1.0, 0.0, -1.0), pivot, Vec3::new(3.0, 1.0, 1.0), turned);
        assert!(local.abs_diff_eq(Vec3::new(1.0, 0.0, -3.0), 1e-5), "{local}");
        // The pivot itself does not move, and a unit scale moves nothing.
        assert_eq!(spread(pivot, pivot, Vec3::splat(4.0), turned), pivot);
        let p = Vec3::new(-2.0, 5.0, 7.0);
        assert!(spread(p, pivot, Vec3::ONE, turned).abs_diff_eq(p, 1e-5));
    }
}
