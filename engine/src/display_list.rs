//! Display lists: per pass, the plain-data commands the backend turns into secondary command
//! buffers. Built from the [`FrameScene`] with the pass's frustum culling applied and draws
//! sorted so each pipeline, material and mesh is bound as few times as possible.

use crate::frame::{DrawItem, FrameScene, MaterialId, MeshId};
use crate::frustum::Frustum;
use std::ops::Range;

/// The pipeline a draw needs; the backend owns the Vulkan pipeline behind each key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PipelineKey {
    /// Lit forward shading.
    Forward,
    /// Depth only, into a shadow map.
    ShadowDepth,
}

/// One command of a display list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawCommand {
    /// Binds a pipeline (and the pass's per-frame resources).
    BindPipeline(PipelineKey),
    /// Binds a material's descriptor set.
    BindMaterial(MaterialId),
    /// Binds a mesh's vertex and index buffers.
    BindMesh(MeshId),
    /// Front faces are clockwise (mirrored transforms) or not.
    SetMirrored(bool),
    /// Draws `FrameScene::draws[draw]` with the bound mesh.
    DrawMesh {
        /// Index into the frame's draws: world matrix, normal matrix.
        draw: u32,
    },
    /// A full-screen triangle with the bound pipeline.
    DrawFullscreen,
}

/// The state bound at some point of a list, so a chunk recorded on its own can restore it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoundState {
    /// Last pipeline bound.
    pub pipeline: Option<PipelineKey>,
    /// Last material bound.
    pub material: Option<MaterialId>,
    /// Last mesh bound.
    pub mesh: Option<MeshId>,
    /// Last winding set.
    pub mirrored: Option<bool>,
}

impl BoundState {
    fn apply(&mut self, command: &DrawCommand) {
        match *command {
            DrawCommand::BindPipeline(p) => self.pipeline = Some(p),
            DrawCommand::BindMaterial(m) => self.material = Some(m),
            DrawCommand::BindMesh(m) => self.mesh = Some(m),
            DrawCommand::SetMirrored(m) => self.mirrored = Some(m),
            DrawCommand::DrawMesh { .. } | DrawCommand::DrawFullscreen => {}
        }
    }
}

/// A slice of a list recorded into one secondary command buffer, with the state to bind first.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chunk {
    /// Commands of the list in this chunk.
    pub commands: Range<usize>,
    /// What the commands before the chunk left bound.
    pub initial: BoundState,
}

/// Draws below which splitting a list costs more (a secondary buffer's begin, end and
/// execute, plus re-binding) than recording it on another thread saves.
pub const MIN_DRAWS_PER_CHUNK: usize = 256;

/// The commands of one pass.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DisplayList {
    /// The pass this list belongs to.
    pub pass: String,
    /// The commands, in order.
    pub commands: Vec<DrawCommand>,
    /// Number of draw commands.
    pub draws: usize,
    /// Draws of the frame the pass's frustum culled.
    pub culled: usize,
    /// Parameters of a post-processing step (e.g. a blur's direction and width).
    pub params: [f32; 4],
}

impl DisplayList {
    /// The draws of `frame` that pass `include` and intersect `frustum`, with `pipeline`, sorted
    /// by material (when `materials`) then mesh, then winding, binding each only when it changes.
    pub fn geometry(
        pass: impl Into<String>,
        pipeline: PipelineKey,
        frame: &FrameScene,
        frustum: &Frustum,
        materials: bool,
        include: impl Fn(&DrawItem) -> bool,
    ) -> DisplayList {
        let mut culled = 0;
        let mut order: Vec<u32> = Vec::with_capacity(frame.draws.len());
        for (i, d) in frame.draws.iter().enumerate() {
            if !include(d) {
                continue;
            }
            if frustum.intersects(&d.world_aabb) {
                order.push(i as u32);
            } else {
                culled += 1;
            }
        }
        let key = |i: &u32| {
            let d = &frame.draws[*i as usize];
            (if materials { d.material.0 } else { 0 }, d.mesh, d.mirrored(), *i)
        };
        order.sort_unstable_by_key(key);
        let mut commands = Vec::with_capacity(order.len() + 8);
        commands.push(DrawCommand::BindPipeline(pipeline));
        let mut state = BoundState { pipeline: Some(pipeline), ..BoundState::default() };
        for i in &order {
            let d = &frame.draws[*i as usize];
            let wanted = [
                (materials && state.material != Some(d.material))
                    .then_some(DrawCommand::BindMaterial(d.material)),
                (state.mesh != Some(d.mesh)).then_some(DrawCommand::BindMesh(d.mesh)),
                (state.mirrored != Some(d.mirrored())).then_some(DrawCommand::SetMirrored(d.mirrored())),
            ];
            for c in wanted.into_iter().flatten() {
                state.apply(&c);
                commands.push(c);
            }
            commands.push(DrawCommand::DrawMesh { draw: *i });
        }
        DisplayList { pass: pass.into(), commands, draws: order.len(), culled, params: [0.0; 4] }
    }

    /// The draws of `frame` that pass `include` and `frustum`, farthest from `eye` first (by
    /// their bounds' centres), so blending composites them back to front. Binds change per draw
    /// as the order demands; the order is the point, not the number of binds.
    pub fn back_to_front(
        pass: impl Into<String>,
        pipeline: PipelineKey,
        frame: &FrameScene,
        frustum: &Frustum,
        eye: glam::Vec3,
        include: impl Fn(&DrawItem) -> bool,
    ) -> DisplayList {
        let mut culled = 0;
        let mut order: Vec<(f32, u32)> = Vec::new();
        for (i, d) in frame.draws.iter().enumerate().filter(|(_, d)| include(d)) {
            if frustum.intersects(&d.world_aabb) {
                let distance = d.world_aabb.center().distance_squared(eye);
                // Non-finite distances (degenerate bounds) sort first, as if far away.
                order.push((if distance.is_finite() { distance } else { f32::MAX }, i as u32));
            } else {
                culled += 1;
            }
        }
        order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut commands = Vec::with_capacity(order.len() * 2 + 1);
        commands.push(DrawCommand::BindPipeline(pipeline));
        let mut state = BoundState { pipeline: Some(pipeline), ..BoundState::default() };
        for &(_, i) in &order {
            let d = &frame.draws[i as usize];
            let wanted = [
                (state.material != Some(d.material)).then_some(DrawCommand::BindMaterial(d.material)),
                (state.mesh != Some(d.mesh)).then_some(DrawCommand::BindMesh(d.mesh)),
                (state.mirrored != Some(d.mirrored())).then_some(DrawCommand::SetMirrored(d.mirrored())),
            ];
            for c in wanted.into_iter().flatten() {
                state.apply(&c);
                commands.push(c);
            }
            commands.push(DrawCommand::DrawMesh { draw: i });
        }
        DisplayList { pass: pass.into(), commands, draws: order.len(), culled, params: [0.0; 4] }
    }

    /// A single full-screen triangle with `pipeline` (post-processing steps).
    pub fn fullscreen(pass: impl Into<String>, pipeline: PipelineKey) -> DisplayList {
        DisplayList {
            pass: pass.into(),
            commands: vec![DrawCommand::BindPipeline(pipeline), DrawCommand::DrawFullscreen],
            draws: 1,
            culled: 0,
            params: [0.0; 4],
        }
    }

    /// How many chunks to record this list in with `workers` threads: one per
    /// [`MIN_DRAWS_PER_CHUNK`] draws, never more than the workers can record at once.
    pub fn chunk_count(&self, workers: usize) -> usize {
        (self.draws / MIN_DRAWS_PER_CHUNK).clamp(1, workers.max(1))
    }

    /// Splits the list into `count` chunks of about equal draw counts, each with the state the
    /// commands before it left bound, so the chunks can be recorded independently.
    pub fn chunks(&self, count: usize) -> Vec<Chunk> {
        let count = count.clamp(1, self.draws.max(1));
        let per_chunk = self.draws.div_ceil(count).max(1);
        let mut chunks = Vec::with_capacity(count);
        let (mut state, mut start_state) = (BoundState::default(), BoundState::default());
        let (mut start, mut draws) = (0, 0);
        for (i, c) in self.commands.iter().enumerate() {
            // Cut right after a chunk's last draw, before the binds that lead up to the next
            // draw, so a chunk never ends with state only the next one needs.
            if draws >= per_chunk && chunks.len() + 1 < count {
                chunks.push(Chunk { commands: start..i, initial: start_state });
                start = i;
                start_state = state;
                draws = 0;
            }
            state.apply(c);
            if matches!(c, DrawCommand::DrawMesh { .. } | DrawCommand::DrawFullscreen) {
                draws += 1;
            }
        }
        chunks.push(Chunk { commands: start..self.commands.len(), initial: start_state });
        chunks
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::math::Aabb;
    use glam::{Mat4, Vec3};

    fn frame(draws: Vec<(u32, u32, Vec3)>) -> FrameScene {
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
                .map(|(material, mesh, at)| DrawItem {
                    mesh: MeshId(mesh),
                    material: MaterialId(material),
                    world: Mat4::from_translation(at),
                    world_aabb: Aabb::new(at - Vec3::splat(0.5), at + Vec3::splat(0.5)),
                    casts_shadows: true,
                    receives_shadows: true,
                    transparent: false,
                    emission_target: false,
                    entity: None,
                })
                .collect(),
        }
    }

    fn camera_frustum(f: &FrameScene) -> Frustum {
        Frustum::from_clip(&f.camera.view_projection(1.0))
    }

    fn count(list: &DisplayList, pred: impl Fn(&DrawCommand) -> bool) -> usize {
        list.commands.iter().filter(|c| pred(c)).count()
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
        let list =
            DisplayList::geometry("forward", PipelineKey::Forward, &f, &camera_frustum(&f), true, |_| true);
        assert_eq!(list.draws, 5);
        assert_eq!(count(&list, |c| matches!(c, DrawCommand::BindMaterial(_))), 2);
        // Two meshes under each of the two materials.
        assert_eq!(count(&list, |c| matches!(c, DrawCommand::BindMesh(_))), 4);
        assert_eq!(count(&list, |c| matches!(c, DrawCommand::BindPipeline(_))), 1);
    }

    #[test]
    fn draws_outside_the_frustum_never_enter_the_list() {
        let f = frame(vec![
            (0, 0, Vec3::ZERO),
            (0, 0, Vec3::new(0.0, 0.0, 20.0)),
            (0, 0, Vec3::new(100.0, 0.0, 0.0)),
        ]);
        let list =
            DisplayList::geometry("forward", PipelineKey::Forward, &f, &camera_frustum(&f), true, |_| true);
        assert_eq!((list.draws, list.culled), (1, 2));
    }

    #[test]
    fn depth_only_lists_bind_no_materials() {
        let f = frame(vec![(0, 0, Vec3::ZERO), (1, 0, Vec3::X)]);
        let list =
            DisplayList::geometry("shadow", PipelineKey::ShadowDepth, &f, &camera_frustum(&f), false, |d| {
                d.casts_shadows
            });
        assert_eq!(count(&list, |c| matches!(c, DrawCommand::BindMaterial(_))), 0);
        assert_eq!(count(&list, |c| matches!(c, DrawCommand::BindMesh(_))), 1);
    }

    #[test]
    fn chunks_cover_every_command_once_and_carry_the_bound_state() {
        let draws = (0..1000)
            .map(|i| ((i % 7) as u32, (i % 3) as u32, Vec3::new((i % 10) as f32 * 0.1, 0.0, 0.0)))
            .collect();
        let f = frame(draws);
        let list =
            DisplayList::geometry("forward", PipelineKey::Forward, &f, &camera_frustum(&f), true, |_| true);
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
                .map(|c| {
                    list.commands[c.commands.clone()]
                        .iter()
                        .filter(|c| matches!(c, DrawCommand::DrawMesh { .. }))
                        .count()
                })
                .collect();
            assert_eq!(per.iter().sum::<usize>(), 1000);
            assert!(per.iter().max().unwrap() - per.iter().min().unwrap() <= 1000 / n, "{per:?}");
        }
    }

    #[test]
    fn chunk_count_grows_with_the_list_but_not_past_the_workers() {
        let f = frame(vec![(0, 0, Vec3::ZERO); 10]);
        let small = DisplayList::geometry("p", PipelineKey::Forward, &f, &camera_frustum(&f), true, |_| true);
        assert_eq!(small.chunk_count(2), 1);
        let big = DisplayList { draws: 100_000, ..DisplayList::default() };
        assert_eq!(big.chunk_count(2), 2);
        assert_eq!(big.chunk_count(8), 8);
        assert_eq!(DisplayList { draws: 600, ..DisplayList::default() }.chunk_count(8), 2);
    }
}
