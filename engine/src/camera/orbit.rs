//! Mouse-driven orbiting around a target point, as pure state updates.

use super::Camera;
use glam::{Quat, Vec3};
use std::f32::consts::FRAC_PI_2;

/// Radians of rotation per pixel dragged.
const ORBIT_RADIANS_PER_PIXEL: f32 = 0.005;
/// Distance factor per wheel step towards the target.
const ZOOM_PER_STEP: f32 = 0.9;
/// Pitch stops this short of straight up/down so the view never degenerates.
const PITCH_LIMIT: f32 = FRAC_PI_2 - 0.01;
const MIN_DISTANCE: f32 = 1e-4;
const MAX_DISTANCE: f32 = 1e7;

/// A camera orbiting `target` at `distance`.
///
/// The eye sits at `target + distance * (cos pitch sin yaw, sin pitch,
/// cos pitch cos yaw)`: yaw 0 and pitch 0 look from +Z towards -Z, positive
/// pitch looks from above.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitController {
    /// The point orbited and looked at.
    pub target: Vec3,
    /// Rotation about +Y, radians.
    pub yaw: f32,
    /// Elevation, radians, within just short of +-90 degrees.
    pub pitch: f32,
    /// Distance from eye to target, positive.
    pub distance: f32,
}

impl Default for OrbitController {
    fn default() -> Self {
        OrbitController { target: Vec3::ZERO, yaw: 0.0, pitch: 0.0, distance: 5.0 }
    }
}

fn finite_or_zero(x: f32) -> f32 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

impl OrbitController {
    /// Unit vector from target to eye.
    fn offset_dir(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(cp * sy, sp, cp * cy)
    }

    /// Camera right and up vectors (unit, perpendicular to the view).
    fn right_up(&self) -> (Vec3, Vec3) {
        let forward = -self.offset_dir();
        // Pitch is clamped short of the poles, so forward is never parallel to Y.
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        (right, right.cross(forward))
    }

    /// Rotates by a mouse drag in pixels (x right, y down): the scene turns
    /// with the cursor, as if grabbed.
    pub fn orbit(&mut self, dx_pixels: f32, dy_pixels: f32) {
        self.yaw = (self.yaw - finite_or_zero(dx_pixels) * ORBIT_RADIANS_PER_PIXEL) % std::f32::consts::TAU;
        self.pitch = (self.pitch + finite_or_zero(dy_pixels) * ORBIT_RADIANS_PER_PIXEL)
            .clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// The rotation taking +Z to the target-to-eye direction.
    fn rotation(&self) -> Quat {
        Quat::from_rotation_y(self.yaw) * Quat::from_rotation_x(-self.pitch)
    }

    /// The eye position.
    pub fn eye(&self) -> Vec3 {
        self.target + self.offset_dir() * self.distance
    }

    /// [`Self::orbit`] about `pivot` instead of the target (the editor's selection): eye and
    /// target turn around it together, so the pivot stays where it is on screen.
    pub fn orbit_about(&mut self, dx_pixels: f32, dy_pixels: f32, pivot: Vec3) {
        let (eye, before) = (self.eye(), self.rotation());
        self.orbit(dx_pixels, dy_pixels);
        let eye = pivot + (self.rotation() * before.inverse()) * (eye - pivot);
        let target = eye - self.offset_dir() * self.distance;
        if target.is_finite() {
            self.target = target;
        }
    }

    /// [`Self::zoom`] towards `pivot` instead of the target: the view scales about it (the
    /// direction stays, the pivot keeps its place on screen).
    pub fn zoom_about(&mut self, wheel_steps: f32, pivot: Vec3) {
        let before = self.distance;
        self.zoom(wheel_steps);
        let factor = self.distance / before;
        let target = pivot + (self.target - pivot) * factor;
        if target.is_finite() {
            self.target = target;
        }
    }

    /// How far `point` lies in front of the eye, along the view (for panning at its depth).
    pub fn depth_of(&self, point: Vec3) -> f32 {
        (point - self.eye()).dot(-self.offset_dir())
    }

    /// Moves towards the target by `wheel_steps` (positive = closer), each
    /// step a constant factor, so zoom feels the same at every scale.
    pub fn zoom(&mut self, wheel_steps: f32) {
        let factor = ZOOM_PER_STEP.powf(finite_or_zero(wheel_steps));
        self.distance = (self.distance * factor).clamp(MIN_DISTANCE, MAX_DISTANCE);
        if !self.distance.is_finite() {
            self.distance = 1.0;
        }
    }

    /// Slides the target in the view plane by a drag in pixels (x right,
    /// y down) so the scene follows the cursor. A drag across the full
    /// `viewport_height` moves by `distance`, which tracks the cursor exactly
    /// at a vertical field of view of about 53 degrees.
    pub fn pan(&mut self, dx: f32, dy: f32, viewport_height: f32) {
        self.pan_at_depth(dx, dy, viewport_height, self.distance);
    }

    /// [`Self::pan`] so that what lies `depth` in front of the eye follows the cursor (the
    /// selection, rather than the target).
    pub fn pan_at_depth(&mut self, dx: f32, dy: f32, viewport_height: f32, depth: f32) {
        if !(viewport_height.is_finite() && viewport_height > 0.0 && depth.is_finite() && depth > 0.0) {
            return;
        }
        let per_pixel = depth / viewport_height;
        let (right, up) = self.right_up();
        self.target += (up * finite_or_zero(dy) - right * finite_or_zero(dx)) * per_pixel;
    }

    /// The camera for the current state.
    pub fn camera(&self, fov_y: f32, near: f32) -> Camera {
        Camera {
            eye: self.target + self.offset_dir() * self.distance,
            target: self.target,
            up: Vec3::Y,
            fov_y,
            near,
            orthographic: false,
        }
    }

    /// Moves `camera` to this orbit's eye and target through [`Camera::look_at`], leaving its
    /// other settings alone; returns false and keeps the previous view when the eye collapses
    /// onto the target (a zero `distance`, or one below the target's float spacing).
    pub fn update_camera(&self, camera: &mut Camera) -> bool {
        camera.look_at(self.target + self.offset_dir() * self.distance, self.target)
    }

    /// The controller reproducing `camera`'s eye and target (pitch clamped).
    pub fn from_camera(camera: &Camera) -> OrbitController {
        let offset = camera.eye - camera.target;
        let distance = offset.length();
        let (distance, dir) = if distance.is_finite() && distance > MIN_DISTANCE {
            (distance, offset / distance)
        } else {
            (1.0, Vec3::Z)
        };
        OrbitController {
            target: camera.target,
            yaw: dir.x.atan2(dir.z),
            pitch: dir.y.clamp(-1.0, 1.0).asin().clamp(-PITCH_LIMIT, PITCH_LIMIT),
            distance: distance.min(MAX_DISTANCE),
        }
    }
}
