//! Every kind of pass the executor runs, one file each, listed once in [`kind_of`].
//!
//! A kind prepares its passes on the main thread before any recording (pipelines, descriptor
//! sets, constants: [`Prepared`]) and records a pass into the command buffer the executor hands
//! it. The compiled graph decides which ([`recording`]): a graphics pass with attachments gets a
//! secondary on a worker (one per display-list chunk when its kind says it is `chunked`),
//! compute and transfer passes the frame's primary. Barriers, attachments and their load and
//! store operations come from the graph too: a kind never transitions an image.

mod finite;
mod fullscreen;
mod geometry;
mod shadow;
mod transfer;
mod ui;

use super::record::{has_attachments, FrameImage, Recorder};
use super::ui::FrameUi;
use super::Renderer;
use crate::error::VkResult;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{CompiledPass, PassKind, PassType, ResourceId};
use coal_engine::plan::FramePlan;
use std::collections::HashMap;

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
    /// Set 0 of the lit passes: uniforms, shadow maps, lookup table.
    pub(super) frame_set: vk::DescriptorSet,
    /// The graph's output (the viewport the UI samples).
    pub(super) output: Option<&'a FrameImage>,
    pub(super) ui: Option<&'a FrameUi>,
}

/// What one kind of pass does on the device.
pub(super) trait PassExec: Sync {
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

/// The kind that runs passes of `kind`: the one list of what the executor can run.
pub(super) fn kind_of(kind: &PassKind) -> &'static dyn PassExec {
    match kind {
        PassKind::Shadow { .. } => &shadow::ShadowMap,
        PassKind::Forward | PassKind::GBuffer | PassKind::Transparent => &geometry::Geometry,
        PassKind::Lighting | PassKind::Skybox => &fullscreen::DeferredFullscreen,
        PassKind::BloomBright
        | PassKind::BloomDown { .. }
        | PassKind::BloomUp { .. }
        | PassKind::Blur
        | PassKind::Grayscale
        | PassKind::Tonemap => &fullscreen::Post,
        PassKind::FiniteCheck { .. } => &finite::FiniteCheckPass,
        PassKind::ClearBuffer => &transfer::ClearBuffer,
        PassKind::CopyToBuffer => &transfer::CopyToBuffer,
        PassKind::UiUpload => &ui::UiUpload,
        PassKind::Ui => &ui::UiDraw,
        PassKind::Present | PassKind::Readback | PassKind::ShadowCapture => &NoCommands,
    }
}

/// Passes whose barriers are all they do (the graph leaves the image as the outside needs it).
struct NoCommands;

impl PassExec for NoCommands {
    fn record(&self, _: &Recorder, _: vk::CommandBuffer, _: usize, _: &Prepared, _: &Chunk) {}
}
