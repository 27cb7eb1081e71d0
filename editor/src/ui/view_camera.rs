//! The editor camera and the viewport's camera controls: orbit (right drag, or Alt + left), pan
//! (middle) and zoom (wheel) about the selection when there is one; fly with the right button
//! held and WASD/QE at a speed of its own, which the wheel changes while flying. The camera is
//! the user's, kept per scene in the editor's settings folder, never in the scene file.

use super::EditorState;
use coal_engine::math::Aabb;
use coal_engine::scene::Scene;
use coal_engine::{Camera, OrbitController};
use egui::{Color32, Key, PointerButton, Pos2, Rect};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Fly speed factor per wheel step while flying.
const FLY_SPEED_PER_STEP: f32 = 1.25;

/// The editor camera: an orbit around a target, flown at `fly_speed`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewCamera {
    /// Orbit state.
    pub orbit: OrbitController,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Near plane.
    pub near: f32,
    /// Flying speed, scene units per second (independent of the orbit's distance).
    pub fly_speed: f32,
    /// An orthographic view (the axis widget's switch); the orbit distance sets its size.
    pub orthographic: bool,
}

impl ViewCamera {
    /// The scene's own camera if it has one, else a view framing its bounds from above at an
    /// angle (an empty scene: a 10 m square about the origin, so the ground grid is in view);
    /// flying crosses the scene in about ten seconds.
    pub fn framing(scene: &Scene) -> ViewCamera {
        let frame = scene.extract(16.0 / 9.0);
        let has_camera = scene.world.query::<&coal_engine::scene::CameraComponent>().iter().next().is_some();
        let bounds = frame.bounds();
        let view_dir = Vec3::new(-0.5, -0.4, -1.0);
        let camera = if has_camera {
            frame.camera
        } else if bounds.is_empty() {
            Camera::framing(&Aabb::new(Vec3::new(-5.0, 0.0, -5.0), Vec3::new(5.0, 1.0, 5.0)), 0.8, view_dir)
        } else {
            Camera::framing(&bounds, 0.8, view_dir)
        };
        let size = if bounds.is_empty() { 10.0 } else { (bounds.max - bounds.min).length() };
        ViewCamera {
            orbit: OrbitController::from_camera(&camera),
            fov_y: camera.fov_y,
            near: camera.near,
            fly_speed: (size / 10.0).clamp(0.1, 1e4),
            orthographic: false,
        }
    }

    /// The camera frames are rendered from.
    pub fn camera(&self) -> Camera {
        Camera { orthographic: self.orthographic, ..self.orbit.camera(self.fov_y, self.near) }
    }

    /// Frames `bounds` (the F key).
    pub fn focus(&mut self, bounds: &Aabb) {
        if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
            return;
        }
        let radius = (bounds.max - bounds.min).length().max(1e-3) * 0.5;
        self.orbit.target = (bounds.min + bounds.max) * 0.5;
        self.orbit.distance = (radius / (self.fov_y * 0.5).sin()).clamp(1e-3, 1e6);
    }

    /// Moves eye and target together (fly mode): `forward`, `right`, `up` as -1..1, at
    /// `fly_speed`.
    pub fn fly(&mut self, forward: f32, right: f32, up: f32, dt: f32) {
        let camera = self.camera();
        let f = camera.forward();
        let r = f.cross(Vec3::Y).normalize_or(Vec3::X);
        let step = (f * forward + r * right + Vec3::Y * up) * self.fly_speed * dt;
        if step.is_finite() {
            self.orbit.target += step;
        }
    }

    /// Changes the fly speed by `wheel_steps` (positive: faster), a constant factor a step.
    pub fn change_fly_speed(&mut self, wheel_steps: f32) {
        let speed = self.fly_speed * FLY_SPEED_PER_STEP.powf(wheel_steps);
        if speed.is_finite() {
            self.fly_speed = speed.clamp(1e-3, 1e5);
        }
    }
}

/// The camera controls of the viewport at `rect`; `drag` is the viewport's drag (its button,
/// where it started, Alt held), `over` whether the pointer is over it. Returns whether the user
/// is flying.
pub(crate) fn controls(
    state: &mut EditorState,
    ui: &egui::Ui,
    rect: Rect,
    drag: Option<(PointerButton, Pos2, bool)>,
    over: bool,
) -> bool {
    let (delta, scroll, dt) =
        ui.input(|i| (i.pointer.delta(), i.smooth_scroll_delta.y, i.stable_dt.min(0.1)));
    let down = |b| ui.input(|i| i.pointer.button_down(b));
    let pivot = selection_pivot(state);
    let orbit = &mut state.camera.orbit;
    let right = matches!(drag, Some((PointerButton::Secondary, _, _))) && down(PointerButton::Secondary);
    let alt_left = matches!(drag, Some((PointerButton::Primary, _, true))) && down(PointerButton::Primary);
    if right || alt_left {
        match pivot {
            Some(p) => orbit.orbit_about(delta.x, delta.y, p),
            None => orbit.orbit(delta.x, delta.y),
        }
    }
    if matches!(drag, Some((PointerButton::Middle, _, _))) && down(PointerButton::Middle) {
        // The selection follows the cursor when it is in front of the camera.
        let depth = pivot.map(|p| orbit.depth_of(p)).filter(|d| *d > 1e-3).unwrap_or(orbit.distance);
        orbit.pan_at_depth(delta.x, delta.y, rect.height(), depth);
    }
    let typing = ui.ctx().text_edit_focused();
    let flying = right && !typing;
    if over && scroll != 0.0 {
        if flying {
            state.camera.change_fly_speed(scroll / 50.0);
        } else {
            match pivot {
                Some(p) => state.camera.orbit.zoom_about(scroll / 50.0, p),
                None => state.camera.orbit.zoom(scroll / 50.0),
            }
        }
    }
    if flying {
        let axis = |a: Key, b: Key| ui.input(|i| i.key_down(a) as i32 as f32 - i.key_down(b) as i32 as f32);
        let (forward, side, up) = (axis(Key::W, Key::S), axis(Key::D, Key::A), axis(Key::E, Key::Q));
        if forward != 0.0 || side != 0.0 || up != 0.0 {
            state.camera.fly(forward, side, up, dt);
            ui.ctx().request_repaint();
        }
        let text = format!("Fly {:.2} m/s (wheel: faster, slower)", state.camera.fly_speed);
        let at = rect.left_bottom() + egui::vec2(8.0, -8.0);
        let font = egui::FontId::proportional(14.0);
        ui.painter_at(rect).text(at, egui::Align2::LEFT_BOTTOM, text, font, Color32::from_rgb(230, 230, 230));
    }
    flying
}

/// What the camera turns and zooms about: the selection's bounds' centre, or its position.
fn selection_pivot(state: &EditorState) -> Option<Vec3> {
    let b = super::viewport::selection_bounds(state)?;
    let pivot = (b.min + b.max) * 0.5;
    pivot.is_finite().then_some(pivot)
}

/// The editor camera as the settings folder keeps it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct SavedCamera {
    target: [f32; 3],
    yaw: f32,
    pitch: f32,
    distance: f32,
    fly_speed: f32,
    #[serde(default)]
    orthographic: bool,
}

/// The editor camera of each scene the user opened, by the scene file's path, kept in the
/// settings folder (`editor-cameras.ron`).
#[derive(Debug, Default)]
pub struct SavedCameras {
    path: Option<PathBuf>,
    cameras: BTreeMap<String, SavedCamera>,
}

impl SavedCameras {
    /// Reads `path` (none yet, or unreadable: none saved, and a warning for the latter).
    pub fn load(path: PathBuf) -> SavedCameras {
        let cameras = match std::fs::read_to_string(&path) {
            Ok(text) => ron::from_str(&text).unwrap_or_else(|e| {
                tracing::warn!("{}: ignoring the saved editor cameras: {e}", path.display());
                BTreeMap::new()
            }),
            Err(_) => BTreeMap::new(),
        };
        SavedCameras { path: Some(path), cameras }
    }

    /// The camera kept for the scene at `key`, if any (and sane).
    pub fn get(&self, key: &str, fov_y: f32, near: f32) -> Option<ViewCamera> {
        let s = self.cameras.get(key)?;
        let orbit = OrbitController {
            target: Vec3::from(s.target),
            yaw: s.yaw,
            pitch: s.pitch,
            distance: s.distance,
        };
        let finite = orbit.target.is_finite()
            && [s.yaw, s.pitch, s.distance, s.fly_speed].iter().all(|v| v.is_finite());
        (finite && s.distance > 0.0 && s.fly_speed > 0.0).then_some(ViewCamera {
            orbit,
            fov_y,
            near,
            fly_speed: s.fly_speed,
            orthographic: s.orthographic,
        })
    }

    /// Keeps `camera` for the scene at `key`.
    pub fn put(&mut self, key: String, camera: &ViewCamera) {
        let o = &camera.orbit;
        let saved = SavedCamera {
            target: o.target.to_array(),
            yaw: o.yaw,
            pitch: o.pitch,
            distance: o.distance,
            fly_speed: camera.fly_speed,
            orthographic: camera.orthographic,
        };
        self.cameras.insert(key, saved);
    }

    /// Writes the file (a warning when it cannot).
    pub fn save(&self) {
        let Some(path) = &self.path else { return };
        let text = match ron::ser::to_string_pretty(&self.cameras, Default::default()) {
            Ok(text) => text,
            Err(e) => return tracing::warn!("cannot write the editor cameras: {e}"),
        };
        if let Err(e) = crate::files::write_atomic(path, text.as_bytes()) {
            tracing::warn!("{}: cannot save the editor cameras: {e}", path.display());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(distance: f32) -> ViewCamera {
        let orbit = OrbitController { distance, ..OrbitController::default() };
        ViewCamera { orbit, fov_y: 0.8, near: 0.1, fly_speed: 3.0, orthographic: false }
    }

    #[test]
    fn flying_goes_at_the_fly_speed_however_far_the_orbit_target_is() {
        for distance in [0.01, 1.0, 1000.0] {
            let mut c = at(distance);
            let start = c.camera().eye;
            c.fly(1.0, 0.0, 0.0, 0.5);
            assert!((c.camera().eye.distance(start) - 1.5).abs() < 1e-3 * distance.max(1.0), "at {distance}");
        }
        let mut c = at(1.0);
        c.change_fly_speed(2.0);
        assert!((c.fly_speed - 3.0 * 1.25 * 1.25).abs() < 1e-4);
        c.change_fly_speed(f32::NAN);
        assert!(c.fly_speed.is_finite());
    }

    #[test]
    fn saved_cameras_round_trip_and_a_broken_file_is_ignored() {
        let dir = std::env::temp_dir().join(format!("coal-cameras-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("editor-cameras.ron");
        let mut saved = SavedCameras::load(path.clone());
        assert!(saved.get("scene", 0.8, 0.1).is_none());
        let camera = at(7.0);
        saved.put("scene".into(), &camera);
        saved.save();
        assert_eq!(SavedCameras::load(path.clone()).get("scene", 0.8, 0.1), Some(camera));
        std::fs::write(&path, "not ron (").unwrap();
        assert!(SavedCameras::load(path.clone()).get("scene", 0.8, 0.1).is_none());
        let file = |distance: f32| {
            format!(r#"{{"scene":(target:(0,0,0),yaw:0,pitch:0,distance:{distance},fly_speed:1)}}"#)
        };
        std::fs::write(&path, file(2.0)).unwrap();
        assert!(
            SavedCameras::load(path.clone()).get("scene", 0.8, 0.1).is_some(),
            "a hand-written file reads"
        );
        std::fs::write(&path, file(-1.0)).unwrap();
        assert!(SavedCameras::load(path).get("scene", 0.8, 0.1).is_none(), "a negative distance is refused");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
