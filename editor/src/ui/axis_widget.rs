//! The axis widget in the viewport's top-right corner: the world axes as the camera sees them.
//! A click on an axis end looks along that axis at the orbit target (+Y: from above); a second
//! click on the same end looks from the opposite side. The label under it ("Persp", "Ortho")
//! switches between perspective and orthographic.

use super::EditorState;
use egui::{Align2, Color32, FontId, Painter, Pos2, Rect, Stroke};
use glam::{Mat4, Vec3};

/// Length of an axis on screen, points.
const LENGTH: f32 = 34.0;
/// Radius of an axis end's disc, points.
const END_RADIUS: f32 = 8.0;

/// The widget's centre in a viewport at `rect`.
fn centre(rect: Rect) -> Pos2 {
    rect.right_top() + egui::vec2(-(LENGTH + 16.0), LENGTH + 16.0)
}

/// The perspective/orthographic switch under the widget.
fn projection_switch(rect: Rect) -> Rect {
    let c = centre(rect) + egui::vec2(0.0, LENGTH + END_RADIUS + 16.0);
    Rect::from_center_size(c, egui::vec2(46.0, 18.0))
}

/// One axis end on screen.
struct End {
    at: Pos2,
    /// The world axis, signed.
    dir: Vec3,
    colour: Color32,
    /// Larger: farther from the viewer.
    depth: f32,
    /// The letter on a positive end ("X").
    label: &'static str,
    /// Its name in the editor's report ("axis.+x").
    name: &'static str,
}

/// The six axis ends on screen, farthest first.
fn ends(view: &Mat4, rect: Rect) -> Vec<End> {
    let c = centre(rect);
    let axes = [
        (Vec3::X, Color32::from_rgb(230, 70, 70), "X", ["axis.+x", "axis.-x"]),
        (Vec3::Y, Color32::from_rgb(110, 200, 70), "Y", ["axis.+y", "axis.-y"]),
        (Vec3::Z, Color32::from_rgb(70, 130, 240), "Z", ["axis.+z", "axis.-z"]),
    ];
    let mut ends = Vec::new();
    for (axis, colour, label, names) in axes {
        for (sign, name) in [1.0, -1.0].into_iter().zip(names) {
            let d = view.transform_vector3(axis * sign);
            // View space looks down -Z with +Y up; the screen's y points down.
            let at = c + egui::vec2(d.x, -d.y) * LENGTH;
            ends.push(End { at, dir: axis * sign, colour, depth: -d.z, label, name });
        }
    }
    ends.sort_by(|a, b| b.depth.total_cmp(&a.depth));
    ends
}

/// Draws the widget over the viewport; where each axis end is, by name ("axis.+y"), for the
/// tests that drive the window.
pub(crate) fn draw(state: &EditorState, painter: &Painter, rect: Rect) -> Vec<(&'static str, Pos2)> {
    let view = state.camera.camera().view();
    let c = centre(rect);
    painter.circle_filled(c, LENGTH + END_RADIUS + 4.0, Color32::from_black_alpha(70));
    let ends = ends(&view, rect);
    for end in &ends {
        if end.dir.max_element() > 0.0 {
            painter.line_segment([c, end.at], Stroke::new(2.0, end.colour));
            painter.circle_filled(end.at, END_RADIUS, end.colour);
            painter.text(
                end.at,
                Align2::CENTER_CENTER,
                end.label,
                FontId::proportional(11.0),
                Color32::BLACK,
            );
        } else {
            let stroke = Stroke::new(1.0, end.colour);
            painter.circle(end.at, END_RADIUS * 0.7, end.colour.gamma_multiply(0.35), stroke);
        }
    }
    let switch = projection_switch(rect);
    painter.rect_filled(switch, 4.0, Color32::from_black_alpha(110));
    let label = if state.camera.orthographic { "Ortho" } else { "Persp" };
    painter.text(
        switch.center(),
        Align2::CENTER_CENTER,
        label,
        FontId::proportional(12.0),
        Color32::from_gray(230),
    );
    let mut widgets: Vec<(&'static str, Pos2)> = ends.iter().map(|e| (e.name, e.at)).collect();
    widgets.push(("axis.projection", switch.center()));
    widgets
}

/// The axis end under `pos`, if any (the nearest the viewer first).
fn end_at(state: &EditorState, rect: Rect, pos: Pos2) -> Option<Vec3> {
    let view = state.camera.camera().view();
    ends(&view, rect).into_iter().rev().find(|e| e.at.distance(pos) <= END_RADIUS + 1.0).map(|e| e.dir)
}

/// Handles a click at `pos`: true when it was on the widget (and the camera now looks along the
/// axis clicked, or from its other side when it already did).
pub(crate) fn click(state: &mut EditorState, rect: Rect, pos: Pos2) -> bool {
    if projection_switch(rect).contains(pos) {
        state.camera.orthographic = !state.camera.orthographic;
        return true;
    }
    if centre(rect).distance(pos) > LENGTH + END_RADIUS + 4.0 {
        return false;
    }
    if let Some(axis) = end_at(state, rect, pos) {
        let orbit = &state.camera.orbit;
        let from_there = (orbit.eye() - orbit.target).normalize_or(Vec3::Z).dot(axis) > 0.999;
        look_from(&mut state.camera.orbit, if from_there { -axis } else { axis });
    }
    true
}

/// Puts the eye on the `side` of the target (a unit axis), at the same distance.
fn look_from(orbit: &mut coal_engine::OrbitController, side: Vec3) {
    // Just short of the poles: the orbit's pitch limit keeps the view's up vector defined.
    let pole = std::f32::consts::FRAC_PI_2 - 0.01;
    match side {
        s if s.y > 0.5 => orbit.pitch = pole,
        s if s.y < -0.5 => orbit.pitch = -pole,
        s => {
            orbit.pitch = 0.0;
            orbit.yaw = s.x.atan2(s.z);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coal_engine::OrbitController;

    #[test]
    fn looking_from_an_axis_puts_the_eye_on_that_side() {
        let mut o = OrbitController { target: Vec3::new(1.0, 2.0, 3.0), yaw: 0.4, pitch: 0.3, distance: 5.0 };
        for side in [Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z, Vec3::Y, Vec3::NEG_Y] {
            look_from(&mut o, side);
            let dir = (o.eye() - o.target).normalize();
            assert!(dir.dot(side) > 0.999, "{side}: {dir}");
            assert!((o.eye() - o.target).length() - 5.0 < 1e-4);
        }
    }
}
