//! Synchronization2 barriers from named accesses, so call sites say what an image is used for
//! rather than spelling stage and access masks.

use crate::context::Device;
use crate::resources::{full_range, Image};
use ash::vk;

/// One way a pass uses an image: implies its layout, pipeline stages and access mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageAccess {
    /// Contents are irrelevant (first use, or about to be cleared).
    Undefined,
    /// A swapchain image just acquired: contents irrelevant, and the transition must wait at
    /// the colour-output stage, where the frame's submission waits on the acquire semaphore.
    Acquired,
    /// Written as a colour attachment.
    ColorAttachment,
    /// Read and written as a depth attachment.
    DepthAttachment,
    /// Sampled by fragment shaders.
    SampledFragment,
    /// A depth image (shadow map) sampled with compare by fragment shaders.
    DepthSampledFragment,
    /// Written by compute shaders as a storage image.
    StorageCompute,
    /// Sampled by fragment and compute shaders (a lookup table both passes and tests read).
    SampledShaders,
    /// Copied from.
    TransferSrc,
    /// Copied into.
    TransferDst,
    /// Handed to the presentation engine.
    Present,
}

impl ImageAccess {
    /// The (layout, stages, access) triple of this access.
    pub fn info(self) -> (vk::ImageLayout, vk::PipelineStageFlags2, vk::AccessFlags2) {
        use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};
        match self {
            ImageAccess::Undefined => (L::UNDEFINED, S::NONE, A::NONE),
            ImageAccess::Acquired => (L::UNDEFINED, S::COLOR_ATTACHMENT_OUTPUT, A::NONE),
            ImageAccess::ColorAttachment => (
                L::COLOR_ATTACHMENT_OPTIMAL,
                S::COLOR_ATTACHMENT_OUTPUT,
                A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE,
            ),
            ImageAccess::DepthAttachment => (
                L::DEPTH_ATTACHMENT_OPTIMAL,
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
            ImageAccess::SampledFragment => {
                (L::SHADER_READ_ONLY_OPTIMAL, S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ)
            }
            ImageAccess::DepthSampledFragment => {
                (L::DEPTH_READ_ONLY_OPTIMAL, S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ)
            }
            ImageAccess::StorageCompute => (L::GENERAL, S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE),
            ImageAccess::SampledShaders => {
                (L::SHADER_READ_ONLY_OPTIMAL, S::FRAGMENT_SHADER | S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)
            }
            // ALL_TRANSFER, not COPY: clears and blits are transfer commands in other stages.
            ImageAccess::TransferSrc => (L::TRANSFER_SRC_OPTIMAL, S::ALL_TRANSFER, A::TRANSFER_READ),
            ImageAccess::TransferDst => (L::TRANSFER_DST_OPTIMAL, S::ALL_TRANSFER, A::TRANSFER_WRITE),
            // Presentation has no stage: the acquire semaphore and queue-present order it.
            ImageAccess::Present => (L::PRESENT_SRC_KHR, S::NONE, A::NONE),
        }
    }
}

/// Records a barrier that moves `image` (the given subresources) from one access to another.
pub fn image_barrier_raw(
    device: &Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    range: vk::ImageSubresourceRange,
    from: ImageAccess,
    to: ImageAccess,
) {
    let (old_layout, src_stage, src_access) = from.info();
    let (new_layout, dst_stage, dst_access) = to.info();
    // Writes must be made visible to the next access; a pure read->read transition with the
    // same layout still needs an execution dependency, so the barrier is always recorded.
    let barrier = vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(if dst_stage == vk::PipelineStageFlags2::NONE {
            vk::PipelineStageFlags2::BOTTOM_OF_PIPE
        } else {
            dst_stage
        })
        .dst_access_mask(dst_access)
        .old_layout(old_layout)
        .new_layout(new_layout)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(range);
    let barriers = [barrier];
    let dependency = vk::DependencyInfo::default().image_memory_barriers(&barriers);
    // SAFETY: `cmd` is recording outside a render pass instance (caller's contract).
    unsafe { device.raw.cmd_pipeline_barrier2(cmd, &dependency) };
}

/// Records a barrier over every subresource of `image`.
pub fn image_barrier(
    device: &Device,
    cmd: vk::CommandBuffer,
    image: &Image,
    from: ImageAccess,
    to: ImageAccess,
) {
    image_barrier_raw(device, cmd, image.raw, full_range(&image.desc), from, to);
}

/// Makes writes by `stage` (`access`) visible to host reads: a wait on the submission's timeline
/// orders the host after the work, but only this barrier makes its writes visible (readbacks,
/// captures, compute results a test reads).
pub fn host_read_barrier(
    device: &Device,
    cmd: vk::CommandBuffer,
    stage: vk::PipelineStageFlags2,
    access: vk::AccessFlags2,
) {
    let barrier = [vk::MemoryBarrier2::default()
        .src_stage_mask(stage)
        .src_access_mask(access)
        .dst_stage_mask(vk::PipelineStageFlags2::HOST)
        .dst_access_mask(vk::AccessFlags2::HOST_READ)];
    // SAFETY: `cmd` is recording (caller's contract) outside a rendering scope; the dependency
    // info lives for the call.
    unsafe {
        device.raw.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&barrier))
    };
}
