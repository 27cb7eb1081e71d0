//! Recording one display-list chunk into a secondary command buffer on a worker thread, and
//! the helpers the primary uses around each pass (attachments, rendering scopes).

use super::kinds::{kind_of, Prepared};
use super::slots::WorkerPools;
use super::GpuScene;
use crate::context::Device;
use crate::error::{VkError, VkResult};
use crate::passes::{DeferredLighting, ForwardPass, PostPass, ShadowPass};
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{Access, ClearValue, LoadOp, ResourceId, StoreOp};
use coal_engine::plan::FramePlan;
use coal_engine::profile::Profiler;
use std::collections::HashMap;
use std::sync::Arc;

/// A resolved graph image of this frame.
#[derive(Clone, Copy)]
pub(super) struct FrameImage {
    pub(super) image: vk::Image,
    pub(super) view: vk::ImageView,
    pub(super) extent: vk::Extent2D,
    pub(super) format: vk::Format,
    pub(super) imported: bool,
    /// For a subresource handle: its mip and layer (the view and extent are that mip's).
    pub(super) subresource: Option<(u32, u32)>,
}

/// The tonemapping curve's code in shaders-glsl/color.glsl.
pub(super) fn tonemapper_code(t: coal_engine::settings::Tonemapper) -> f32 {
    use coal_engine::settings::Tonemapper;
    match t {
        Tonemapper::Aces => 0.0,
        Tonemapper::Agx => 1.0,
        Tonemapper::Reinhard => 2.0,
        Tonemapper::None => 3.0,
    }
}

/// Whether the pass renders (writes a colour or depth attachment).
pub(super) fn has_attachments(pass: &coal_engine::graph::CompiledPass) -> bool {
    pass.writes.iter().any(|(_, a)| matches!(a, Access::ColorAttachment | Access::DepthAttachment))
}

/// The colour and depth formats a pass renders to, in declaration order.
pub(super) fn attachment_formats(
    pass: &coal_engine::graph::CompiledPass,
    images: &HashMap<ResourceId, FrameImage>,
) -> (Vec<vk::Format>, vk::Format) {
    let mut colors = Vec::new();
    let mut depth = vk::Format::UNDEFINED;
    for (id, access) in &pass.writes {
        let Some(image) = images.get(id) else { continue };
        match access {
            Access::ColorAttachment => colors.push(image.format),
            Access::DepthAttachment => depth = image.format,
            _ => {}
        }
    }
    (colors, depth)
}

/// The Vulkan load operation and clear value of a graph load operation.
fn load_op(load: LoadOp) -> (vk::AttachmentLoadOp, vk::ClearValue) {
    match load {
        LoadOp::Clear(ClearValue::Color(rgba)) => {
            (vk::AttachmentLoadOp::CLEAR, vk::ClearValue { color: vk::ClearColorValue { float32: rgba } })
        }
        LoadOp::Clear(ClearValue::Depth(depth)) => (
            vk::AttachmentLoadOp::CLEAR,
            vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth, stencil: 0 } },
        ),
        LoadOp::Load => (vk::AttachmentLoadOp::LOAD, vk::ClearValue::default()),
        LoadOp::DontCare => (vk::AttachmentLoadOp::DONT_CARE, vk::ClearValue::default()),
    }
}

/// Begins the rendering scope of `pass` with the load and store operations the graph derived
/// for its attachments.
pub(super) fn begin_rendering(
    device: &Device,
    cmd: vk::CommandBuffer,
    pass: &coal_engine::graph::CompiledPass,
    images: &HashMap<ResourceId, FrameImage>,
) {
    let mut colors = Vec::new();
    let mut depth = None;
    let mut extent = vk::Extent2D { width: 1, height: 1 };
    for attachment in &pass.attachments {
        let Some(image) = images.get(&attachment.resource) else { continue };
        extent = image.extent;
        let (load, clear) = load_op(attachment.load);
        let store = match attachment.store {
            StoreOp::Store => vk::AttachmentStoreOp::STORE,
            StoreOp::DontCare => vk::AttachmentStoreOp::DONT_CARE,
        };
        let layout = match attachment.access {
            Access::DepthAttachment => vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            _ => vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        };
        let info = vk::RenderingAttachmentInfo::default()
            .image_view(image.view)
            .image_layout(layout)
            .load_op(load)
            .store_op(store)
            .clear_value(clear);
        match attachment.access {
            Access::DepthAttachment => depth = Some(info),
            _ => colors.push(info),
        }
    }
    let mut info = vk::RenderingInfo::default()
        .flags(vk::RenderingFlags::CONTENTS_SECONDARY_COMMAND_BUFFERS)
        .render_area(render_area(pass.render_area, extent))
        .layer_count(1)
        .color_attachments(&colors);
    if let Some(depth) = depth.as_ref() {
        info = info.depth_attachment(depth);
    }
    // SAFETY: the attachments were transitioned by the pass's barriers.
    unsafe { device.raw.cmd_begin_rendering(cmd, &info) };
}

/// The pass's render area within attachments of `extent` (all of them without one): loads,
/// clears and stores touch only it.
fn render_area(area: Option<[u32; 4]>, extent: vk::Extent2D) -> vk::Rect2D {
    let Some([x, y, w, h]) = area else {
        return vk::Rect2D { offset: vk::Offset2D::default(), extent };
    };
    let (x, y) = (x.min(extent.width), y.min(extent.height));
    vk::Rect2D {
        offset: vk::Offset2D { x: x as i32, y: y as i32 },
        extent: vk::Extent2D { width: w.min(extent.width - x), height: h.min(extent.height - y) },
    }
}

/// Begins a secondary that continues a rendering scope with these attachment formats.
fn begin_secondary(
    device: &Device,
    cmd: vk::CommandBuffer,
    colors: &[vk::Format],
    depth: vk::Format,
) -> VkResult<()> {
    let mut inheritance_rendering = vk::CommandBufferInheritanceRenderingInfo::default()
        .color_attachment_formats(colors)
        .depth_attachment_format(depth)
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let inheritance = vk::CommandBufferInheritanceInfo::default().push_next(&mut inheritance_rendering);
    let begin = vk::CommandBufferBeginInfo::default()
        .flags(
            vk::CommandBufferUsageFlags::RENDER_PASS_CONTINUE | vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT,
        )
        .inheritance_info(&inheritance);
    // SAFETY: the buffer comes from this worker's pool, reset for this frame.
    unsafe { device.raw.begin_command_buffer(cmd, &begin) }.map_err(VkError::call("vkBeginCommandBuffer"))
}

/// Everything a pass kind reads while recording; shared read-only by all workers and the
/// primary.
pub(super) struct Recorder<'a> {
    pub(super) device: &'a Arc<Device>,
    pub(super) plan: &'a FramePlan,
    pub(super) images: &'a HashMap<ResourceId, FrameImage>,
    pub(super) buffers: &'a HashMap<ResourceId, vk::Buffer>,
    /// Per pass, what its kind prepared.
    pub(super) prepared: &'a [Prepared],
    /// The frame's instance set, and where each pass's instances start in it.
    pub(super) instances: (vk::DescriptorSet, &'a [u32]),
    /// Per pass: not recorded at all (a shadow face its kept region already holds).
    pub(super) skipped: &'a [bool],
    pub(super) forward: &'a ForwardPass,
    pub(super) shadow: &'a ShadowPass,
    pub(super) post: &'a PostPass,
    pub(super) deferred: &'a DeferredLighting,
    pub(super) finite: Option<&'a crate::passes::FiniteCheck>,
    pub(super) light_cull: Option<&'a crate::passes::LightCull>,
    pub(super) world_from_clip: glam::Mat4,
    pub(super) ui: Option<(&'a super::ui::FrameUi, &'a crate::passes::UiPass)>,
    pub(super) gpu: Option<&'a GpuScene>,
    /// The meshes and textures this frame's upload pass fills, like `FramePlan::uploads`.
    pub(super) uploads: &'a crate::streaming::Staged,
    pub(super) pools: &'a [std::sync::Mutex<WorkerPools>],
    pub(super) profiler: &'a Profiler,
}

impl Recorder<'_> {
    /// Where pass `index`'s instances are: the frame's instance set and the list's first entry.
    pub(super) fn instances(&self, index: usize) -> crate::instances::InstanceBinding {
        let first = self.instances.1.get(index).copied().unwrap_or(0);
        crate::instances::InstanceBinding { set: self.instances.0, first }
    }

    /// Whether pass `index` is not recorded at all (see [`Recorder::skipped`](Self::skipped)).
    pub(super) fn is_skipped(&self, index: usize) -> bool {
        self.skipped.get(index).copied().unwrap_or(false)
    }

    /// The size pass `index` renders at: its first written image's.
    pub(super) fn extent(&self, index: usize) -> vk::Extent2D {
        let pass = &self.plan.graph.passes[index];
        pass.writes
            .iter()
            .filter_map(|(id, _)| self.images.get(id))
            .map(|i| i.extent)
            .next()
            .unwrap_or_default()
    }

    /// Records `chunk` of pass `index` into a secondary from this worker's pool; returns the
    /// pass, the command buffer and the worker.
    pub(super) fn record(&self, index: usize, chunk: &Chunk) -> VkResult<(usize, vk::CommandBuffer, usize)> {
        let pass = &self.plan.graph.passes[index];
        let list = &self.plan.lists[index];
        let worker = rayon::current_thread_index().unwrap_or(0) % self.pools.len();
        let commands = &list.commands[chunk.commands.clone()];
        let calls = commands.iter().filter(|c| c.is_draw()).count();
        let draws: usize = commands.iter().map(|c| c.instances().len()).sum();
        let _span = self
            .profiler
            .span_with(&format!("record {}", pass.name), &[("draw calls", &calls), ("draws", &draws)]);
        // Each worker only ever locks its own pools: the lock is uncontended, and it is what
        // makes the command pool externally synchronised as Vulkan requires.
        let mut pools = self.pools[worker].lock().unwrap_or_else(|e| e.into_inner());
        let (colors, depth) = attachment_formats(pass, self.images);
        let cmd = pools.secondary(self.device, &pass.name)?;
        begin_secondary(self.device, cmd, &colors, depth)?;
        kind_of(&pass.kind).record(self, cmd, index, &self.prepared[index], chunk);
        // SAFETY: recording state.
        unsafe { self.device.raw.end_command_buffer(cmd) }.map_err(VkError::call("vkEndCommandBuffer"))?;
        Ok((index, cmd, worker))
    }
}
