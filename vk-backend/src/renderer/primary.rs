//! The frame's primary command buffer: per pass a timestamp, one batched barrier, then the
//! pass's rendering scope with its secondaries or its inline commands (compute, transfer).

use super::execute::{FrameResources, Recorded};
use super::record::{begin_rendering, has_attachments, FrameImage};
use super::{record_shadow_copies, slots, FrameStats, FrameTarget, Renderer};
use crate::context::Device;
use crate::error::{VkError, VkResult};
use crate::graph::barriers::transition;
use crate::graph::TransientImages;
use crate::sync::ImageAccess;
use ash::vk;
use coal_engine::graph::{CompiledPass, PassKind, ResourceId};
use coal_engine::plan::FramePlan;
use std::collections::HashMap;

impl Renderer {
    /// Records the primary command buffer: per pass a timestamp, its barrier batch, its
    /// rendering scope with its secondaries, and a closing timestamp.
    pub(super) fn record_primary(
        &mut self,
        slot_index: usize,
        plan: &FramePlan,
        resources: &FrameResources,
        recorded: &[Recorded],
        target: &FrameTarget,
        stats: &mut FrameStats,
    ) -> VkResult<vk::CommandBuffer> {
        let device = self.device.clone();
        let images = resources.images;
        let slot = &mut self.slots[slot_index];
        let cmd = slot.begin(&device)?;
        let timed = plan.graph.passes.len().min(slots::MAX_TIMED_PASSES as usize);
        slot.timed_passes = plan.graph.passes[..timed].iter().map(|p| (p.name.clone(), self.frame)).collect();
        let timestamps = slot.timestamps;
        // SAFETY: the slot's previous frame (the last user of these queries) has retired.
        unsafe { device.raw.cmd_reset_query_pool(cmd, timestamps, 0, slots::MAX_TIMED_PASSES * 2) };
        let mut output_access = target.before;
        // A capture copies the shadow maps right after their last use, before any image that
        // shares their memory is written.
        let capture_after =
            std::mem::take(&mut self.capture_requested).then(|| last_shadow_use(plan)).flatten();
        for (i, pass) in plan.graph.passes.iter().enumerate() {
            device.begin_label(cmd, &pass.name);
            let query = (i < timed).then_some(2 * i as u32);
            write_timestamp(&device, cmd, timestamps, query, vk::PipelineStageFlags2::TOP_OF_PIPE);
            let transients = &self.slots[slot_index].transients;
            let targets = (images, resources.buffers);
            record_barriers(&device, cmd, (plan, pass), targets, transients, &mut output_access);
            self.record_inline(cmd, i, pass, resources);
            let secondaries: Vec<vk::CommandBuffer> =
                recorded.iter().filter(|r| r.0 == i).map(|r| r.1).collect();
            if has_attachments(pass) {
                begin_rendering(&device, cmd, pass, images);
                // SAFETY: the secondaries were recorded for this pass's attachment formats and
                // are executed inside its rendering scope, begun with SECONDARY contents.
                unsafe {
                    if !secondaries.is_empty() {
                        device.raw.cmd_execute_commands(cmd, &secondaries);
                    }
                    device.raw.cmd_end_rendering(cmd);
                }
            }
            write_timestamp(
                &device,
                cmd,
                timestamps,
                query.map(|q| q + 1),
                vk::PipelineStageFlags2::ALL_COMMANDS,
            );
            if capture_after == Some(i) {
                self.captures_in_flight[slot_index] = record_shadow_copies(&device, cmd, plan, images)?;
            }
            device.end_label(cmd);
            stats.passes.push(pass.name.clone());
            stats.secondaries.push(secondaries.len());
            stats.draws.push(plan.lists.get(i).map_or(0, |l| l.draws));
        }
        if output_access != target.after {
            // The graph leaves the output in its final access; a caller expecting another one
            // (e.g. sampling it in an editor viewport) gets one more transition.
            let range = crate::targets::COLOR_RANGE;
            crate::sync::image_barrier_raw(
                &device,
                cmd,
                target.color.image,
                range,
                output_access,
                target.after,
            );
        }
        // SAFETY: recording state; every scope opened above was closed.
        unsafe { device.raw.end_command_buffer(cmd) }.map_err(VkError::call("vkEndCommandBuffer"))?;
        Ok(cmd)
    }
    /// Records the work of a pass that runs in the primary rather than in secondaries: transfer
    /// and compute passes (clearing the counters, the finite checks).
    fn record_inline(
        &self,
        cmd: vk::CommandBuffer,
        index: usize,
        pass: &CompiledPass,
        resources: &FrameResources,
    ) {
        match pass.kind {
            PassKind::ClearBuffer => {
                for (id, _) in &pass.writes {
                    let Some(&buffer) = resources.buffers.get(id) else { continue };
                    // SAFETY: outside any rendering scope; the buffer is a transfer destination.
                    unsafe { self.device.raw.cmd_fill_buffer(cmd, buffer, 0, vk::WHOLE_SIZE, 0) };
                }
            }
            PassKind::FiniteCheck { index: counter } => {
                let image = pass.reads.iter().find_map(|(id, _)| resources.images.get(id));
                if let (Some(check), Some(&set), Some(image)) =
                    (&self.finite, resources.sets.finite.get(&index), image)
                {
                    check.record(&self.device, cmd, set, counter, image.extent);
                }
            }
            _ => {}
        }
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

/// Records every barrier of `pass` as one `vkCmdPipelineBarrier2`. `output_access` tracks the
/// imported output image's real previous use (the caller's `before`, then each pass's). The
/// first use of a transient waits for the last uses of the images that held its memory before.
fn record_barriers(
    device: &Device,
    cmd: vk::CommandBuffer,
    (plan, pass): (&FramePlan, &CompiledPass),
    (images, buffers): (&HashMap<ResourceId, FrameImage>, &HashMap<ResourceId, vk::Buffer>),
    transients: &TransientImages,
    output_access: &mut ImageAccess,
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
        let outside = image.imported.then_some(*output_access);
        let t = if barrier.from.is_none() {
            let mut first_use = barrier.clone();
            first_use.after.extend(transients.alias_waits(&plan.graph, barrier.resource));
            transition(pass, &first_use, true, outside)
        } else {
            transition(pass, barrier, true, outside)
        };
        if image.imported {
            *output_access = crate::graph::map_access(barrier.to);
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
