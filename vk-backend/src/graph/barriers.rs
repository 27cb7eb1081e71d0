//! One `vkCmdPipelineBarrier2` per pass boundary: the graph's barriers of a pass, mapped to the
//! narrowest layouts, stages and access masks, batched into one dependency.

use crate::sync::ImageAccess;
use ash::vk;
use coal_engine::graph::{Access, Barrier, CompiledGraph, CompiledPass, LoadOp, PassType, PriorUse};
use std::fmt::Write as _;

/// Layout, stages and access mask of one use of a resource.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UseInfo {
    /// The image layout (ignored for buffers).
    pub layout: vk::ImageLayout,
    /// The pipeline stages that touch the resource.
    pub stages: vk::PipelineStageFlags2,
    /// The memory accesses they make.
    pub access: vk::AccessFlags2,
}

/// The shader stages a pass of `pass_type` reads and writes resources in: graph resources are
/// only ever touched by fragment shaders in draws (vertex shaders read the scene's own buffers).
fn shader_stages(pass_type: PassType) -> vk::PipelineStageFlags2 {
    match pass_type {
        PassType::Graphics => vk::PipelineStageFlags2::FRAGMENT_SHADER,
        PassType::Compute => vk::PipelineStageFlags2::COMPUTE_SHADER,
        PassType::Transfer => vk::PipelineStageFlags2::ALL_TRANSFER,
    }
}

/// How `access` by a pass of `pass_type` uses an image (`image`) or a buffer.
pub fn use_info(access: Access, pass_type: PassType, image: bool) -> UseInfo {
    use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};
    let shader = shader_stages(pass_type);
    let (layout, stages, access) = match access {
        Access::ColorAttachment => (
            L::COLOR_ATTACHMENT_OPTIMAL,
            S::COLOR_ATTACHMENT_OUTPUT,
            A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE,
        ),
        Access::DepthAttachment => (
            L::DEPTH_ATTACHMENT_OPTIMAL,
            S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
            A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
        ),
        Access::DepthSampled => (L::DEPTH_READ_ONLY_OPTIMAL, shader, A::SHADER_SAMPLED_READ),
        Access::Sampled if image => (L::SHADER_READ_ONLY_OPTIMAL, shader, A::SHADER_SAMPLED_READ),
        Access::Sampled => (L::UNDEFINED, shader, A::SHADER_READ),
        Access::StorageRead => (L::GENERAL, shader, A::SHADER_STORAGE_READ),
        Access::StorageWrite => (L::GENERAL, shader, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE),
        Access::Uniform => {
            let stages =
                if pass_type == PassType::Graphics { S::VERTEX_SHADER | S::FRAGMENT_SHADER } else { shader };
            (L::UNDEFINED, stages, A::UNIFORM_READ)
        }
        Access::Indirect => (L::UNDEFINED, S::DRAW_INDIRECT, A::INDIRECT_COMMAND_READ),
        Access::VertexInput => (L::UNDEFINED, S::VERTEX_INPUT, A::VERTEX_ATTRIBUTE_READ | A::INDEX_READ),
        Access::TransferSrc => (L::TRANSFER_SRC_OPTIMAL, S::ALL_TRANSFER, A::TRANSFER_READ),
        Access::TransferDst => (L::TRANSFER_DST_OPTIMAL, S::ALL_TRANSFER, A::TRANSFER_WRITE),
        // Presentation has no stage: the acquire semaphore and queue-present order it.
        Access::Present => (L::PRESENT_SRC_KHR, S::NONE, A::NONE),
        // An image read back after the frame is copied from TRANSFER_SRC; a buffer is read by
        // the host once the frame's timeline value is reached.
        Access::HostRead if image => (L::TRANSFER_SRC_OPTIMAL, S::ALL_TRANSFER, A::TRANSFER_READ),
        Access::HostRead => (L::UNDEFINED, S::HOST, A::HOST_READ),
    };
    UseInfo { layout, stages, access }
}

/// The access bits of `access` that write: only writes need to be made available.
fn writes_only(access: vk::AccessFlags2) -> vk::AccessFlags2 {
    use vk::AccessFlags2 as A;
    access
        & (A::COLOR_ATTACHMENT_WRITE
            | A::DEPTH_STENCIL_ATTACHMENT_WRITE
            | A::SHADER_STORAGE_WRITE
            | A::SHADER_WRITE
            | A::TRANSFER_WRITE
            | A::HOST_WRITE)
}

/// One resource's transition at a pass boundary, in Vulkan terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Transition {
    /// Layout before (images).
    pub old_layout: vk::ImageLayout,
    /// Layout after (images).
    pub new_layout: vk::ImageLayout,
    /// Stages that must finish first.
    pub src_stages: vk::PipelineStageFlags2,
    /// Writes to make available.
    pub src_access: vk::AccessFlags2,
    /// Stages that wait.
    pub dst_stages: vk::PipelineStageFlags2,
    /// Accesses the results are made visible to.
    pub dst_access: vk::AccessFlags2,
}

impl Transition {
    /// This transition also waiting for every earlier command, the previous frame's included,
    /// and making its writes available: a transient's first use when the frame slots share
    /// their transients, whose memory the previous frame may still be using.
    pub fn after_previous_frame(mut self) -> Transition {
        self.src_stages |= vk::PipelineStageFlags2::ALL_COMMANDS;
        self.src_access |= vk::AccessFlags2::MEMORY_WRITE;
        self
    }

    /// This transition as a barrier on `range` of `image`.
    pub fn image_barrier(
        &self,
        image: vk::Image,
        range: vk::ImageSubresourceRange,
    ) -> vk::ImageMemoryBarrier2<'static> {
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(self.src_stages)
            .src_access_mask(self.src_access)
            .dst_stage_mask(self.dst_stages)
            .dst_access_mask(self.dst_access)
            .old_layout(self.old_layout)
            .new_layout(self.new_layout)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(image)
            .subresource_range(range)
    }

    /// This transition as a barrier on the whole of `buffer` (buffers have no layout).
    pub fn buffer_barrier(&self, buffer: vk::Buffer) -> vk::BufferMemoryBarrier2<'static> {
        vk::BufferMemoryBarrier2::default()
            .src_stage_mask(self.src_stages)
            .src_access_mask(self.src_access)
            .dst_stage_mask(self.dst_stages)
            .dst_access_mask(self.dst_access)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(buffer)
            .size(vk::WHOLE_SIZE)
    }
}

/// The transition for `barrier` before `pass`. `outside` replaces the graph's idea of an
/// imported image's previous use with the caller's (a swapchain image just acquired).
pub fn transition(
    pass: &CompiledPass,
    barrier: &Barrier,
    image: bool,
    outside: Option<ImageAccess>,
) -> Transition {
    let to = use_info(barrier.to, pass.pass_type, image);
    let mut dst_access = to.access;
    // A colour attachment that is cleared or not cared about is only written.
    let loads = pass.attachments.iter().any(|a| a.resource == barrier.resource && a.load == LoadOp::Load);
    if barrier.to == Access::ColorAttachment && !loads {
        dst_access &= !vk::AccessFlags2::COLOR_ATTACHMENT_READ;
    }
    let (mut old_layout, mut src_stages, mut src_access) = match (outside, barrier.from) {
        (Some(access), _) => {
            let (layout, stages, access) = access.info();
            (layout, stages, writes_only(access))
        }
        // An imported resource's first use waits for what the outside last did with it.
        (None, Some(from)) if barrier.after.is_empty() => {
            let before = use_info(from, PassType::Graphics, image);
            (before.layout, before.stages, writes_only(before.access))
        }
        (None, Some(from)) => (
            use_info(from, pass.pass_type, image).layout,
            vk::PipelineStageFlags2::NONE,
            vk::AccessFlags2::NONE,
        ),
        (None, None) => (vk::ImageLayout::UNDEFINED, vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE),
    };
    for PriorUse { access, pass_type } in &barrier.after {
        let before = use_info(*access, *pass_type, image);
        src_stages |= before.stages;
        src_access |= writes_only(before.access);
    }
    if !image {
        old_layout = vk::ImageLayout::UNDEFINED;
    }
    let dst_stages = if to.stages == vk::PipelineStageFlags2::NONE {
        vk::PipelineStageFlags2::BOTTOM_OF_PIPE
    } else {
        to.stages
    };
    Transition {
        old_layout,
        new_layout: if image { to.layout } else { vk::ImageLayout::UNDEFINED },
        src_stages,
        src_access,
        dst_stages,
        dst_access,
    }
}

/// Every pass's barrier batch as text, one line per pass with barriers and one per barrier:
/// what `coal graph` prints under "barriers".
///
/// With `shared_transients` (the frame slots share one set), a transient's first use also
/// waits for the previous frame ([`Transition::after_previous_frame`]). The waits of an image
/// for the earlier occupants of its memory depend on the placement and are not shown.
pub fn describe(graph: &CompiledGraph, shared_transients: bool) -> String {
    let is_image = |id| graph.images.iter().any(|(i, _, _)| *i == id);
    let mut out = String::new();
    for pass in graph.passes.iter().filter(|p| !p.barriers.is_empty()) {
        let images = pass.barriers.iter().filter(|b| is_image(b.resource)).count();
        let buffers = pass.barriers.len() - images;
        let _ = writeln!(
            out,
            "  {} ({}): 1 vkCmdPipelineBarrier2, {images} image, {buffers} buffer",
            pass.name, pass.pass_type
        );
        for barrier in &pass.barriers {
            let image = is_image(barrier.resource);
            let mut t = transition(pass, barrier, image, None);
            if shared_transients && barrier.from.is_none() {
                t = t.after_previous_frame();
            }
            let name = graph.resource_name(barrier.resource).unwrap_or("?");
            let layouts =
                if image { format!(" {:?} -> {:?};", t.old_layout, t.new_layout) } else { String::new() };
            let _ = writeln!(
                out,
                "    {name}:{layouts} {} {} -> {} {}",
                flags(t.src_stages),
                flags(t.src_access),
                flags(t.dst_stages),
                flags(t.dst_access)
            );
        }
    }
    out
}

/// Vulkan flags as their names joined by `|`, `NONE` when empty.
fn flags(value: impl std::fmt::Debug + PartialEq + Default) -> String {
    if value == Default::default() {
        "NONE".into()
    } else {
        format!("{value:?}").replace(" | ", "|")
    }
}
