//! The axis widget in the viewport's top-right corner: the world axes as the camera sees them.
//! A click on an axis end looks along that axis at the orbit target (+Y: from above); a second
//! click on the same end looks from the opposite side.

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

/// Each axis end on screen: where, its direction, its colour, and its depth (larger: farther).
fn ends(view: &Mat4, rect: Rect) -> Vec<(Pos2, Vec3, Color32, f32)> {
    let c = centre(rect);
    let axes = [
        (Vec3::X, Color32::from_rgb(230, 70, 70)),
        (Vec3::Y, Color32::from_rgb(110, 200, 70)),
        (Vec3::Z, Color32::from_rgb(70, 130, 240)),
    ];
    let mut ends = Vec::new();
    for (axis, colour) in axes {
        for sign in [1.0, -1.0] {
            let d = view.transform_vector3(axis * sign);
            // View space looks down -Z with +Y up; the screen's y points down.
            ends.push((c + egui::vec2(d.x, -d.y) * LENGTH, axis * sign, colour, -d.z));
        }
    }
    ends.sort_by(|a, b| b.3.total_cmp(&a.3));
    ends
}

/// Draws the widget over the viewport.
pub(crate) fn draw(state: &EditorState, painter: &Painter, rect: Rect) {
    let view = state.camera.camera().view();
    let c = centre(rect);
    painter.circle_filled(c, LENGTH + END_RADIUS + 4.0, Color32::from_black_alpha(70));
    for (at, dir, colour, _) in ends(&view, rect) {
        let positive = dir.max_element() > 0.0;
        if positive {
            painter.line_segment([c, at], Stroke::new(2.0, colour));
            painter.circle_filled(at, END_RADIUS, colour);
            let label = if dir.x > 0.0 {
                "X"
            } else if dir.y > 0.0 {
                "Y"
            } else {
                "Z"
            };
            painter.text(at, Align2::CENTER_CENTER, label, FontId::proportional(11.0), Color32::BLACK);
        } else {
            painter.circle(at, END_RADIUS * 0.7, colour.gamma_multiply(0.35), Stroke::new(1.0, colour));
        }
    }
}

/// Where each axis end is on screen, by name ("axis.+y"), for the tests that drive the window.
pub(crate) fn positions(state: &EditorState, rect: Rect) -> Vec<(&'static str, Pos2)> {
    let names = [
        (Vec3::X, "axis.+x"),
        (Vec3::NEG_X, "axis.-x"),
        (Vec3::Y, "axis.+y"),
        (Vec3::NEG_Y, "axis.-y"),
        (Vec3::Z, "axis.+z"),
        (Vec3::NEG_Z, "axis.-z"),
    ];
    let view = state.camera.camera().view();
    let ends = ends(&view, rect);
    names.iter().filter_map(|(axis, name)| ends.iter().find(|e| e.1 == *axis).map(|e| (*name, e.0))).collect()
}

/// The axis end under `pos`, if any (the nearest the viewer first).
fn end_at(state: &EditorState, rect: Rect, pos: Pos2) -> Option<Vec3> {
    let view = state.camera.camera().view();
    ends(&view, rect).into_iter().rev().find(|(at, ..)| at.distance(pos) <= END_RADIUS + 1.0).map(|e| e.1)
}

/// Handles a click at `pos`: true when it was on the widget (and the camera now looks along the
/// axis clicked, or from its other side when it already did).
pub(crate) fn click(state: &mut EditorState, rect: Rect, pos: Pos2) -> bool {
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
