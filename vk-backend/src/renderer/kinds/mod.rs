//! The frame's passes, one file each, listed once in [`PASSES`] in the order they are
//! declared.
//!
//! A pass declares what it reads and writes into the frame's graph ([`FramePass::declare`]:
//! GPU-free, so `coal graph` and the planner's tests need no device), prepares its graph passes
//! on the main thread before any recording (pipelines, descriptor sets, constants:
//! [`Prepared`]) and records each into the command buffer the executor hands it. The compiled
//! graph decides which ([`recording`]): a graphics pass with attachments gets a secondary on a
//! worker (one per display-list chunk when its kind says it is `chunked`), compute and transfer
//! passes the frame's primary. Barriers, attachments and their load and store operations come
//! from the graph too: a pass never transitions an image (one exception: the scene upload pass's
//! mip blits move single levels between transfer layouts inside the pass, and hand every level
//! back as the graph left it, see `record_mip_blits`).
//!
//! A graph pass is run by the entry whose [`FramePass::kinds`] lists its kind: the kind is a
//! static in the entry's file ([`PassDef`]), so kinds are typed and never matched by name.

mod bloom;
mod clusters;
mod deferred;
mod finite;
mod geometry;
mod grayscale;
mod grid;
mod output;
mod post;
mod shadow;
#[cfg(test)]
pub(super) mod tests;
mod transfer;
mod ui;
mod uploads;

pub use bloom::{BLOOM_BRIGHT, BLOOM_DOWN, BLOOM_UP};
pub use clusters::LIGHT_CULL;
pub use deferred::{LIGHTING, SKYBOX};
pub use finite::FINITE_CHECK;
pub use geometry::{FORWARD, GBUFFER, TRANSPARENT};
pub use grayscale::GRAYSCALE;
pub use output::{PRESENT, READBACK};
pub use post::{BLUR, TONEMAP};
pub(super) use shadow::shadow_face;
pub use shadow::SHADOW;
pub use transfer::{CLEAR_BUFFER, COPY_TO_BUFFER};
pub use ui::{UI, UI_UPLOAD};
pub use uploads::{SCENE_RESIDENT, SCENE_UPLOAD};

use super::record::{has_attachments, FrameImage, Recorder};
use super::ui::FrameUi;
use super::Renderer;
use crate::error::VkResult;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::frame::FrameScene;
use coal_engine::graph::{CompiledPass, GraphError, PassDef, PassKind, PassType, ResourceId};
use coal_engine::plan::{FramePlan, OutputDesc, Planner};
use coal_engine::profile::Profiler;
use coal_engine::settings::RenderSettings;
use std::collections::HashMap;

/// Every pass a frame can hold, in the order they are declared (and so run): adding a pass is
/// a new file and a line here.
static PASSES: &[&dyn FramePass] = &[
    &uploads::SceneUploads,
    &finite::FiniteChecks,
    &clusters::LightCulling,
    &shadow::ShadowMaps,
    &geometry::Forward,
    &geometry::GBuffer,
    &deferred::Lighting,
    &deferred::Sky,
    &geometry::Transparent,
    &bloom::Bloom,
    &post::Blur,
    &grayscale::Grayscale,
    &grid::Grid,
    &post::Tonemap,
    &output::Readback,
    &output::Present,
    &ui::UiUpload,
    &ui::UiDraw,
    &transfer::ClearBuffer,
    &transfer::CopyToBuffer,
];

/// Plans `frame` with the frame's passes ([`PASSES`]): the graph of the passes the scene calls
/// for, compiled, and their display lists; no device needed.
pub fn plan_frame(
    frame: &FrameScene,
    settings: &RenderSettings,
    output: OutputDesc,
) -> Result<FramePlan, GraphError> {
    plan_frame_profiled(frame, settings, output, &Profiler::new())
}

/// [`plan_frame`], with spans for building the graph and each display list in `profiler`.
pub fn plan_frame_profiled(
    frame: &FrameScene,
    settings: &RenderSettings,
    output: OutputDesc,
    profiler: &Profiler,
) -> Result<FramePlan, GraphError> {
    coal_engine::plan::plan_frame(frame, settings, output, profiler, |p| {
        for pass in PASSES {
            pass.declare(p);
        }
    })
}

/// Where a pass is recorded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Recording {
    /// Secondaries on the workers, one per chunk of the pass's display list (a kind whose lists
    /// are long: the scene's draws).
    Chunked,
    /// One secondary on a worker (a full-screen or UI pass).
    Secondary,
    /// The frame's primary, outside any rendering scope (compute and transfer).
    Inline,
    /// No commands: the graph's barriers are the whole pass (a present).
    Nothing,
}

/// Where the compiled graph puts `pass`: from its pass type and whether it renders.
pub(super) fn recording(pass: &CompiledPass) -> Recording {
    match pass.pass_type {
        PassType::Compute | PassType::Transfer => Recording::Inline,
        PassType::Graphics if !has_attachments(pass) => Recording::Nothing,
        PassType::Graphics if kind_of(&pass.kind).chunked() => Recording::Chunked,
        PassType::Graphics => Recording::Secondary,
    }
}

/// What a pass needs to record, made on the main thread before the workers start.
#[derive(Default)]
pub(super) struct Prepared {
    /// Its pipeline.
    pub(super) pipeline: Option<vk::Pipeline>,
    /// Its descriptor sets, in the order the kind binds them (`None`: nothing to bind there).
    pub(super) sets: Vec<Option<vk::DescriptorSet>>,
    /// Push-constant bytes.
    pub(super) constants: Vec<u8>,
}

/// This frame's state every kind's preparation reads.
pub(super) struct PrepareFrame<'a> {
    /// The slot whose descriptor pool the sets come from.
    pub(super) slot: usize,
    pub(super) plan: &'a FramePlan,
    pub(super) images: &'a HashMap<ResourceId, FrameImage>,
    /// Set 0 of the lit passes: uniforms, shadow maps, lookup table, lights.
    pub(super) frame_set: vk::DescriptorSet,
    /// The light-culling pass's constants, when the frame culls its lights.
    pub(super) cull: Option<&'a crate::passes::light_cull::CullConstants>,
    /// The graph's output (the viewport the UI samples).
    pub(super) output: Option<&'a FrameImage>,
    pub(super) ui: Option<&'a FrameUi>,
}

/// One of the frame's passes: what it declares into the graph, and how its graph passes run.
pub(super) trait FramePass: Sync {
    /// The kinds of the graph passes it runs.
    fn kinds(&self) -> &'static [&'static PassDef];

    /// Declares its graph passes, if the scene and settings call for them (none by default: a
    /// kind other passes declare, like a buffer clear).
    fn declare(&self, _p: &mut Planner) {}

    /// Whether its display lists are split into chunks recorded on several workers.
    fn chunked(&self) -> bool {
        false
    }

    /// Pass `index`'s pipeline, sets and constants for this frame.
    fn prepare(&self, _r: &mut Renderer, _f: &PrepareFrame, _index: usize) -> VkResult<Prepared> {
        Ok(Prepared::default())
    }

    /// Records pass `index` (for a chunked kind, `chunk` of its display list) into `cmd`: a
    /// secondary begun for the pass's attachments, or the primary for a compute or transfer
    /// pass.
    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, chunk: &Chunk);
}

/// The entry of [`PASSES`] that runs passes of `kind`, if any lists it.
fn runner(kind: &PassKind) -> Option<&'static dyn FramePass> {
    PASSES.iter().copied().find(|pass| pass.kinds().iter().any(|def| kind.is(def)))
}

/// The pass that runs graph passes of `kind`; one of a kind no entry lists records nothing
/// ([`check_kinds`] refuses such a plan before any recording).
pub(super) fn kind_of(kind: &PassKind) -> &'static dyn FramePass {
    runner(kind).unwrap_or(&NoCommands)
}

/// An error naming the first pass of `plan` whose kind no entry of [`PASSES`] runs (a graph
/// built by hand with a kind of its own).
pub(super) fn check_kinds(plan: &FramePlan) -> Result<(), String> {
    match plan.graph.passes.iter().find(|p| runner(&p.kind).is_none()) {
        Some(p) => Err(format!("pass \"{}\" is of kind {}, which no frame pass runs", p.name, p.kind)),
        None => Ok(()),
    }
}

/// A pass of a kind nothing runs: it records nothing.
struct NoCommands;

impl FramePass for NoCommands {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[];
        KINDS
    }

    fn record(&self, _: &Recorder, _: vk::CommandBuffer, _: usize, _: &Prepared, _: &Chunk) {}
}
