//! Specifications of the hierarchy, propagation, systems, command queue and extraction.

use super::animate::{animate_world, step};
use super::bench::{bench_transforms, DEFAULT_RUNS};
use super::commands::SceneCommands;
use super::hierarchy::SceneError;
use super::*;
use crate::frame::{MaterialAsset, MaterialId, MeshId, ModelId, ModelSource};
use crate::math::Aabb;
use crate::mesh::MeshData;
use glam::{EulerRot, Mat4, Quat, Vec3};
use hecs::Entity;
use rayon::prelude::*;

/// A scene with a unit cube model (half extent 0.5) and a two-part model.
fn scene() -> (Scene, ModelId, ModelId) {
    let mut scene = Scene::default();
    scene.assets.meshes.push(MeshData::cuboid(Vec3::splat(0.5)).into());
    scene.assets.meshes.push(MeshData::cuboid(Vec3::new(1.0, 0.25, 0.25)).into());
    scene.assets.materials.push(MaterialAsset::default());
    scene.assets.materials.push(MaterialAsset::default());
    let cube = scene.assets.add_model("cube", vec![(MeshId(0), MaterialId(0))], ModelSource::Cube);
    let pair = scene.assets.add_model(
        "pair",
        vec![(MeshId(0), MaterialId(0)), (MeshId(1), MaterialId(1))],
        ModelSource::Generated,
    );
    (scene, cube, pair)
}

fn trs(t: Vec3, r: Quat, s: Vec3) -> Transform {
    Transform { translation: t, rotation: r, scale: s }
}

fn world_of(scene: &Scene, e: Entity) -> Mat4 {
    scene.world.get::<&WorldTransform>(e).expect("world transform").0
}

fn is_degenerate(scene: &Scene, e: Entity) -> bool {
    scene.world.satisfies::<&Degenerate>(e).unwrap_or(false)
}

fn assert_frame_finite(frame: &crate::frame::FrameScene) {
    for d in &frame.draws {
        assert!(d.world.is_finite(), "{d:?}");
        assert!(d.normal_matrix().is_finite(), "{d:?}");
        assert!(d.world_aabb.min.is_finite() && d.world_aabb.max.is_finite(), "{d:?}");
    }
    for l in &frame.lights {
        assert!(l.position.is_finite() && l.direction.is_finite() && l.radiance.is_finite(), "{l:?}");
        assert!(l.cos_inner.is_finite() && l.cos_outer.is_finite() && !l.range.is_nan(), "{l:?}");
    }
    assert!(frame.camera.view_projection(1.5).is_finite());
}

// ---- hierarchy ----

#[test]
fn set_parent_that_would_make_a_cycle_is_refused() {
    let (mut scene, ..) = scene();
    let a = scene.spawn_node(Transform::IDENTITY, None).unwrap();
    let b = scene.spawn_node(Transform::IDENTITY, Some(a)).unwrap();
    let c = scene.spawn_node(Transform::IDENTITY, Some(b)).unwrap();
    assert_eq!(scene.set_parent(a, Some(c), true), Err(SceneError::Cycle { child: a, parent: c }));
    assert_eq!(scene.set_parent(a, Some(c), false), Err(SceneError::Cycle { child: a, parent: c }));
    assert_eq!(scene.parent(a), None);
    assert_eq!(scene.parent(c), Some(b));
}

#[test]
fn set_parent_to_itself_is_a_cycle() {
    let (mut scene, ..) = scene();
    let a = scene.spawn_node(Transform::from_translation(Vec3::X), None).unwrap();
    assert_eq!(scene.set_parent(a, Some(a), false), Err(SceneError::Cycle { child: a, parent: a }));
    assert!(scene.world.get::<&Parent>(a).is_err());
}

#[test]
fn set_parent_with_a_despawned_entity_is_refused() {
    let (mut scene, ..) = scene();
    let a = scene.spawn_node(Transform::IDENTITY, None).unwrap();
    let gone = scene.spawn_node(Transform::IDENTITY, None).unwrap();
    scene.world.despawn(gone).unwrap();
    assert_eq!(scene.set_parent(a, Some(gone), true), Err(SceneError::NoSuchEntity(gone)));
    assert_eq!(scene.set_parent(gone, Some(a), false), Err(SceneError::NoSuchEntity(gone)));
    assert_eq!(scene.spawn_node(Transform::IDENTITY, Some(gone)), Err(SceneError::NoSuchEntity(gone)));
}

#[test]
fn reparent_keeping_world_transform_leaves_world_matrix_unchanged() {
    let (mut scene, ..) = scene();
    let old = scene
        .spawn_node(trs(Vec3::new(1.0, 2.0, 3.0), Quat::from_rotation_z(0.7), Vec3::splat(2.0)), None)
        .unwrap();
    let new = scene
        .spawn_node(
            trs(Vec3::new(-4.0, 0.5, 1.0), Quat::from_euler(EulerRot::XYZ, 0.3, -1.2, 0.4), Vec3::splat(0.5)),
            None,
        )
        .unwrap();
    let child = scene
        .spawn_node(
            trs(Vec3::new(0.5, -1.0, 2.0), Quat::from_rotation_x(1.1), Vec3::new(1.0, 3.0, 0.5)),
            Some(old),
        )
        .unwrap();
    scene.propagate_transforms();
    let before = world_of(&scene, child);

    scene.set_parent(child, Some(new), true).unwrap();
    scene.propagate_transforms();
    assert_eq!(scene.parent(child), Some(new));
    assert!(world_of(&scene, child).abs_diff_eq(before, 1e-4), "{before} vs {}", world_of(&scene, child));

    scene.set_parent(child, None, true).unwrap();
    scene.propagate_transforms();
    assert_eq!(scene.parent(child), None);
    assert!(world_of(&scene, child).abs_diff_eq(before, 1e-4));
}

#[test]
fn reparent_without_keeping_world_keeps_the_local_transform() {
    let (mut scene, ..) = scene();
    let parent = scene.spawn_node(Transform::from_translation(Vec3::new(10.0, 0.0, 0.0)), None).unwrap();
    let local = trs(Vec3::Y, Quat::from_rotation_y(0.5), Vec3::ONE);
    let child = scene.spawn_node(local, None).unwrap();
    scene.set_parent(child, Some(parent), false).unwrap();
    scene.propagate_transforms();
    assert_eq!(*scene.world.get::<&Transform>(child).unwrap(), local);
    assert!(
        world_of(&scene, child).abs_diff_eq(Mat4::from_translation(Vec3::X * 10.0) * local.matrix(), 1e-6)
    );
}

#[test]
fn reparent_keeping_world_under_a_zero_scale_parent_is_singular_and_changes_nothing() {
    let (mut scene, ..) = scene();
    let flat = scene.spawn_node(trs(Vec3::ZERO, Quat::IDENTITY, Vec3::new(1.0, 0.0, 1.0)), None).unwrap();
    let local = Transform::from_translation(Vec3::X);
    let child = scene.spawn_node(local, None).unwrap();
    assert_eq!(scene.set_parent(child, Some(flat), true), Err(SceneError::Singular(flat)));
    assert_eq!(scene.parent(child), None);
    assert_eq!(*scene.world.get::<&Transform>(child).unwrap(), local);
    // Without keeping the world transform a zero-scale parent is fine.
    assert_eq!(scene.set_parent(child, Some(flat), false), Ok(()));
}

#[test]
fn reparent_keeping_world_of_a_zero_scale_child_stays_finite() {
    let (mut scene, ..) = scene();
    let parent = scene.spawn_node(trs(Vec3::X, Quat::from_rotation_y(0.4), Vec3::splat(2.0)), None).unwrap();
    let child =
        scene.spawn_node(trs(Vec3::Z, Quat::from_rotation_x(0.3), Vec3::new(1.0, 0.0, 1.0)), None).unwrap();
    scene.propagate_transforms();
    let before = world_of(&scene, child);
    scene.set_parent(child, Some(parent), true).unwrap();
    let t = *scene.world.get::<&Transform>(child).unwrap();
    assert!(t.rotation.is_finite() && t.scale.is_finite(), "{t:?}");
    assert!((t.rotation.length() - 1.0).abs() < 1e-5);
    scene.propagate_transforms();
    assert!(world_of(&scene, child).abs_diff_eq(before, 1e-4));
}

// ---- propagation ----

#[test]
fn propagation_computes_parents_before_children_at_any_depth() {
    let (mut scene, ..) = scene();
    // Spawned leaf first, so archetype order is the reverse of hierarchy order.
    let chain: Vec<Entity> = (0..20)
        .map(|i| {
            scene
                .spawn_node(trs(Vec3::X, Quat::from_rotation_z(0.1 * i as f32), Vec3::splat(1.01)), None)
                .unwrap()
        })
        .collect();
    for pair in chain.windows(2) {
        scene.set_parent(pair[0], Some(pair[1]), false).unwrap();
    }
    let report = scene.propagate_transforms();
    assert_eq!(report.levels, 20);
    for &e in &chain {
        assert!(world_of(&scene, e).abs_diff_eq(scene.world_matrix(e).unwrap(), 1e-4));
    }
}

#[test]
fn large_random_hierarchy_matches_walking_each_chain() {
    let (mut scene, cube, _) = scene();
    let mut entities = Vec::new();
    let mut seed = 12345u32;
    let mut next = || {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        seed >> 8
    };
    for i in 0..5000u32 {
        let t = trs(
            Vec3::new((next() % 7) as f32 - 3.0, 0.5, 0.25),
            Quat::from_rotation_y((next() % 100) as f32 * 0.01),
            Vec3::splat(0.9),
        );
        let e = scene.spawn_model(cube, t);
        if i > 0 && next() % 8 != 0 {
            // Parent among the earlier entities: a forest with depths up to dozens.
            let p = entities[(next() as usize) % entities.len().max(1)];
            scene.set_parent(e, Some(p), false).unwrap();
        }
        entities.push(e);
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let report = scene.propagate_transforms_in(&pool);
    assert_eq!(report.updated, 5000);
    for &e in &entities {
        let expected = scene.world_matrix(e).unwrap();
        assert!(world_of(&scene, e).abs_diff_eq(expected, 1e-3));
        let bounds = scene.world.get::<&WorldBounds>(e).unwrap().0;
        assert_eq!(bounds, scene.assets.models[cube.0 as usize].aabb.transformed(&world_of(&scene, e)));
    }
}

#[test]
fn child_of_a_despawned_parent_is_a_root() {
    let (mut scene, ..) = scene();
    let parent = scene.spawn_node(Transform::from_translation(Vec3::X * 5.0), None).unwrap();
    let child = scene.spawn_node(Transform::from_translation(Vec3::Y), Some(parent)).unwrap();
    scene.world.despawn(parent).unwrap();
    scene.propagate_transforms();
    assert_eq!(world_of(&scene, child), Mat4::from_translation(Vec3::Y));
}

#[test]
fn parent_loop_inserted_directly_is_cut_instead_of_hanging() {
    let (mut scene, ..) = scene();
    let a = scene.spawn_node(Transform::from_translation(Vec3::X), None).unwrap();
    let b = scene.spawn_node(Transform::from_translation(Vec3::Y), Some(a)).unwrap();
    scene.world.insert_one(a, Parent(b)).unwrap();
    let report = scene.propagate_transforms();
    assert_eq!(report.cycles_broken, 1);
    assert!(world_of(&scene, a).is_finite() && world_of(&scene, b).is_finite());
}

#[test]
fn propagation_adds_missing_world_transform_and_bounds() {
    let (mut scene, cube, _) = scene();
    let e = scene.world.spawn((Transform::from_translation(Vec3::Z * 2.0), Render::new(cube)));
    scene.propagate_transforms();
    assert_eq!(world_of(&scene, e), Mat4::from_translation(Vec3::Z * 2.0));
    let bounds = scene.world.get::<&WorldBounds>(e).unwrap().0;
    assert_eq!(bounds, Aabb::new(Vec3::new(-0.5, -0.5, 1.5), Vec3::new(0.5, 0.5, 2.5)));
}

// ---- degenerate transforms ----

#[test]
fn zero_scale_is_legal_and_gives_no_draw_but_no_flag() {
    let (mut scene, cube, _) = scene();
    let e = scene.spawn_model(cube, trs(Vec3::X, Quat::IDENTITY, Vec3::ZERO));
    scene.propagate_transforms();
    assert!(world_of(&scene, e).is_finite());
    assert!(!is_degenerate(&scene, e));
    // A point covers no pixel and has no normal: nothing to draw.
    assert!(scene.extract(1.0).draws.is_empty());
}

#[test]
fn flattened_axis_gives_a_finite_world_matrix_and_finite_normals() {
    let (mut scene, cube, _) = scene();
    let e = scene.spawn_model(cube, trs(Vec3::ZERO, Quat::from_rotation_x(0.3), Vec3::new(1.0, 0.0, 1.0)));
    scene.propagate_transforms();
    assert!(!is_degenerate(&scene, e));
    let frame = scene.extract(1.0);
    assert_eq!(frame.draws.len(), 1);
    assert!(frame.draws[0].world.is_finite());
    assert!(frame.draws[0].normal_matrix().is_finite());
    assert_frame_finite(&frame);
}

#[test]
fn mirrored_scale_is_kept_and_its_draw_is_mirrored() {
    let (mut scene, cube, _) = scene();
    let e = scene.spawn_model(cube, trs(Vec3::ZERO, Quat::IDENTITY, Vec3::new(-1.0, 1.0, 1.0)));
    scene.propagate_transforms();
    assert!(!is_degenerate(&scene, e));
    let frame = scene.extract(1.0);
    assert_eq!(frame.draws.len(), 1);
    assert!(frame.draws[0].mirrored());
    assert_eq!(frame.draws[0].world, Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
}

#[test]
fn tiny_uniform_scale_is_flagged_degenerate_and_not_drawn() {
    let (mut scene, cube, _) = scene();
    let e = scene.spawn_model(cube, trs(Vec3::ZERO, Quat::IDENTITY, Vec3::splat(1e-20)));
    let report = scene.propagate_transforms();
    // The matrix itself is finite; only its determinant (1e-60) would silently become zero.
    assert!(world_of(&scene, e).is_finite());
    assert_eq!(report.newly_degenerate, vec![e]);
    assert!(is_degenerate(&scene, e));
    assert!(scene.world.get::<&WorldBounds>(e).unwrap().0.is_empty());
    assert!(scene.extract(1.0).draws.is_empty());
}

#[test]
fn huge_uniform_scale_is_flagged_degenerate_and_not_drawn() {
    let (mut scene, cube, _) = scene();
    let e = scene.spawn_model(cube, trs(Vec3::ZERO, Quat::IDENTITY, Vec3::splat(1e20)));
    let report = scene.propagate_transforms();
    assert_eq!(report.newly_degenerate, vec![e]);
    let frame = scene.extract(1.0);
    assert!(frame.draws.is_empty());
    assert_frame_finite(&frame);
}

#[test]
fn degenerate_entity_is_reported_once_and_cleared_when_fixed() {
    let (mut scene, cube, _) = scene();
    let e = scene.spawn_model(cube, trs(Vec3::ZERO, Quat::IDENTITY, Vec3::splat(1e20)));
    assert_eq!(scene.propagate_transforms().newly_degenerate, vec![e]);
    assert!(scene.propagate_transforms().newly_degenerate.is_empty());
    scene.world.get::<&mut Transform>(e).unwrap().scale = Vec3::ONE;
    assert_eq!(scene.propagate_transforms().recovered, vec![e]);
    assert!(!is_degenerate(&scene, e));
    assert_eq!(scene.extract(1.0).draws.len(), 1);
}

#[test]
fn children_undoing_a_tiny_parent_scale_are_drawn() {
    let (mut scene, cube, _) = scene();
    let tiny = scene.spawn_model(cube, trs(Vec3::ZERO, Quat::IDENTITY, Vec3::splat(1e-20)));
    let child = scene.spawn_model(cube, trs(Vec3::ZERO, Quat::IDENTITY, Vec3::splat(1e20)));
    scene.set_parent(child, Some(tiny), false).unwrap();
    scene.propagate_transforms();
    assert!(is_degenerate(&scene, tiny));
    assert!(!is_degenerate(&scene, child));
    let frame = scene.extract(1.0);
    assert_eq!(frame.draws.len(), 1);
    assert_eq!(frame.draws[0].entity, Some(child));
}

#[test]
fn frame_scene_never_contains_nan() {
    let (mut scene, cube, pair) = scene();
    let scales = [Vec3::ZERO, Vec3::new(1.0, 0.0, 1.0), Vec3::new(-1.0, 1.0, 1.0), Vec3::splat(1e-20)];
    let mut previous = None;
    for (i, s) in scales.iter().chain(&[Vec3::splat(1e20), Vec3::NAN, Vec3::INFINITY]).enumerate() {
        let e = scene.spawn_model(if i % 2 == 0 { cube } else { pair }, trs(Vec3::X, Quat::IDENTITY, *s));
        scene.set_parent(e, previous, false).unwrap();
        previous = Some(e);
        scene.spawn_light(
            Light { kind: LightKind::Spot, ..Light::default() },
            trs(Vec3::Y, Quat::IDENTITY, *s),
        );
        scene.spawn_camera(CameraComponent::default(), trs(Vec3::Z, Quat::IDENTITY, *s));
    }
    scene.world.spawn((
        Transform { rotation: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), ..Transform::IDENTITY },
        Render::new(cube),
    ));
    scene.update(1.0 / 60.0);
    assert_frame_finite(&scene.extract(1.0));
}

// ---- animation ----

#[test]
fn one_million_incremental_rotations_stay_unit() {
    let mut t = Transform::IDENTITY;
    let animation = TrsAnimation { rotation_rate: Vec3::new(0.3, 1.7, -0.9), ..TrsAnimation::default() };
    for _ in 0..1_000_000 {
        step(&mut t, &animation, 1.0 / 60.0);
    }
    assert!((t.rotation.length() - 1.0).abs() < 1e-6, "{}", t.rotation.length());
}

#[test]
fn animation_moves_spins_and_scales_by_rate_times_dt() {
    let (mut scene, ..) = scene();
    let animation = TrsAnimation {
        translation_rate: Vec3::new(1.0, 2.0, 3.0),
        rotation_rate: Vec3::new(0.0, 1.0, 0.0),
        scale_rate: Vec3::splat(-0.5),
    };
    let e = scene.world.spawn((Transform::IDENTITY, animation));
    scene.animate(0.5);
    let t = *scene.world.get::<&Transform>(e).unwrap();
    assert!(t.translation.abs_diff_eq(Vec3::new(0.5, 1.0, 1.5), 1e-6));
    assert!(t.rotation.abs_diff_eq(Quat::from_rotation_y(0.5), 1e-6));
    assert!(t.scale.abs_diff_eq(Vec3::splat(0.75), 1e-6));
}

#[test]
fn non_finite_dt_or_rates_leave_the_transform_untouched() {
    let start = trs(Vec3::ONE, Quat::from_rotation_x(0.2), Vec3::splat(2.0));
    for dt in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let (scene, ..) = scene();
        let mut scene = scene;
        let e = scene
            .world
            .spawn((start, TrsAnimation { translation_rate: Vec3::ONE, ..TrsAnimation::default() }));
        scene.animate(dt);
        assert_eq!(*scene.world.get::<&Transform>(e).unwrap(), start);
    }
    let mut t = start;
    let bad =
        TrsAnimation { translation_rate: Vec3::NAN, rotation_rate: Vec3::INFINITY, scale_rate: Vec3::NAN };
    step(&mut t, &bad, 0.016);
    assert_eq!(t, start);
    // One bad rate does not stop the others.
    let mixed = TrsAnimation { translation_rate: Vec3::X, rotation_rate: Vec3::NAN, scale_rate: Vec3::ZERO };
    step(&mut t, &mixed, 1.0);
    assert_eq!(t.translation, start.translation + Vec3::X);
    assert_eq!(t.rotation, start.rotation);
}

// ---- command queue and update ----

#[derive(Clone, Copy, Debug, PartialEq)]
struct Spawned(usize);

#[test]
fn entities_spawned_from_four_rayon_threads_land_after_the_update() {
    let (mut scene, cube, _) = scene();
    let commands = SceneCommands::new();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(4).build().unwrap();
    let mut spawned = Vec::new();
    let report = scene.update_with(1.0 / 60.0, &commands, |world, commands| {
        spawned = pool.install(|| {
            (0..4 * 250)
                .into_par_iter()
                .with_max_len(1)
                .map(|i| {
                    let t = Transform::from_translation(Vec3::new(i as f32, 0.0, 0.0));
                    commands.spawn(world, (t, Render::new(cube), Spawned(i)))
                })
                .collect::<Vec<_>>()
        });
    });
    assert_eq!(report.applied_commands, 1000);
    assert_eq!(scene.world.query::<&Spawned>().iter().count(), 1000);
    for (i, &e) in spawned.iter().enumerate() {
        assert_eq!(*scene.world.get::<&Spawned>(e).unwrap(), Spawned(i));
        // Placed in the same update: no frame of latency.
        assert_eq!(world_of(&scene, e), Mat4::from_translation(Vec3::new(i as f32, 0.0, 0.0)));
    }
    assert_eq!(scene.extract(1.0).draws.len(), 1000);
    assert!(commands.is_empty());
}

#[test]
fn entity_spawned_during_the_update_is_not_visible_before_it_ends() {
    let (mut scene, ..) = scene();
    let parent = scene.spawn_node(Transform::from_translation(Vec3::X), None).unwrap();
    let commands = SceneCommands::new();
    let mut child = None;
    scene.update_with(0.0, &commands, |world, commands| {
        let e = commands.spawn(world, (Transform::from_translation(Vec3::Y), Parent(parent), Spawned(0)));
        assert!(world.get::<&Spawned>(e).is_err());
        assert_eq!(world.query::<&Spawned>().iter().count(), 0);
        assert_eq!(commands.len(), 1);
        child = Some(e);
    });
    let child = child.unwrap();
    assert!(scene.world.get::<&Spawned>(child).is_ok());
    assert_eq!(world_of(&scene, child), Mat4::from_translation(Vec3::X + Vec3::Y));
}

#[test]
fn queued_insert_remove_and_despawn_apply_at_the_end_of_the_update() {
    let (mut scene, cube, _) = scene();
    let a = scene.spawn_model(cube, Transform::IDENTITY);
    let b = scene.spawn_model(cube, Transform::IDENTITY);
    let commands = SceneCommands::new();
    // A clone on another thread feeds the same queue.
    let remote = commands.clone();
    std::thread::spawn(move || remote.despawn(b)).join().unwrap();
    scene.update_with(0.0, &commands, |world, commands| {
        commands.insert_one(a, Name("a".into()));
        commands.remove_one::<Render>(a);
        assert!(world.contains(b));
    });
    assert!(!scene.world.contains(b));
    assert_eq!(scene.world.get::<&Name>(a).unwrap().0, "a");
    assert!(scene.world.get::<&Render>(a).is_err());
}

#[test]
fn systems_with_disjoint_components_run_in_parallel() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::{Duration, Instant};
    let (mut scene, ..) = scene();
    let mover = scene
        .world
        .spawn((Transform::IDENTITY, TrsAnimation { translation_rate: Vec3::X, ..Default::default() }));
    let lamp = scene.world.spawn((Light::default(),));
    let inside = AtomicUsize::new(0);
    // Each side holds its query's borrow until it has seen the other side holding its own
    // (or gives up after a while): both finishing with 2 proves they overlapped.
    let overlap = || {
        inside.fetch_add(1, Ordering::SeqCst);
        let deadline = Instant::now() + Duration::from_secs(5);
        while inside.load(Ordering::SeqCst) < 2 && Instant::now() < deadline {
            std::hint::spin_loop();
        }
        inside.load(Ordering::SeqCst)
    };
    let world = &scene.world;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let (seen_a, seen_b) = pool.install(|| {
        rayon::join(
            || {
                let mut q = world.query::<(&mut Transform, &TrsAnimation)>();
                let seen = overlap();
                for (_, (t, a)) in q.iter() {
                    step(t, a, 1.0);
                }
                seen
            },
            || {
                let mut q = world.query::<&mut Light>();
                let seen = overlap();
                for (_, light) in q.iter() {
                    light.intensity *= 2.0;
                }
                seen
            },
        )
    });
    assert_eq!((seen_a, seen_b), (2, 2));
    assert_eq!(scene.world.get::<&Transform>(mover).unwrap().translation, Vec3::X);
    assert_eq!(scene.world.get::<&Light>(lamp).unwrap().intensity, 2.0);
    // The library systems take &World, so they compose the same way.
    rayon::join(|| animate_world(&scene.world, 1.0), || scene.world.query::<&Light>().iter().count());
}

// ---- extraction ----

#[test]
fn parented_entitys_draw_has_the_product_matrix() {
    let (mut scene, cube, _) = scene();
    let parent_t = trs(Vec3::new(1.0, 2.0, 3.0), Quat::from_rotation_y(0.5), Vec3::splat(2.0));
    let child_t = trs(Vec3::new(0.0, 1.0, 0.0), Quat::from_rotation_x(0.25), Vec3::new(1.0, 0.5, 1.0));
    let parent = scene.spawn_node(parent_t, None).unwrap();
    let child = scene.spawn_model(cube, child_t);
    scene.set_parent(child, Some(parent), false).unwrap();
    scene.update(0.0);
    let frame = scene.extract(1.0);
    assert_eq!(frame.draws.len(), 1);
    let draw = &frame.draws[0];
    let product = parent_t.matrix() * child_t.matrix();
    assert!(draw.world.abs_diff_eq(product, 1e-5));
    assert_eq!(draw.entity, Some(child));
    assert_eq!(draw.world_aabb, scene.assets.meshes[0].aabb.transformed(&draw.world));
}

#[test]
fn invisible_entity_gives_no_draw() {
    let (mut scene, cube, _) = scene();
    let e = scene.spawn_model(cube, Transform::IDENTITY);
    scene.world.get::<&mut Render>(e).unwrap().visible = false;
    scene.update(0.0);
    assert!(scene.extract(1.0).draws.is_empty());
}

#[test]
fn each_model_part_is_one_draw_and_the_override_replaces_every_material() {
    let (mut scene, _, pair) = scene();
    let e = scene.spawn_model(pair, Transform::IDENTITY);
    scene.update(0.0);
    let frame = scene.extract(1.0);
    let parts: Vec<_> = frame.draws.iter().map(|d| (d.mesh, d.material)).collect();
    assert_eq!(parts, vec![(MeshId(0), MaterialId(0)), (MeshId(1), MaterialId(1))]);
    assert_eq!(frame.draws[1].world_aabb, scene.assets.meshes[1].aabb);

    {
        let mut render = scene.world.get::<&mut Render>(e).unwrap();
        render.material_override = Some(MaterialId(1));
        render.casts_shadows = false;
    }
    let frame = scene.extract(1.0);
    assert!(frame
        .draws
        .iter()
        .all(|d| d.material == MaterialId(1) && !d.casts_shadows && d.receives_shadows));
}

#[test]
fn light_aimed_by_rotation_has_the_rotated_direction() {
    let (mut scene, ..) = scene();
    let rotation = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    let light = Light { color: Vec3::new(1.0, 0.5, 0.25), intensity: 4.0, ..Light::default() };
    let parent = scene.spawn_node(Transform::from_translation(Vec3::new(0.0, 10.0, 0.0)), None).unwrap();
    let lamp = scene.spawn_light(light, trs(Vec3::ZERO, rotation, Vec3::splat(3.0)));
    scene.set_parent(lamp, Some(parent), false).unwrap();
    scene.update(0.0);
    let frame = scene.extract(1.0);
    assert_eq!(frame.lights.len(), 1);
    let l = frame.lights[0];
    // -Z turned a quarter about X points straight down; the scale does not lengthen it.
    assert!(l.direction.abs_diff_eq(Vec3::NEG_Y, 1e-6), "{}", l.direction);
    assert!(l.position.abs_diff_eq(Vec3::new(0.0, 10.0, 0.0), 1e-6));
    assert_eq!(l.radiance, Vec3::new(4.0, 2.0, 1.0));
}

#[test]
fn spot_light_outer_cone_is_never_inside_the_inner_one() {
    let (mut scene, ..) = scene();
    let spot =
        Light { kind: LightKind::Spot, inner_cone: 0.6, outer_cone: 0.2, range: 7.0, ..Light::default() };
    scene.spawn_light(spot, Transform::IDENTITY);
    scene.update(0.0);
    let l = scene.extract(1.0).lights[0];
    assert_eq!(l.cos_inner, 0.6f32.cos());
    assert!(l.cos_outer <= l.cos_inner);
    assert_eq!(l.range, 7.0);
}

#[test]
fn first_active_camera_is_placed_by_its_world_transform() {
    let (mut scene, ..) = scene();
    let inactive = CameraComponent { active: false, ..CameraComponent::default() };
    scene.spawn_camera(inactive, Transform::from_translation(Vec3::splat(100.0)));
    let rotation = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let cam = CameraComponent { fov_y: 1.0, near: 0.1, active: true };
    scene.spawn_camera(cam, trs(Vec3::new(1.0, 2.0, 3.0), rotation, Vec3::ONE));
    scene.update(0.0);
    let camera = scene.extract(1.0).camera;
    assert_eq!(camera.eye, Vec3::new(1.0, 2.0, 3.0));
    // Turning -Z a quarter about Y gives -X.
    assert!(camera.forward().abs_diff_eq(Vec3::NEG_X, 1e-6));
    assert!(camera.up.abs_diff_eq(Vec3::Y, 1e-6));
    assert_eq!((camera.fov_y, camera.near), (1.0, 0.1));
}

#[test]
fn scene_without_a_camera_is_framed_and_environment_is_copied() {
    let (mut scene, cube, _) = scene();
    scene.spawn_model(cube, Transform::from_translation(Vec3::new(5.0, 0.0, 0.0)));
    scene.environment.background = Vec3::new(0.1, 0.2, 0.3);
    scene.update(0.0);
    let frame = scene.extract(0.5);
    assert!(frame.camera.target.abs_diff_eq(Vec3::new(5.0, 0.0, 0.0), 1e-5));
    let clip = frame.camera.view_projection(0.5) * Vec3::new(5.5, 0.5, 0.5).extend(1.0);
    // The box's corner is on screen even on a portrait target.
    assert!((clip.x / clip.w).abs() < 1.0 && (clip.y / clip.w).abs() < 1.0);
    assert_eq!(frame.background, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(frame.sky_ambient, scene.environment.sky_ambient);
    assert_eq!(frame.ground_ambient, scene.environment.ground_ambient);
}

// ---- benchmark ----

#[test]
fn bench_reports_a_row_per_thread_count() {
    let bench = bench_transforms(2000, 8, &[1, 2], 3);
    assert_eq!(bench.rows.len(), 2);
    assert_eq!(bench.rows.iter().map(|r| r.threads).collect::<Vec<_>>(), [1, 2]);
    for r in &bench.rows {
        let s = r.spread;
        assert!(0.0 < s.min && s.min <= s.median && s.median <= s.max && r.ms == s.median, "{r:?}");
    }
    // The 2-thread row compares itself with the 1-thread one: a ratio with its range, or noise.
    let table = bench.to_string();
    let two = table.lines().find(|l| l.trim_start().starts_with("2 ")).unwrap_or_else(|| panic!("{table}"));
    assert!(two.contains("x (") || two.contains("within noise"), "{table}");
}

/// `cargo test -p coal-engine --release -- --ignored --nocapture transforms_100k`
#[test]
#[ignore = "benchmark: run in release with --ignored --nocapture"]
fn bench_transforms_100k_depth_8() {
    let bench = bench_transforms(100_000, 8, &[1, 2], DEFAULT_RUNS);
    println!("{bench}");
    if let Some(bytes) = bench.bytes_per_entity {
        assert!(bytes < 256.0, "{bytes} bytes per entity");
    }
}
