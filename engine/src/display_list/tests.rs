use super::*;
use crate::camera::Camera;
use crate::math::Aabb;
use glam::{Mat4, Vec3};

/// A frame of unit boxes: (material, mesh, position) each.
fn frame(draws: Vec<(u32, u32, Vec3)>) -> FrameScene {
    let transforms =
        draws.into_iter().map(|(material, mesh, at)| (material, mesh, Mat4::from_translation(at)));
    frame_with(transforms.collect())
}

/// A frame of unit boxes: (material, mesh, object-to-world) each.
fn frame_with(draws: Vec<(u32, u32, Mat4)>) -> FrameScene {
    FrameScene {
        camera: Camera {
            eye: Vec3::new(0.0, 0.0, 10.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 1.0,
            near: 0.1,
            orthographic: false,
        },
        lights: Vec::new(),
        sky_ambient: Vec3::ZERO,
        ground_ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        skybox: false,
        draws: draws
            .into_iter()
            .map(|(material, mesh, world)| {
                let at = world.w_axis.truncate();
                DrawItem {
                    mesh: MeshId(mesh),
                    material: MaterialId(material),
                    world,
                    world_aabb: Aabb::new(at - Vec3::splat(0.5), at + Vec3::splat(0.5)),
                    casts_shadows: true,
                    receives_shadows: true,
                    transparent: false,
                    emission_target: false,
                    alpha_masked: false,
                    entity: None,
                }
            })
            .collect(),
    }
}

fn camera_frustum(f: &FrameScene) -> Frustum {
    Frustum::from_clip(&f.camera.view_projection(1.0))
}

fn forward(f: &FrameScene, instancing: bool) -> DisplayList {
    DisplayList::geometry("forward", PipelineKey::Forward, f, &camera_frustum(f), true, instancing, |_| true)
}

fn count(list: &DisplayList, pred: impl Fn(&DrawCommand) -> bool) -> usize {
    list.commands.iter().filter(|c| pred(c)).count()
}

/// Each draw call of `list` with the frame draws it draws, in order.
fn groups(list: &DisplayList) -> Vec<Vec<u32>> {
    (list.commands.iter())
        .filter(|c| matches!(c, DrawCommand::DrawInstanced { .. }))
        .map(|c| list.instances[c.instances()].to_vec())
        .collect()
}

#[test]
fn draws_are_sorted_so_each_material_and_mesh_binds_once() {
    let f = frame(vec![
        (1, 0, Vec3::ZERO),
        (0, 1, Vec3::X),
        (1, 1, Vec3::Y),
        (0, 0, Vec3::NEG_X),
        (1, 0, Vec3::Z),
    ]);
    for instancing in [false, true] {
        let list = forward(&f, instancing);
        assert_eq!(list.draws, 5);
        assert_eq!(count(&list, |c| matches!(c, DrawCommand::BindMaterial(_))), 2);
        // Two meshes under each of the two materials.
        assert_eq!(count(&list, |c| matches!(c, DrawCommand::BindMesh(_))), 4);
        assert_eq!(count(&list, |c| matches!(c, DrawCommand::BindPipeline(_))), 1);
    }
}

#[test]
fn draws_outside_the_frustum_never_enter_the_list() {
    let f = frame(vec![
        (0, 0, Vec3::ZERO),
        (0, 0, Vec3::new(0.0, 0.0, 20.0)),
        (0, 0, Vec3::new(100.0, 0.0, 0.0)),
    ]);
    let list = forward(&f, true);
    assert_eq!((list.draws, list.culled, list.instances.clone()), (1, 2, vec![0]));
}

#[test]
fn copies_of_one_mesh_and_material_are_one_instanced_draw() {
    const N: usize = 10_000;
    let f = frame(
        (0..N)
            .map(|i| (0, 0, Vec3::new((i % 100) as f32 * 0.05 - 2.5, (i / 100) as f32 * 0.05 - 2.5, 0.0)))
            .collect(),
    );
    let list = forward(&f, true);
    assert_eq!((list.draws, list.draw_calls), (N, 1));
    assert_eq!(groups(&list), [(0..N as u32).collect::<Vec<_>>()], "every copy, in draw order");
    assert_eq!(list.chunk_count(8), 1, "one draw call is one chunk");
    // Without instancing the same list records a call per copy.
    let flat = forward(&f, false);
    assert_eq!((flat.draws, flat.draw_calls, flat.instances.len()), (N, N, N));
    assert!(groups(&flat).iter().all(|g| g.len() == 1));
}

#[test]
fn groups_split_where_material_mesh_or_winding_changes() {
    let mirror = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    let at = |x: f32| Mat4::from_translation(Vec3::new(x, 0.0, 0.0));
    let f = frame_with(vec![
        (0, 0, at(0.0)),          // 0
        (1, 0, at(0.1)),          // 1: another material
        (0, 1, at(0.2)),          // 2: another mesh
        (0, 0, at(0.3) * mirror), // 3: mirrored
        (0, 0, at(0.4)),          // 4
        (1, 0, at(0.5)),          // 5
        (0, 0, at(0.6) * mirror), // 6
    ]);
    let list = forward(&f, true);
    // Sorted by material, mesh, winding, then draw index.
    assert_eq!(groups(&list), [vec![0, 4], vec![3, 6], vec![2], vec![1, 5]]);
    assert_eq!((list.draws, list.draw_calls), (7, 4));
    // The ranges tile the instances in order.
    let ranges: Vec<_> = list.commands.iter().map(DrawCommand::instances).filter(|r| !r.is_empty()).collect();
    assert_eq!(ranges, [0..2, 2..4, 4..5, 5..7]);
    // The mirrored group is drawn with the winding flipped, and only it.
    let windings: Vec<bool> = (list.commands.iter())
        .filter_map(|c| match c {
            DrawCommand::SetMirrored(m) => Some(*m),
            _ => None,
        })
        .collect();
    assert_eq!(windings, [false, true, false]);
}

#[test]
fn depth_only_lists_bind_no_materials_and_group_across_them() {
    let f = frame(vec![(0, 0, Vec3::ZERO), (1, 0, Vec3::X), (2, 0, Vec3::Y)]);
    let list = DisplayList::geometry(
        "shadow",
        PipelineKey::ShadowDepth,
        &f,
        &camera_frustum(&f),
        false,
        true,
        |d| d.casts_shadows,
    );
    assert_eq!(count(&list, |c| matches!(c, DrawCommand::BindMaterial(_))), 0);
    assert_eq!(count(&list, |c| matches!(c, DrawCommand::BindMesh(_))), 1);
    assert_eq!(groups(&list), [vec![0, 1, 2]]);
}

#[test]
fn masked_casters_go_last_in_a_depth_list_through_the_masked_pipeline_with_their_material() {
    // Material 0 twice and material 1 (both meshes 0), then a masked draw of material 2 and one
    // of material 3, all casting shadows.
    let mut f = frame(vec![
        (0, 0, Vec3::ZERO),
        (1, 0, Vec3::X),
        (2, 0, Vec3::Y),
        (3, 0, Vec3::NEG_X),
        (0, 0, Vec3::Z),
    ]);
    f.draws[2].alpha_masked = true;
    f.draws[3].alpha_masked = true;
    let list = DisplayList::geometry(
        "shadow",
        PipelineKey::ShadowDepth,
        &f,
        &camera_frustum(&f),
        false,
        true,
        |d| d.casts_shadows,
    );
    let binds: Vec<DrawCommand> =
        list.commands.iter().copied().filter(|c| !matches!(c, DrawCommand::DrawInstanced { .. })).collect();
    assert_eq!(
        binds,
        [
            DrawCommand::BindPipeline(PipelineKey::ShadowDepth),
            DrawCommand::BindMesh(MeshId(0)),
            DrawCommand::SetMirrored(false),
            DrawCommand::BindPipeline(PipelineKey::ShadowMasked),
            DrawCommand::BindMaterial(MaterialId(2)),
            DrawCommand::BindMaterial(MaterialId(3)),
        ]
    );
    // The opaque casters still share one call across their materials; each masked one is its own.
    assert_eq!(groups(&list), [vec![0, 1, 4], vec![2], vec![3]]);
    // A list that binds materials anyway (the camera's) keeps one pipeline.
    let camera = forward(&f, true);
    assert_eq!(count(&camera, |c| matches!(c, DrawCommand::BindPipeline(_))), 1);
}

#[test]
fn transparent_lists_group_only_neighbours_and_stay_back_to_front() {
    // Material 0 at z = -3, -2 and 2, material 1 at z = 0 between them: from z = 10 the order is
    // 0, 1 (material 0), 2 (material 1), 3 (material 0 again).
    let f = frame(vec![
        (0, 0, Vec3::new(0.0, 0.0, -3.0)),
        (0, 0, Vec3::new(0.0, 0.0, -2.0)),
        (1, 0, Vec3::new(0.0, 0.0, 0.0)),
        (0, 0, Vec3::new(0.0, 0.0, 2.0)),
    ]);
    let eye = f.camera.eye;
    let list = |instancing| {
        DisplayList::back_to_front(
            "t",
            PipelineKey::Forward,
            &f,
            &camera_frustum(&f),
            eye,
            instancing,
            |_| true,
        )
    };
    let grouped = list(true);
    assert_eq!(
        groups(&grouped),
        [vec![0, 1], vec![2], vec![3]],
        "the far pair shares a draw, not the near one"
    );
    assert_eq!(grouped.instances, list(false).instances, "grouping keeps the order");
    assert_eq!(list(false).draw_calls, 4);
}

#[test]
fn chunks_cover_every_command_once_and_carry_the_bound_state() {
    let draws = (0..1000)
        .map(|i| ((i % 7) as u32, (i % 3) as u32, Vec3::new((i % 10) as f32 * 0.1, 0.0, 0.0)))
        .collect();
    let f = frame(draws);
    let list = forward(&f, false);
    for n in [1, 2, 3, 8] {
        let chunks = list.chunks(n);
        assert_eq!(chunks.len(), n);
        assert_eq!(chunks[0].commands.start, 0);
        assert_eq!(chunks.last().unwrap().commands.end, list.commands.len());
        for pair in chunks.windows(2) {
            assert_eq!(pair[0].commands.end, pair[1].commands.start);
        }
        // Replaying up to each chunk's start reproduces its initial state.
        for chunk in &chunks {
            let mut state = BoundState::default();
            list.commands[..chunk.commands.start].iter().for_each(|c| state.apply(c));
            assert_eq!(state, chunk.initial);
            // Every chunk after the first starts with a pipeline already known.
            assert!(chunk.initial.pipeline.is_some() || chunk.commands.start == 0);
        }
        let per: Vec<usize> = chunks
            .iter()
            .map(|c| list.commands[c.commands.clone()].iter().map(|c| c.instances().len()).sum())
            .collect();
        assert_eq!(per.iter().sum::<usize>(), 1000);
        assert!(per.iter().max().unwrap() - per.iter().min().unwrap() <= 1000 / n, "{per:?}");
    }
}

#[test]
fn chunks_share_out_draw_calls_and_never_split_an_instance_group() {
    // 21 groups (7 materials x 3 meshes) of about 48 instances each.
    let draws = (0..1000)
        .map(|i| ((i % 7) as u32, (i % 3) as u32, Vec3::new((i % 10) as f32 * 0.1, 0.0, 0.0)))
        .collect();
    let f = frame(draws);
    let list = forward(&f, true);
    assert_eq!((list.draws, list.draw_calls), (1000, 21));
    for n in [1, 2, 3, 8] {
        let chunks = list.chunks(n);
        assert_eq!(chunks.len(), n);
        // Each group lies whole in one chunk: the chunks' instances add up to the list's, and
        // each chunk's calls draw contiguous, disjoint ranges.
        let mut next = 0;
        for chunk in &chunks {
            for c in &list.commands[chunk.commands.clone()] {
                let range = c.instances();
                if !range.is_empty() {
                    assert_eq!(range.start, next, "ranges tile the instances in order");
                    next = range.end;
                }
            }
        }
        assert_eq!(next, 1000);
        let calls: Vec<usize> = chunks
            .iter()
            .map(|c| list.commands[c.commands.clone()].iter().filter(|c| c.is_draw()).count())
            .collect();
        assert!(calls.iter().max().unwrap() - calls.iter().min().unwrap() <= 1, "{calls:?}");
    }
}

#[test]
fn chunk_count_grows_with_the_draw_calls_but_not_past_the_workers() {
    let f = frame(vec![(0, 0, Vec3::ZERO); 10]);
    assert_eq!(forward(&f, false).chunk_count(2), 1);
    let big = DisplayList { draw_calls: 100_000, ..DisplayList::default() };
    assert_eq!(big.chunk_count(2), 2);
    assert_eq!(big.chunk_count(8), 8);
    assert_eq!(DisplayList { draw_calls: 600, ..DisplayList::default() }.chunk_count(8), 2);
    // Many instances in few calls are one chunk.
    assert_eq!(DisplayList { draws: 100_000, draw_calls: 1, ..DisplayList::default() }.chunk_count(8), 1);
}
