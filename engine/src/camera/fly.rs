//! First-person flying (right button held + WASD/QE in the editor), as pure state updates.

use super::Camera;
use glam::Vec3;
use std::f32::consts::FRAC_PI_2;

/// Radians of turn per pixel of mouse motion.
const LOOK_RADIANS_PER_PIXEL: f32 = 0.003;
/// Pitch stops short of straight up/down so the view direction is never parallel to up.
const PITCH_LIMIT: f32 = FRAC_PI_2 - 0.01;

/// Which movement keys are held this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FlyInput {
    /// W.
    pub forward: bool,
    /// S.
    pub back: bool,
    /// A.
    pub left: bool,
    /// D.
    pub right: bool,
    /// E.
    pub up: bool,
    /// Q.
    pub down: bool,
    /// Shift: move faster.
    pub fast: bool,
}

/// A camera at `position` looking by `yaw` and `pitch`, moved by keys and turned by the mouse.
///
/// Yaw 0, pitch 0 look along -Z, like [`super::OrbitController`]'s default view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlyController {
    /// Eye position.
    pub position: Vec3,
    /// Rotation about +Y, radians.
    pub yaw: f32,
    /// Elevation, radians, just short of +-90 degrees.
    pub pitch: f32,
    /// Units per second.
    pub speed: f32,
}

impl FlyController {
    /// The fly camera seeing what `camera` sees.
    pub fn from_camera(camera: &Camera) -> FlyController {
        let forward = (camera.target - camera.eye).try_normalize().unwrap_or(Vec3::NEG_Z);
        let distance = (camera.target - camera.eye).length();
        FlyController {
            position: camera.eye,
            yaw: (-forward.x).atan2(-forward.z),
            pitch: forward.y.clamp(-1.0, 1.0).asin().clamp(-PITCH_LIMIT, PITCH_LIMIT),
            speed: if distance.is_finite() && distance > 0.0 { distance } else { 1.0 },
        }
    }

    /// Unit view direction.
    pub fn forward(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(-cp * sy, sp, -cp * cy)
    }

    /// Turns by a mouse motion in pixels (x right, y down).
    pub fn look(&mut self, dx_pixels: f32, dy_pixels: f32) {
        if !(dx_pixels.is_finite() && dy_pixels.is_finite()) {
            return;
        }
        self.yaw = (self.yaw - dx_pixels * LOOK_RADIANS_PER_PIXEL) % std::f32::consts::TAU;
        self.pitch = (self.pitch - dy_pixels * LOOK_RADIANS_PER_PIXEL).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// Moves for `dt` seconds with the held keys: along the view (W/S), sideways (A/D) and along
    /// world up (E/Q). Diagonals are normalised so they are not faster; Shift is 4x.
    pub fn advance(&mut self, input: FlyInput, dt: f32) {
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        let forward = self.forward();
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let axis = |plus: bool, minus: bool| plus as i32 as f32 - minus as i32 as f32;
        let step = forward * axis(input.forward, input.back)
            + right * axis(input.right, input.left)
            + Vec3::Y * axis(input.up, input.down);
        let Some(direction) = step.try_normalize() else { return };
        let speed = self.speed * if input.fast { 4.0 } else { 1.0 };
        self.position += direction * speed * dt;
    }

    /// The camera for rendering.
    pub fn camera(&self, fov_y: f32, near: f32) -> Camera {
        Camera {
            eye: self.position,
            target: self.position + self.forward(),
            up: Vec3::Y,
            fov_y,
            near,
            orthographic: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn held(f: impl FnOnce(&mut FlyInput)) -> FlyInput {
        let mut input = FlyInput::default();
        f(&mut input);
        input
    }

    #[test]
    fn from_camera_keeps_the_view_direction() {
        let camera =
            Camera { eye: Vec3::new(1.0, 2.0, 3.0), target: Vec3::new(-2.0, 0.0, -1.0), ..Camera::default() };
        let fly = FlyController::from_camera(&camera);
        let expected = (camera.target - camera.eye).normalize();
        assert!(fly.forward().abs_diff_eq(expected, 1e-5), "{} vs {expected}", fly.forward());
        assert_eq!(fly.position, camera.eye);
    }

    #[test]
    fn w_moves_along_the_view_and_s_back() {
        let mut fly = FlyController { position: Vec3::ZERO, yaw: 0.0, pitch: 0.0, speed: 2.0 };
        fly.advance(held(|i| i.forward = true), 0.5);
        assert!(fly.position.abs_diff_eq(Vec3::new(0.0, 0.0, -1.0), 1e-6));
        fly.advance(held(|i| i.back = true), 0.5);
        assert!(fly.position.abs_diff_eq(Vec3::ZERO, 1e-6));
    }

    #[test]
    fn diagonal_movement_is_not_faster() {
        let mut fly = FlyController { position: Vec3::ZERO, yaw: 0.3, pitch: 0.2, speed: 1.0 };
        fly.advance(held(|i| (i.forward, i.right, i.up) = (true, true, true)), 1.0);
        assert!((fly.position.length() - 1.0).abs() < 1e-5);
    }

    #[test]
    fn opposite_keys_cancel_and_bad_dt_does_nothing() {
        let mut fly = FlyController { position: Vec3::ONE, yaw: 0.0, pitch: 0.0, speed: 1.0 };
        fly.advance(held(|i| (i.left, i.right) = (true, true)), 1.0);
        fly.advance(held(|i| i.forward = true), f32::NAN);
        fly.advance(held(|i| i.forward = true), -1.0);
        assert_eq!(fly.position, Vec3::ONE);
    }

    #[test]
    fn looking_straight_up_stops_short_of_the_pole() {
        let mut fly = FlyController { position: Vec3::ZERO, yaw: 0.0, pitch: 0.0, speed: 1.0 };
        fly.look(0.0, -1e6);
        assert!(fly.pitch < FRAC_PI_2);
        let view = fly.camera(0.8, 0.1).view();
        assert!(view.is_finite());
        fly.look(f32::INFINITY, 0.0);
        assert!(fly.yaw.is_finite());
    }
}
