//! The frame's primary command buffer: per pass a timestamp, one batched barrier, then the
//! pass's rendering scope with its secondaries or its inline commands (compute, transfer).

use super::capture::{record_shadow_copies, PendingCapture};
use super::execute::{whole_list, Recorded};
use super::kinds::{kind_of, recording, Recording};
use super::record::{begin_rendering, has_attachments, FrameImage, Recorder};
use super::slots::{self, FrameSlot};
use super::{FrameStats, FrameTarget};
use crate::context::Device;
use crate::error::{VkError, VkResult};
use crate::graph::barriers::transition;
use crate::graph::TransientImages;
use crate::sync::ImageAccess;
use ash::vk;
use coal_engine::graph::{CompiledPass, ResourceId};
use coal_engine::plan::FramePlan;
use std::collections::HashMap;

/// What the primary records besides the recorder's state: the workers' secondaries, each
/// imported image's use before the frame, and whether to copy the shadow maps out.
pub(super) struct Primary<'a> {
    pub(super) recorder: &'a Recorder<'a>,
    /// The transient set this frame uses.
    pub(super) transients: &'a TransientImages,
    /// Whether the previous frame used the same set (its first uses wait for that frame).
    pub(super) shared_transients: bool,
    pub(super) recorded: &'a [Recorded],
    pub(super) imported_before: &'a HashMap<ResourceId, ImageAccess>,
    /// The graph's output, which ends in the target's `after` access.
    pub(super) output: Option<ResourceId>,
    pub(super) capture: bool,
    /// The frame's number (the timestamps' tag).
    pub(super) frame: u64,
}

impl Primary<'_> {
    /// Records slot `slot`'s primary: per pass a timestamp, its barrier batch, its rendering
    /// scope with its secondaries or its inline commands, and a closing timestamp. Returns it
    /// with the shadow-map copies it records, if asked for.
    pub(super) fn record(
        &self,
        slot: &mut FrameSlot,
        target: &FrameTarget,
        stats: &mut FrameStats,
    ) -> VkResult<(vk::CommandBuffer, Vec<PendingCapture>)> {
        let (device, plan, images) = (self.recorder.device, self.recorder.plan, self.recorder.images);
        let cmd = slot.begin(device)?;
        let timed = plan.graph.passes.len().min(slots::MAX_TIMED_PASSES as usize);
        slot.timed_passes = plan.graph.passes[..timed].iter().map(|p| (p.name.clone(), self.frame)).collect();
        let timestamps = slot.timestamps;
        // SAFETY: the slot's previous frame (the last user of these queries) has retired.
        unsafe { device.raw.cmd_reset_query_pool(cmd, timestamps, 0, slots::MAX_TIMED_PASSES * 2) };
        let mut imported = self.imported_before.clone();
        // A capture copies the shadow maps right after their last use, before any image that
        // shares their memory is written.
        let capture_after = self.capture.then(|| last_shadow_use(plan)).flatten();
        let mut captures = Vec::new();
        for (i, pass) in plan.graph.passes.iter().enumerate() {
            device.begin_label(cmd, &pass.name);
            let query = (i < timed).then_some(2 * i as u32);
            write_timestamp(device, cmd, timestamps, query, vk::PipelineStageFlags2::TOP_OF_PIPE);
            let targets = (images, self.recorder.buffers);
            let transients = (self.transients, self.shared_transients);
            record_barriers(device, cmd, (plan, pass), targets, transients, &mut imported);
            if recording(pass) == Recording::Inline {
                let (kind, list) = (kind_of(&pass.kind), &plan.lists[i]);
                kind.record(self.recorder, cmd, i, &self.recorder.prepared[i], &whole_list(list));
            }
            let secondaries: Vec<vk::CommandBuffer> =
                self.recorded.iter().filter(|r| r.0 == i).map(|r| r.1).collect();
            if has_attachments(pass) && !self.recorder.is_skipped(i) {
                begin_rendering(device, cmd, pass, images);
                // SAFETY: the secondaries were recorded for this pass's attachment formats and
                // are executed inside its rendering scope, begun with SECONDARY contents.
                unsafe {
                    if !secondaries.is_empty() {
                        device.raw.cmd_execute_commands(cmd, &secondaries);
                    }
                    device.raw.cmd_end_rendering(cmd);
                }
            }
            let end = query.map(|q| q + 1);
            write_timestamp(device, cmd, timestamps, end, vk::PipelineStageFlags2::ALL_COMMANDS);
            if capture_after == Some(i) {
                captures = record_shadow_copies(device, cmd, plan, images, &mut slot.shadow_captures)?;
            }
            device.end_label(cmd);
            stats.passes.push(pass.name.clone());
            stats.secondaries.push(secondaries.len());
            stats.draws.push(plan.lists.get(i).map_or(0, |l| l.draws));
            stats.draw_calls.push(plan.lists.get(i).map_or(0, |l| l.draw_calls));
        }
        let output_access = self.output.and_then(|o| imported.get(&o).copied()).unwrap_or(target.before);
        if output_access != target.after {
            // The graph leaves the output in its final access; a caller expecting another one
            // (e.g. sampling it in an editor viewport) gets one more transition.
            let range = crate::targets::COLOR_RANGE;
            crate::sync::image_barrier_raw(
                device,
                cmd,
                target.color.image,
                range,
                output_access,
                target.after,
            );
        }
        // SAFETY: recording state; every scope opened above was closed.
        unsafe { device.raw.end_command_buffer(cmd) }.map_err(VkError::call("vkEndCommandBuffer"))?;
        Ok((cmd, captures))
    }
}

/// The last pass that uses any shadow map of `plan`.
fn last_shadow_use(plan: &FramePlan) -> Option<usize> {
    let is_map = |id: &ResourceId| plan.shadow_maps.contains(id);
    (plan.graph.passes.iter()).rposition(|p| p.reads.iter().chain(&p.writes).any(|(r, _)| is_map(r)))
}

/// Writes timestamp `query` (if the pass is timed) after `stage`.
fn write_timestamp(
    device: &Device,
    cmd: vk::CommandBuffer,
    pool: vk::QueryPool,
    query: Option<u32>,
    stage: vk::PipelineStageFlags2,
) {
    if let Some(query) = query {
        // SAFETY: the query was reset at the start of this command buffer.
        unsafe { device.raw.cmd_write_timestamp2(cmd, stage, pool, query) };
    }
}

/// Records every barrier of `pass` as one `vkCmdPipelineBarrier2`. `imported` tracks each
/// imported image's real previous use (the caller's, then each pass's). The first use of a
/// transient waits for the last uses of the images that held its memory before.
fn record_barriers(
    device: &Device,
    cmd: vk::CommandBuffer,
    (plan, pass): (&FramePlan, &CompiledPass),
    (images, buffers): (&HashMap<ResourceId, FrameImage>, &HashMap<ResourceId, vk::Buffer>),
    (transients, shared): (&TransientImages, bool),
    imported: &mut HashMap<ResourceId, ImageAccess>,
) {
    if crate::test_hooks::named("COAL_TEST_DROP_BARRIER", &pass.name) {
        // Proves the gate: the pass reads what an earlier one wrote, unsynchronized.
        return;
    }
    let mut image_barriers = Vec::new();
    let mut buffer_barriers = Vec::new();
    for barrier in &pass.barriers {
        if let Some(&buffer) = buffers.get(&barrier.resource) {
            buffer_barriers.push(transition(pass, barrier, false, None).buffer_barrier(buffer));
            continue;
        }
        let Some(image) = images.get(&barrier.resource) else { continue };
        let outside = image.imported.then(|| imported.get(&barrier.resource).copied()).flatten();
        let t = if barrier.from.is_none() {
            let mut first_use = barrier.clone();
            first_use.after.extend(transients.alias_waits(&plan.graph, barrier.resource));
            let t = transition(pass, &first_use, true, outside);
            // The previous frame used this memory too, in any stage: wait for all of it.
            if shared && !image.imported {
                t.after_previous_frame()
            } else {
                t
            }
        } else {
            transition(pass, barrier, true, outside)
        };
        if image.imported {
            imported.insert(barrier.resource, crate::graph::map_access(barrier.to));
        }
        let (base_mip_level, level_count, base_array_layer, layer_count) = match image.subresource {
            Some((mip, layer)) => (mip, 1, layer, 1),
            None => (0, vk::REMAINING_MIP_LEVELS, 0, vk::REMAINING_ARRAY_LAYERS),
        };
        let range = vk::ImageSubresourceRange {
            aspect_mask: crate::resources::format_aspect(image.format),
            base_mip_level,
            level_count,
            base_array_layer,
            layer_count,
        };
        image_barriers.push(t.image_barrier(image.image, range));
    }
    if image_barriers.is_empty() && buffer_barriers.is_empty() {
        return;
    }
    let dependency = vk::DependencyInfo::default()
        .image_memory_barriers(&image_barriers)
        .buffer_memory_barriers(&buffer_barriers);
    // SAFETY: outside any rendering scope; the barriers name images of this frame.
    unsafe { device.raw.cmd_pipeline_barrier2(cmd, &dependency) };
}
