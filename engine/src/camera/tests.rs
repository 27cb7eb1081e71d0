use super::*;
use glam::{Vec3Swizzles, Vec4, Vec4Swizzles};

fn clip(m: Mat4, p: Vec3) -> Vec4 {
    m * p.extend(1.0)
}

fn ndc(m: Mat4, p: Vec3) -> Vec3 {
    let c = clip(m, p);
    c.xyz() / c.w
}

#[test]
fn projection_maps_near_plane_to_depth_one_and_far_towards_zero() {
    let cam = Camera { near: 0.1, ..Camera::default() };
    let p = cam.projection(16.0 / 9.0);
    assert!((ndc(p, Vec3::new(0.0, 0.0, -0.1)).z - 1.0).abs() < 1e-6);
    let mut previous = 1.0;
    for d in [1.0, 10.0, 1e3, 1e6] {
        let z = ndc(p, Vec3::new(0.0, 0.0, -d)).z;
        assert!(z > 0.0 && z < previous, "depth {z} at distance {d}");
        previous = z;
    }
    assert!(previous < 1e-6);
}

#[test]
fn projection_flips_y_so_clip_y_points_down() {
    let p = Camera::default().projection(1.0);
    assert!(ndc(p, Vec3::new(0.0, 1.0, -5.0)).y < 0.0);
    assert!(ndc(p, Vec3::new(1.0, 0.0, -5.0)).x > 0.0);
}

#[test]
fn projection_is_finite_for_any_aspect() {
    let cam = Camera::default();
    for aspect in [1e-4, 0.5, 1.0, 2.0, 1e4, 0.0, -1.0, f32::NAN, f32::INFINITY] {
        assert!(cam.projection(aspect).is_finite(), "aspect {aspect}");
    }
    let bad = Camera { fov_y: f32::NAN, near: -1.0, ..Camera::default() };
    assert!(bad.projection(1.0).is_finite());
}

#[test]
fn front_facing_ccw_triangle_stays_counter_clockwise_in_framebuffer() {
    // Seen from the default camera (on +Z), this triangle is CCW.
    let tri = [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
    let (w, h) = (800.0, 600.0);
    let vp = Camera::default().view_projection(w / h);
    // Framebuffer coordinates: y grows downwards from clip y = -1.
    let fb: Vec<(f32, f32)> = tri
        .iter()
        .map(|&p| {
            let n = ndc(vp, p);
            ((n.x + 1.0) * 0.5 * w, (n.y + 1.0) * 0.5 * h)
        })
        .collect();
    // The rasterizer's signed area: positive means counter-clockwise.
    let area: f32 = -0.5
        * (0..3)
            .map(|i| {
                let (a, b) = (fb[i], fb[(i + 1) % 3]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum::<f32>();
    assert!(area > 0.0, "area {area}");
}

#[test]
fn view_with_up_parallel_to_view_direction_is_finite() {
    let down =
        Camera { eye: Vec3::new(0.0, 10.0, 0.0), target: Vec3::ZERO, up: Vec3::Y, ..Camera::default() };
    let v = down.view();
    assert!(v.is_finite());
    assert!(v.transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::new(0.0, 0.0, -10.0), 1e-5));
    let degenerate = Camera { eye: Vec3::ONE, target: Vec3::ONE, up: Vec3::ZERO, ..Camera::default() };
    assert!(degenerate.view().is_finite());
}

#[test]
fn framing_fits_the_whole_box_in_view() {
    let aabb = Aabb::new(Vec3::new(-3.0, 1.0, 2.0), Vec3::new(5.0, 2.0, 4.0));
    for dir in [Vec3::NEG_Z, Vec3::new(1.0, -1.0, -1.0), Vec3::NEG_Y] {
        let cam = Camera::framing(&aabb, 45f32.to_radians(), dir);
        let vp = cam.view_projection(1.0);
        assert!(vp.is_finite());
        for i in 0..8 {
            let pick = |bit: usize, axis: usize| {
                if i & bit != 0 {
                    aabb.max[axis]
                } else {
                    aabb.min[axis]
                }
            };
            let n = ndc(vp, Vec3::new(pick(1, 0), pick(2, 1), pick(4, 2)));
            assert!(
                n.x.abs() < 1.0 && n.y.abs() < 1.0 && n.z > 0.0 && n.z < 1.0,
                "corner {i} at {n} for {dir}"
            );
        }
    }
}

#[test]
fn framing_an_empty_box_is_finite() {
    let cam = Camera::framing(&Aabb::EMPTY, f32::NAN, Vec3::ZERO);
    assert!(cam.view_projection(1.0).is_finite());
}

#[test]
fn orbit_drag_right_turns_yaw_and_pitch_stops_short_of_the_pole() {
    let mut o = OrbitController::default();
    o.orbit(100.0, 0.0);
    assert!(o.yaw < 0.0);
    o.orbit(0.0, 1e6);
    assert!(o.pitch < FRAC_PI_2 && o.pitch > 1.5);
    let cam = o.camera(1.0, 0.1);
    assert!(cam.eye.y > cam.target.y);
    assert!(cam.view_projection(1.0).is_finite());
    o.orbit(0.0, -1e7);
    assert!(o.pitch > -FRAC_PI_2 && o.pitch < -1.5);
    o.orbit(f32::NAN, f32::INFINITY);
    assert!(o.yaw.is_finite() && o.pitch.is_finite());
}

use std::f32::consts::FRAC_PI_2;

#[test]
fn zoom_is_multiplicative_and_distance_stays_positive() {
    let mut o = OrbitController::default();
    o.zoom(1.0);
    assert!((o.distance - 4.5).abs() < 1e-5);
    o.zoom(-1.0);
    assert!((o.distance - 5.0).abs() < 1e-5);
    o.zoom(1e6);
    assert!(o.distance > 0.0);
    o.zoom(-1e6);
    assert!(o.distance.is_finite());
}

#[test]
fn pan_moves_target_in_view_plane_scaled_by_distance() {
    let mut o = OrbitController::default();
    o.pan(100.0, 0.0, 500.0);
    // Looking down -Z, right is +X; the scene follows the cursor, so the
    // target moves left by distance * 100 / 500.
    assert!(o.target.abs_diff_eq(Vec3::new(-1.0, 0.0, 0.0), 1e-5), "{}", o.target);
    let mut far = OrbitController { distance: 10.0, ..OrbitController::default() };
    far.pan(0.0, 50.0, 500.0);
    assert!(far.target.abs_diff_eq(Vec3::new(0.0, 1.0, 0.0), 1e-5), "{}", far.target);
    far.pan(1.0, 1.0, 0.0);
    assert!(far.target.is_finite());
}

#[test]
fn from_camera_round_trips_the_orbit_state() {
    let o = OrbitController { target: Vec3::new(1.0, 2.0, 3.0), yaw: 0.7, pitch: -0.4, distance: 8.0 };
    let back = OrbitController::from_camera(&o.camera(1.0, 0.1));
    assert!(back.target.abs_diff_eq(o.target, 1e-5));
    assert!((back.yaw - o.yaw).abs() < 1e-5);
    assert!((back.pitch - o.pitch).abs() < 1e-5);
    assert!((back.distance - o.distance).abs() < 1e-4);
}

#[test]
fn look_at_with_eye_equal_to_target_is_rejected_and_keeps_the_previous_view() {
    let mut cam = Camera::default();
    let before = cam;
    assert!(!cam.look_at(Vec3::ONE, Vec3::ONE));
    assert!(!cam.look_at(Vec3::NAN, Vec3::ZERO));
    assert!(!cam.look_at(Vec3::ZERO, Vec3::splat(f32::INFINITY)));
    assert_eq!(cam, before);
    assert!(cam.look_at(Vec3::new(0.0, 3.0, 4.0), Vec3::ZERO));
    assert_eq!(cam.eye, Vec3::new(0.0, 3.0, 4.0));
    assert!(cam.view().is_finite());
}

#[test]
fn orbit_collapsed_onto_its_target_keeps_the_previous_view() {
    let mut cam = Camera::default();
    let before = cam;
    let zero = OrbitController { distance: 0.0, ..OrbitController::default() };
    assert!(!zero.update_camera(&mut cam));
    // The minimum zoom distance is below the float spacing at this target, so eye == target.
    let mut far_away = OrbitController { target: Vec3::splat(1e6), ..OrbitController::default() };
    far_away.zoom(1e6);
    assert!(!far_away.update_camera(&mut cam));
    assert_eq!(cam, before);
    let ordinary = OrbitController { yaw: 0.5, ..OrbitController::default() };
    assert!(ordinary.update_camera(&mut cam));
    assert!((cam.eye - cam.target).length() > 4.9);
}

/// Where `p` lands in normalised device coordinates seen by `o` at aspect 1.
fn on_screen(o: &OrbitController, p: Vec3) -> Vec3 {
    ndc(o.camera(0.8, 0.1).view_projection(1.0), p)
}

#[test]
fn orbiting_and_zooming_about_a_pivot_keep_it_in_place_on_screen() {
    let mut o = OrbitController { target: Vec3::new(1.0, 0.0, 0.0), yaw: 0.3, pitch: 0.2, distance: 8.0 };
    let pivot = Vec3::new(-1.0, 0.5, 0.5);
    let before = on_screen(&o, pivot);
    let distance_before = (o.eye() - pivot).length();
    o.orbit_about(120.0, -40.0, pivot);
    assert!((o.yaw - 0.3).abs() > 0.1, "it turned");
    assert!((on_screen(&o, pivot).truncate() - before.truncate()).length() < 1e-3, "the pivot stays put");
    assert!(((o.eye() - pivot).length() - distance_before).abs() < 1e-3, "at the same distance");
    let before = on_screen(&o, pivot);
    let depth = o.depth_of(pivot);
    o.zoom_about(3.0, pivot);
    assert!(o.depth_of(pivot) < depth * 0.8, "closer to the pivot");
    assert!((on_screen(&o, pivot).truncate() - before.truncate()).length() < 1e-3);
    let (x, y) = (on_screen(&o, pivot).x, on_screen(&o, pivot).y);
    o.pan_at_depth(50.0, 0.0, 500.0, o.depth_of(pivot));
    let moved = on_screen(&o, pivot);
    assert!(moved.x > x && (moved.y - y).abs() < 1e-3, "panning drags the pivot with the cursor");
}

#[test]
fn an_orthographic_view_frames_what_the_perspective_one_does_at_the_target_with_reversed_depth() {
    let persp = Camera { eye: Vec3::new(0.0, 0.0, 10.0), target: Vec3::ZERO, ..Camera::default() };
    let ortho = Camera { orthographic: true, ..persp };
    let (p, o) = (persp.view_projection(1.5), ortho.view_projection(1.5));
    // At the target's distance both put a point at the same place on screen.
    let at_target = Vec3::new(2.0, 1.0, 0.0);
    assert!((ndc(p, at_target).xy() - ndc(o, at_target).xy()).length() < 1e-5);
    // Orthographic: the same place whatever the depth; nearer is a larger depth value.
    let near = ndc(o, Vec3::new(2.0, 1.0, 5.0));
    let far = ndc(o, Vec3::new(2.0, 1.0, -50.0));
    assert!((near.xy() - far.xy()).length() < 1e-5 && near.z > far.z, "{near} {far}");
    // Behind the eye still shows (the eye only says which way is forward), in 0..1.
    let behind = ndc(o, Vec3::new(0.0, 0.0, 20.0));
    assert!(behind.z > near.z && behind.z <= 1.0 && far.z >= 0.0, "{behind}");
}

#[test]
fn orthographic_picking_rays_are_parallel_and_the_projection_stays_finite_in_hard_cases() {
    let ortho =
        Camera { eye: Vec3::new(3.0, 4.0, 5.0), target: Vec3::ZERO, orthographic: true, ..Camera::default() };
    let (view, proj) = (ortho.view(), ortho.projection(1.0));
    let ray = |x, y| crate::picking::Ray::from_screen(x, y, 200.0, 200.0, &view, &proj).unwrap();
    let (a, b) = (ray(10.0, 20.0), ray(180.0, 150.0));
    assert!(a.direction().abs_diff_eq(ortho.forward(), 1e-4), "{:?}", a.direction());
    assert!(b.direction().abs_diff_eq(a.direction(), 1e-4));
    for bad in [
        Camera { eye: Vec3::ZERO, target: Vec3::ZERO, ..ortho },
        Camera { eye: Vec3::splat(f32::NAN), ..ortho },
        Camera { eye: Vec3::new(1e9, 0.0, 0.0), fov_y: f32::INFINITY, ..ortho },
    ] {
        for aspect in [1.0, 0.0, f32::NAN, 1e4] {
            assert!(bad.projection(aspect).is_finite(), "{bad:?} at {aspect}");
        }
    }
}
