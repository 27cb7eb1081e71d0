use super::*;
use crate::frame::{DrawItem, MaterialId, MeshId};
use crate::light::ShadowSettings;

fn camera(orthographic: bool) -> Camera {
    let mut camera = Camera { near: 0.1, orthographic, ..Camera::default() };
    camera.look_at(Vec3::new(0.0, 3.0, 8.0), Vec3::new(0.0, 0.0, -2.0));
    camera
}

/// A box of draws from (-10, 0, -20) to (10, 4, 6).
fn bounds() -> Aabb {
    Aabb::new(Vec3::new(-10.0, 0.0, -20.0), Vec3::new(10.0, 4.0, 6.0))
}

fn point(at: Vec3, range: f32) -> FrameLight {
    FrameLight {
        kind: LightKind::Point,
        position: at,
        direction: Vec3::NEG_Y,
        radiance: Vec3::ONE,
        range,
        cos_inner: -1.0,
        cos_outer: -1.0,
        casts_shadows: false,
        shadow: ShadowSettings::default(),
    }
}

fn spot(at: Vec3, direction: Vec3, outer: f32, range: f32) -> FrameLight {
    FrameLight {
        kind: LightKind::Spot,
        direction,
        cos_inner: outer.cos(),
        cos_outer: outer.cos(),
        ..point(at, range)
    }
}

fn frame(lights: Vec<FrameLight>) -> FrameScene {
    let b = bounds();
    FrameScene {
        camera: camera(false),
        lights,
        sky_ambient: Vec3::ZERO,
        ground_ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        skybox: false,
        draws: vec![DrawItem {
            mesh: MeshId(0),
            material: MaterialId(0),
            world: Mat4::IDENTITY,
            world_aabb: b,
            casts_shadows: true,
            receives_shadows: true,
            transparent: false,
            emission_target: false,
            alpha_masked: false,
            entity: None,
        }],
    }
}

/// Where a world point shows: (u, v) across and down the output, and its depth.
fn project(camera: &Camera, aspect: f32, p: Vec3) -> ([f32; 2], f32) {
    let clip = camera.view_projection(aspect) * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    ([(ndc.x + 1.0) * 0.5, (ndc.y + 1.0) * 0.5], (p - camera.eye).dot(camera.forward()))
}

#[test]
fn slices_begin_at_the_near_plane_and_end_past_the_farthest_draw() {
    let grid = ClusterGrid::new(&camera(false), 16.0 / 9.0, [16, 9, 24], &bounds());
    assert!((grid.slice_depth(0) - 0.1).abs() < 1e-6, "{}", grid.slice_depth(0));
    let farthest = (Vec3::new(-10.0, 0.0, -20.0) - camera(false).eye).dot(camera(false).forward());
    assert!(grid.slice_depth(24) >= farthest, "{} < {farthest}", grid.slice_depth(24));
    assert!(grid.slice_depth(24) < farthest * 1.01);
    assert_eq!(grid.slice_of(0.1), 0);
    assert_eq!(grid.slice_of(0.1001), 0);
    assert_eq!(grid.slice_of(grid.slice_depth(24) * 0.9999), 23);
    // Outside the range and non-finite depths clamp into the grid.
    for (z, slice) in [(0.0, 0), (-5.0, 0), (1e30, 23), (f32::INFINITY, 23), (f32::NAN, 0)] {
        assert_eq!(grid.slice_of(z), slice, "depth {z}");
    }
    // Each slice as deep as the ratio says: exponential.
    let ratio = |k| grid.slice_depth(k + 1) / grid.slice_depth(k);
    assert!((ratio(0) - ratio(22)).abs() < 1e-3 * ratio(0));
    for k in 0..24 {
        let mid = (grid.slice_depth(k) * grid.slice_depth(k + 1)).sqrt();
        assert_eq!(grid.slice_of(mid), k);
    }
}

#[test]
fn every_point_in_view_lies_in_the_bounds_of_its_cluster() {
    for orthographic in [false, true] {
        let cam = camera(orthographic);
        let aspect = 16.0 / 9.0;
        let grid = ClusterGrid::new(&cam, aspect, [16, 9, 24], &bounds());
        let b = bounds();
        let mut checked = 0;
        for i in 0..20_000u32 {
            // A lattice through the draws' box, near and far planes included.
            let t = |k: u32, n: u32| ((i / k) % n) as f32 / (n - 1) as f32;
            let p = b.min + (b.max - b.min) * Vec3::new(t(1, 40), t(40, 10), t(400, 50));
            let (uv, z) = project(&cam, aspect, p);
            if !(0.0..1.0).contains(&uv[0]) || !(0.0..1.0).contains(&uv[1]) || (!orthographic && z < 0.1) {
                continue;
            }
            let c = grid.cluster_of(uv, z);
            let (lo, hi) = grid.bounds(c);
            let q = grid.from_world.transform_point3(p);
            let slack = 1e-4 * z.abs().max(1.0);
            assert!(
                q.cmpge(lo - slack).all() && q.cmple(hi + slack).all(),
                "ortho {orthographic}: {p} (cluster space {q}) outside cluster {c:?} {lo}..{hi}"
            );
            checked += 1;
        }
        assert!(checked > 5_000, "ortho {orthographic}: only {checked} points in view");
    }
}

#[test]
fn a_spot_lights_sphere_holds_its_whole_cone() {
    let at = Vec3::new(1.0, 2.0, 3.0);
    let dir = Vec3::new(0.3, -1.0, 0.2).normalize();
    // 0, narrow, 45 degrees either side, wide, a right angle, and past it (180 degrees).
    for outer in [0.0, 0.2, 0.78, 0.79, 1.2, std::f32::consts::FRAC_PI_2, 2.5, std::f32::consts::PI] {
        let light = spot(at, dir, outer, 5.0);
        let (center, radius) = light_sphere(&light).unwrap();
        assert!(radius <= 5.0 + 1e-4 && radius.is_finite());
        let (a, b) = dir.any_orthonormal_pair();
        for i in 0..400 {
            let angle = outer * (i % 20) as f32 / 19.0;
            let around = (i / 20) as f32 * std::f32::consts::TAU / 20.0;
            let ray = dir * angle.cos() + (a * around.cos() + b * around.sin()) * angle.sin();
            for distance in [0.0, 2.5, 5.0] {
                let p = at + ray * distance;
                assert!(p.distance(center) <= radius * (1.0 + 1e-5) + 1e-5, "outer {outer}: {p} outside");
            }
        }
    }
}

#[test]
fn directional_lights_come_first_and_lights_out_of_view_are_left_out() {
    let lights = vec![
        point(Vec3::new(0.0, 1.0, 0.0), 2.0),
        FrameLight::directional(Vec3::NEG_Y, Vec3::ONE, 1.0),
        // Behind the camera, and reaching nothing in front of it.
        point(Vec3::new(0.0, 3.0, 20.0), 2.0),
        // Behind the camera, reaching past it into the view.
        point(Vec3::new(0.0, 3.0, 10.0), 5.0),
        point(Vec3::new(f32::NAN, 0.0, 0.0), 2.0),
        point(Vec3::new(2.0, 1.0, -3.0), 1.0),
    ];
    let selection = LightSelection::new(&frame(lights), &RenderSettings::default(), 1.0);
    assert_eq!(selection.order, vec![1, 0, 3, 5]);
    assert_eq!((selection.directional, selection.out_of_view, selection.invalid), (1, 1, 1));
    assert!(matches!(selection.shading, LightLoop::Clustered(_)));
    assert_eq!(selection.position(3), Some(2));
    assert_eq!(selection.position(2), None);
}

#[test]
fn past_the_cap_the_least_important_lights_are_dropped() {
    let mut lights: Vec<FrameLight> = (0..MAX_LIGHTS + 3)
        .map(|i| point(Vec3::new((i % 64) as f32 * 0.08 - 2.5, 1.0, -((i / 64) as f32) * 0.1), 0.5))
        .collect();
    // Three dim ones, far from the camera: those go.
    for i in [7, 900, 4000] {
        lights[i].radiance = Vec3::splat(1e-3);
    }
    let selection = LightSelection::new(&frame(lights), &RenderSettings::default(), 1.0);
    assert_eq!(selection.out_of_view, 0);
    assert_eq!(selection.order.len(), MAX_LIGHTS);
    assert_eq!(selection.over_cap, 3);
    for i in [7, 900, 4000] {
        assert_eq!(selection.position(i), None, "light {i} was kept");
    }
    assert!(selection.order.windows(2).all(|w| w[0] < w[1]), "kept lights stay in frame order");
}

#[test]
fn frames_cull_only_when_culling_can_skip_a_light_somewhere() {
    let reason = |lights: Vec<FrameLight>, set: &[&str]| {
        let settings = RenderSettings::from_assignments(set).unwrap();
        let selection = LightSelection::new(&frame(lights), &settings, 1.0);
        assert_eq!(selection.unculled.is_none(), matches!(selection.shading, LightLoop::Clustered(_)));
        selection.unculled
    };
    let small = || -> Vec<FrameLight> {
        (0..MIN_CULLED_LIGHTS).map(|i| point(Vec3::new(i as f32 - 4.0, 1.0, -(i as f32)), 1.0)).collect()
    };
    assert_eq!(reason(small(), &[]), None);
    let few = small()[..MIN_CULLED_LIGHTS - 1].to_vec();
    assert!(reason(few, &[]).unwrap().contains("fewer than"), "below the threshold: no culling");
    assert!(reason(small(), &["light_clusters=off"]).unwrap().contains("light_clusters=off"));
    assert!(reason(vec![point(Vec3::ZERO, 1.0)], &[]).unwrap().contains("1 point or spot light in view"));
    let sun = FrameLight::directional(Vec3::NEG_Y, Vec3::ONE, 1.0);
    assert!(reason(vec![sun], &[]).unwrap().contains("directional lights reach every pixel"));
    let everywhere: Vec<FrameLight> = (0..MIN_CULLED_LIGHTS)
        .map(|i| point(Vec3::splat(i as f32), if i == 0 { f32::INFINITY } else { 1e4 }))
        .collect();
    assert!(reason(everywhere.clone(), &[]).unwrap().contains("every cluster"));
    assert_eq!(reason(everywhere, &["force_passes=on"]), None);
    let nothing = LightSelection::new(&frame(Vec::new()), &RenderSettings::default(), 1.0);
    assert_eq!(nothing.shading, LightLoop::None);
    let far = LightSelection::new(
        &frame(vec![point(Vec3::new(0.0, 0.0, 50.0), 1.0)]),
        &RenderSettings::default(),
        1.0,
    );
    assert_eq!((far.shading, far.out_of_view), (LightLoop::None, 1));
}

#[test]
fn hostile_ranges_stay_finite_in_cluster_space() {
    let grid = ClusterGrid::new(&camera(false), 1.0, [16, 9, 24], &bounds());
    for range in [0.0, -1.0, f32::NAN, 1e6, f32::INFINITY, f32::MAX] {
        let light = point(camera(false).eye, range);
        let (center, radius) = light_sphere(&light).unwrap();
        let sphere = grid.sphere(center, radius);
        assert!(
            sphere.is_finite() && sphere.w > 0.0 && sphere.w <= MAX_LIGHT_RANGE,
            "range {range}: {sphere}"
        );
        assert!((sphere.w * sphere.w).is_finite(), "range {range}: the shaders square it");
    }
    // A grid over no draws, or over non-finite ones, still has finite slices.
    for b in [Aabb::EMPTY, Aabb::new(Vec3::splat(-f32::INFINITY), Vec3::splat(f32::INFINITY))] {
        let grid = ClusterGrid::new(&camera(false), 1.0, [16, 9, 24], &b);
        assert!(grid.depth_params().iter().all(|v| v.is_finite()), "{:?}", grid.depth_params());
        assert!(grid.slice_depth(24).is_finite() && grid.slice_depth(24) > grid.slice_depth(0));
    }
}

/// The clusters light_cull.comp lists `s` in: its tile test (the tile's four side planes, or
/// its rectangle when orthographic, and the grid's depth range) then its slice test (the box
/// around the cluster, widened by the shader's margin).
fn listed_clusters(grid: &ClusterGrid, s: Vec4) -> u64 {
    let [nx, ny, nz] = grid.dims;
    let (h, ortho) = (grid.half_extent, grid.orthographic);
    let [z_near, z_far] = [grid.slice_depth(0), grid.slice_depth(nz)];
    let outside_edge = |x: f32, z: f32, slope: f32, inside: f32| {
        inside * (x - slope * z) * (1.0 + slope * slope).sqrt().recip() < -s.w
    };
    let mut listed = 0;
    for ty in 0..ny {
        for tx in 0..nx {
            let lo = [2.0 * tx as f32 / nx as f32 - 1.0, 2.0 * ty as f32 / ny as f32 - 1.0];
            let hi = [2.0 * (tx + 1) as f32 / nx as f32 - 1.0, 2.0 * (ty + 1) as f32 / ny as f32 - 1.0];
            let (lo, hi) = ([lo[0] * h[0], lo[1] * h[1]], [hi[0] * h[0], hi[1] * h[1]]);
            let mut outside = s.z + s.w < z_near || s.z - s.w > z_far;
            outside |= if ortho {
                s.x + s.w < lo[0] || s.y + s.w < lo[1] || s.x - s.w > hi[0] || s.y - s.w > hi[1]
            } else {
                outside_edge(s.x, s.z, lo[0], 1.0)
                    || outside_edge(s.x, s.z, hi[0], -1.0)
                    || outside_edge(s.y, s.z, lo[1], 1.0)
                    || outside_edge(s.y, s.z, hi[1], -1.0)
            };
            if outside {
                continue;
            }
            for k in 0..nz {
                let (mut a, mut b) = grid.bounds([tx, ty, k]);
                let margin = Vec3::splat(1e-4 * a.z.abs().max(b.z.abs()).max(1e-3));
                (a, b) = (a - margin, b + margin);
                let d = (a - s.truncate()).max(s.truncate() - b).max(Vec3::ZERO);
                listed += u64::from(d.length_squared() <= s.w * s.w);
            }
        }
    }
    listed
}

#[test]
fn a_lights_reach_bounds_the_clusters_it_is_listed_in() {
    let mut rng = 0x2545_f491_u32;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 17;
        rng ^= rng << 5;
        rng as f32 / u32::MAX as f32
    };
    for ortho in [false, true] {
        for dims in [[4, 3, 8], [16, 9, 24], [32, 18, 48]] {
            let grid = ClusterGrid::new(&camera(ortho), 16.0 / 9.0, dims, &bounds());
            let eye = camera(ortho).eye;
            // Lights all over the scene, at the eye, behind it and straddling its plane, from a
            // millimetre to past the whole grid.
            let mut spheres: Vec<Vec4> = (0..400)
                .map(|_| {
                    let at = Vec3::new(next() * 24.0 - 12.0, next() * 6.0 - 1.0, next() * 30.0 - 21.0);
                    grid.sphere(at, 10f32.powf(next() * 5.0 - 3.0))
                })
                .collect();
            spheres.extend([eye, eye + Vec3::Z * 0.5, eye - Vec3::Z].map(|p| grid.sphere(p, 0.7)));
            for s in spheres {
                let (listed, reach) = (listed_clusters(&grid, s), grid.reach(s));
                assert!(listed <= reach, "{dims:?} ortho {ortho}: {s} listed in {listed} > reach {reach}");
                assert!(reach <= grid.count() as u64);
            }
            // A small light deep in the view reaches a few clusters (two across, each way, and
            // the margins), not the grid.
            let small = grid.sphere(Vec3::new(0.5, 0.5, -4.0), 0.2);
            assert!(grid.reach(small) <= 64, "{dims:?} ortho {ortho}: {}", grid.reach(small));
            assert!(listed_clusters(&grid, small) >= 1);
        }
    }
}
