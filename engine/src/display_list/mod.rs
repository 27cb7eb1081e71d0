//! Display lists: per pass, the plain-data commands the backend turns into secondary command
//! buffers. Built from the [`FrameScene`] with the pass's frustum culling applied and draws
//! sorted so each pipeline, material and mesh is bound as few times as possible.
//!
//! Culling stays per draw (per entity); what survives is then grouped: consecutive draws that
//! need no bind between them (same mesh, material where the pass binds materials, and winding)
//! become one [`DrawCommand::DrawInstanced`], a range of the list's [`DisplayList::instances`].
//! The backend draws such a group with one instanced draw whose instances read their transforms
//! from a storage buffer, so 10,000 copies of one rock cost one draw call, not 10,000.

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
    /// Depth only through the alpha test of an alpha-masked material (its fenced shadow).
    ShadowMasked,
}

impl PipelineKey {
    /// The pipeline an alpha-masked draw switches to in a list that binds no materials.
    fn masked(self) -> Option<PipelineKey> {
        match self {
            PipelineKey::ShadowDepth | PipelineKey::ShadowMasked => Some(PipelineKey::ShadowMasked),
            PipelineKey::Forward => None,
        }
    }
}

/// One command of a display list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DrawCommand {
    /// Binds a pipeline (and the pass's per-frame resources).
    BindPipeline(PipelineKey),
    /// Binds a material's descriptor set.
    BindMaterial(MaterialId),
    /// Binds a mesh's vertex and index buffers.
    BindMesh(MeshId),
    /// Front faces are clockwise (mirrored transforms) or not.
    SetMirrored(bool),
    /// Draws the bound mesh once for each of `DisplayList::instances[first..first + count]`
    /// (indices into `FrameScene::draws`: world matrix, normal matrix), in that order.
    DrawInstanced {
        /// The group's first entry in the list's instances.
        first: u32,
        /// How many entries (at least 1).
        count: u32,
    },
    /// A full-screen triangle with the bound pipeline.
    DrawFullscreen,
}

impl DrawCommand {
    /// Whether the command is a draw call (one `vkCmdDraw*` when recorded).
    pub fn is_draw(&self) -> bool {
        matches!(self, DrawCommand::DrawInstanced { .. } | DrawCommand::DrawFullscreen)
    }

    /// The instances it draws: `first..first + count` of its list's instances (empty for
    /// anything but an instanced draw).
    pub fn instances(&self) -> Range<usize> {
        match *self {
            DrawCommand::DrawInstanced { first, count } => first as usize..(first + count) as usize,
            _ => 0..0,
        }
    }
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
            DrawCommand::DrawInstanced { .. } | DrawCommand::DrawFullscreen => {}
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

/// Draw calls below which splitting a list costs more (a secondary buffer's begin, end and
/// execute, plus re-binding) than recording it on another thread saves.
pub const MIN_DRAWS_PER_CHUNK: usize = 256;

/// The commands of one pass.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DisplayList {
    /// The pass this list belongs to.
    pub pass: String,
    /// The commands, in order.
    pub commands: Vec<DrawCommand>,
    /// The frame's draws the list draws (an instanced command counts each of its instances;
    /// a full-screen triangle counts one).
    pub draws: usize,
    /// The draw calls it records: instanced groups and full-screen triangles.
    pub draw_calls: usize,
    /// Draws of the frame the pass's frustum culled.
    pub culled: usize,
    /// Indices into `FrameScene::draws`, in drawing order; each [`DrawCommand::DrawInstanced`]
    /// draws a range of them.
    pub instances: Vec<u32>,
    /// Parameters of a post-processing step (e.g. a blur's direction and width).
    pub params: [f32; 4],
}

/// Builds a list's commands draw by draw, binding only what changes and, with `instancing`,
/// extending the last instanced draw when a draw needs no bind of its own.
struct ListBuilder {
    commands: Vec<DrawCommand>,
    instances: Vec<u32>,
    state: BoundState,
    materials: bool,
    instancing: bool,
    draw_calls: usize,
}

impl ListBuilder {
    fn new(pipeline: PipelineKey, capacity: usize, materials: bool, instancing: bool) -> ListBuilder {
        let mut commands = Vec::with_capacity(if instancing { 8 } else { capacity + 8 });
        commands.push(DrawCommand::BindPipeline(pipeline));
        ListBuilder {
            commands,
            instances: Vec::with_capacity(capacity),
            state: BoundState { pipeline: Some(pipeline), ..BoundState::default() },
            materials,
            instancing,
            draw_calls: 0,
        }
    }

    /// Appends draw `index` of the frame, `d`.
    fn push(&mut self, index: u32, d: &DrawItem) {
        // A list that binds no materials still binds a masked one, with its pipeline.
        let masked = masked_pipeline(self.materials, self.state.pipeline, d);
        let wanted = [
            masked.filter(|&p| self.state.pipeline != Some(p)).map(DrawCommand::BindPipeline),
            ((self.materials || masked.is_some()) && self.state.material != Some(d.material))
                .then_some(DrawCommand::BindMaterial(d.material)),
            (self.state.mesh != Some(d.mesh)).then_some(DrawCommand::BindMesh(d.mesh)),
            (self.state.mirrored != Some(d.mirrored())).then_some(DrawCommand::SetMirrored(d.mirrored())),
        ];
        let binds = wanted.iter().flatten().count();
        // No bind since the last draw: this draw is one more instance of the same group.
        if let (0, true, Some(DrawCommand::DrawInstanced { count, .. })) =
            (binds, self.instancing, self.commands.last_mut())
        {
            *count += 1;
        } else {
            for c in wanted.into_iter().flatten() {
                self.state.apply(&c);
                self.commands.push(c);
            }
            let first = self.instances.len() as u32;
            self.commands.push(DrawCommand::DrawInstanced { first, count: 1 });
            self.draw_calls += 1;
        }
        self.instances.push(index);
    }

    fn finish(self, pass: String, culled: usize) -> DisplayList {
        DisplayList {
            pass,
            commands: self.commands,
            draws: self.instances.len(),
            draw_calls: self.draw_calls,
            culled,
            instances: self.instances,
            params: [0.0; 4],
        }
    }
}

/// The pipeline draw `d` switches to in a list of `pipeline` that binds no materials of its own
/// (`materials` false): the masked variant, when `d` is alpha-masked and `pipeline` has one.
fn masked_pipeline(materials: bool, pipeline: Option<PipelineKey>, d: &DrawItem) -> Option<PipelineKey> {
    (!materials && d.alpha_masked).then(|| pipeline.and_then(PipelineKey::masked)).flatten()
}

impl DisplayList {
    /// The draws of `frame` that pass `include` and intersect `frustum`, with `pipeline`, sorted
    /// by material (when `materials`, else alpha-masked draws last by material, through
    /// `pipeline`'s masked variant) then mesh, then winding, binding each only when it changes;
    /// with `instancing`, each run of draws sharing all three is one instanced draw.
    pub fn geometry(
        pass: impl Into<String>,
        pipeline: PipelineKey,
        frame: &FrameScene,
        frustum: &Frustum,
        materials: bool,
        instancing: bool,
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
            // Alpha-masked draws of a list that binds no materials go last, by material: one
            // switch to the masked pipeline, then one bind per material.
            let masked = masked_pipeline(materials, Some(pipeline), d).is_some();
            (masked, if materials || masked { d.material.0 } else { 0 }, d.mesh, d.mirrored(), *i)
        };
        order.sort_unstable_by_key(key);
        let mut list = ListBuilder::new(pipeline, order.len(), materials, instancing);
        for &i in &order {
            list.push(i, &frame.draws[i as usize]);
        }
        list.finish(pass.into(), culled)
    }

    /// The draws of `frame` that pass `include` and `frustum`, farthest from `eye` first (by
    /// their bounds' centres), so blending composites them back to front. Binds change per draw
    /// as the order demands; the order is the point, not the number of binds. With `instancing`
    /// only draws that are neighbours in that order share an instanced draw: its instances are
    /// drawn in order, so the blending order stays back to front.
    pub fn back_to_front(
        pass: impl Into<String>,
        pipeline: PipelineKey,
        frame: &FrameScene,
        frustum: &Frustum,
        eye: glam::Vec3,
        instancing: bool,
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
        let mut list = ListBuilder::new(pipeline, order.len(), true, instancing);
        for &(_, i) in &order {
            list.push(i, &frame.draws[i as usize]);
        }
        list.finish(pass.into(), culled)
    }

    /// A single full-screen triangle with `pipeline` (post-processing steps).
    pub fn fullscreen(pass: impl Into<String>, pipeline: PipelineKey) -> DisplayList {
        DisplayList {
            pass: pass.into(),
            commands: vec![DrawCommand::BindPipeline(pipeline), DrawCommand::DrawFullscreen],
            draws: 1,
            draw_calls: 1,
            ..DisplayList::default()
        }
    }

    /// How many chunks to record this list in with `workers` threads: one per
    /// [`MIN_DRAWS_PER_CHUNK`] draw calls, never more than the workers can record at once.
    /// Recording costs per draw call, whatever its instance count, so calls are what is shared.
    pub fn chunk_count(&self, workers: usize) -> usize {
        (self.draw_calls / MIN_DRAWS_PER_CHUNK).clamp(1, workers.max(1))
    }

    /// Splits the list into `count` chunks of about equal numbers of draw calls, each with the
    /// state the commands before it left bound, so the chunks can be recorded independently.
    /// An instanced draw is one command, so a chunk boundary never splits its group: cutting
    /// one would add a draw call and a secondary without saving any recording.
    pub fn chunks(&self, count: usize) -> Vec<Chunk> {
        let count = count.clamp(1, self.draw_calls.max(1));
        let mut chunks = Vec::with_capacity(count);
        let (mut state, mut start_state) = (BoundState::default(), BoundState::default());
        let (mut start, mut draws) = (0, 0);
        for (i, c) in self.commands.iter().enumerate() {
            // Chunk k ends after draw call (k + 1) * calls / count: sizes differ by one at most.
            // Cut right after a chunk's last draw, before the binds that lead up to the next
            // draw, so a chunk never ends with state only the next one needs.
            let end = (chunks.len() + 1) * self.draw_calls / count;
            if draws >= end && chunks.len() + 1 < count {
                chunks.push(Chunk { commands: start..i, initial: start_state });
                start = i;
                start_state = state;
            }
            state.apply(c);
            if c.is_draw() {
                draws += 1;
            }
        }
        chunks.push(Chunk { commands: start..self.commands.len(), initial: start_state });
        chunks
    }
}

#[cfg(test)]
mod tests;
