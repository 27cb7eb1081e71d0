//! The UI pass: draws a [`UiFrame`] (the editor's egui output, as plain data) onto the window
//! over the viewport image, and uploads the UI's new texels in the frame's transfer pass.
//!
//! Textures live on the backend's allocator; an update is a copy recorded into the frame's
//! graph, ordered after earlier frames' reads by the graph's barrier (the queue's submission
//! order covers frames still in flight), so nothing waits for the queue.

use crate::context::Device;
use crate::error::{VkError, VkResult};
use crate::pipelines::{
    Blend, DescriptorSetLayout, GraphicsPipelineDesc, Pipeline, PipelineCache, PipelineLayout,
};
use crate::resources::{Buffer, BufferDesc, Image, ImageDesc};
use crate::shaders::{ShaderLibrary, ShaderModule};
use crate::sync::ImageAccess;
use ash::vk;
use coal_engine::ui::{UiFilter, UiFrame, UiTexture, UiVertex};
use std::collections::HashMap;
use std::sync::Arc;

/// The UI shaders' push constants (shaders-glsl/ui.vert).
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct UiConstants {
    screen_points: [f32; 2],
    srgb_target: f32,
    _pad: f32,
}

/// One managed UI texture.
pub(crate) struct UiImage {
    pub(crate) image: Image,
    pub(crate) filter: UiFilter,
    /// Its last use: undefined until its first upload, sampled after.
    pub(crate) access: ImageAccess,
}

/// A frame slot's buffers: vertices and indices of its UI, staging of its uploads.
#[derive(Default)]
struct UiSlot {
    vertices: Option<Buffer>,
    indices: Option<Buffer>,
    staging: Option<Buffer>,
}

/// One copy of the upload pass.
pub(crate) struct UiCopy {
    image: vk::Image,
    region: vk::BufferImageCopy,
    /// An earlier copy of this pass wrote the same image (the copies must not overlap
    /// unsynchronised).
    after_copy: bool,
}

/// A draw of the UI pass: one mesh with its texture's set and its scissor.
pub(crate) struct UiDraw {
    /// Which image it samples.
    pub(crate) texture: UiTexture,
    scissor: vk::Rect2D,
    first_index: u32,
    index_count: u32,
    base_vertex: i32,
}

/// This frame's UI, ready to record: its buffers, copies and draws.
pub(crate) struct UiPrepared {
    vertices: vk::Buffer,
    indices: vk::Buffer,
    staging: vk::Buffer,
    /// The upload pass's copies, in order.
    pub(crate) copies: Vec<UiCopy>,
    /// The UI pass's draws, in order.
    pub(crate) draws: Vec<UiDraw>,
    constants: UiConstants,
}

/// Pipelines, textures and per-slot buffers of the UI pass.
pub struct UiPass {
    device: Arc<Device>,
    /// Set 0: the texture a draw samples.
    pub set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    vertex: ShaderModule,
    fragment: ShaderModule,
    pipelines: HashMap<vk::Format, Pipeline>,
    /// Managed textures by the UI's id.
    pub(crate) textures: HashMap<u64, UiImage>,
    slots: Vec<UiSlot>,
}

impl UiPass {
    /// Compiles the UI shaders; pipelines are made per window format on first use.
    pub fn new(device: &Arc<Device>, shaders: &ShaderLibrary, slots: usize) -> VkResult<UiPass> {
        let binding = [vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
        let set_layout = DescriptorSetLayout::new(device, &binding, "ui set layout")?;
        let push = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
            offset: 0,
            size: std::mem::size_of::<UiConstants>() as u32,
        }];
        let layout = PipelineLayout::new(device, &[set_layout.raw], &push, "ui pipeline layout")?;
        Ok(UiPass {
            device: device.clone(),
            set_layout,
            layout,
            vertex: shaders.module(device, "ui.vert", &[])?,
            fragment: shaders.module(device, "ui.frag", &[])?,
            pipelines: HashMap::new(),
            textures: HashMap::new(),
            slots: (0..slots).map(|_| UiSlot::default()).collect(),
        })
    }

    /// Compiles again ui.vert and ui.frag if `changed` names either and rebuilds the pipelines
    /// (the old ones retire once no frame in flight uses them); returns how many.
    pub(crate) fn reload(
        &mut self,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        changed: &dyn Fn(&str) -> bool,
    ) -> VkResult<usize> {
        if !changed("ui.vert") && !changed("ui.frag") {
            return Ok(0);
        }
        self.vertex = shaders.module(&self.device, "ui.vert", &[])?;
        self.fragment = shaders.module(&self.device, "ui.frag", &[])?;
        let formats = crate::pipelines::take_stale(&mut self.pipelines, |_| true);
        for &format in &formats {
            self.pipeline(cache, format)?;
        }
        Ok(formats.len())
    }

    /// The pipeline drawing onto `format`, made on first use.
    pub fn pipeline(&mut self, cache: &PipelineCache, format: vk::Format) -> VkResult<vk::Pipeline> {
        if let Some(p) = self.pipelines.get(&format) {
            return Ok(p.raw);
        }
        let stride = std::mem::size_of::<UiVertex>() as u32;
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attribute = |location, format, offset| vk::VertexInputAttributeDescription {
            location,
            binding: 0,
            format,
            offset,
        };
        let attributes = [
            attribute(0, vk::Format::R32G32_SFLOAT, 0),
            attribute(1, vk::Format::R32G32_SFLOAT, 8),
            attribute(2, vk::Format::R8G8B8A8_UNORM, 16),
        ];
        let formats = [format];
        let desc = GraphicsPipelineDesc {
            vertex: self.vertex.raw,
            fragment: Some(self.fragment.raw),
            vertex_bindings: &bindings,
            vertex_attributes: &attributes,
            color_formats: &formats,
            depth_format: vk::Format::UNDEFINED,
            depth_compare: vk::CompareOp::ALWAYS,
            depth_write: false,
            depth_bias: false,
            blend: Blend::Premultiplied,
            name: "ui",
        };
        let pipeline = Pipeline::graphics(&self.device, cache, &self.layout, &desc)?;
        let raw = pipeline.raw;
        self.pipelines.insert(format, pipeline);
        Ok(raw)
    }

    /// Makes the textures `ui` updates exist at their new sizes (a whole-texture update of
    /// another size replaces the image; the old one is destroyed once no frame uses it).
    pub(crate) fn create_textures(&mut self, ui: &UiFrame) -> VkResult<()> {
        for update in ui.updates.iter().filter(|u| u.pos.is_none()) {
            let [w, h] = update.size;
            let fits = self
                .textures
                .get(&update.id)
                .is_some_and(|t| t.image.desc.width == w && t.image.desc.height == h);
            if fits {
                if let Some(t) = self.textures.get_mut(&update.id) {
                    t.filter = update.filter;
                }
                continue;
            }
            let mut desc = ImageDesc::texture(w, h, vk::Format::R8G8B8A8_SRGB, 1)
                .name(format!("ui texture {}", update.id));
            desc.usage |= vk::ImageUsageFlags::TRANSFER_DST;
            let image = Image::new(&self.device, desc)?;
            self.textures
                .insert(update.id, UiImage { image, filter: update.filter, access: ImageAccess::Undefined });
        }
        Ok(())
    }

    /// Writes `ui`'s vertices, indices and texels into slot `slot`'s buffers, and lists its
    /// copies and draws. A patch of a texture that does not exist, or that leaves it, is dropped.
    pub(crate) fn prepare(
        &mut self,
        slot: usize,
        ui: &UiFrame,
        window: vk::Extent2D,
        srgb: bool,
    ) -> VkResult<UiPrepared> {
        let device = self.device.clone();
        let texels: usize = ui.updates.iter().map(|u| u.rgba.len()).sum();
        let slot_buffers = &mut self.slots[slot];
        let vertices = bytemuck::cast_slice::<UiVertex, u8>(&ui.vertices);
        let indices = bytemuck::cast_slice::<u32, u8>(&ui.indices);
        let usage = vk::BufferUsageFlags::VERTEX_BUFFER;
        let vertex = fill(&device, &mut slot_buffers.vertices, vertices, usage, "ui vertices")?;
        let index = fill(
            &device,
            &mut slot_buffers.indices,
            indices,
            vk::BufferUsageFlags::INDEX_BUFFER,
            "ui indices",
        )?;
        let staging = ensure(
            &device,
            &mut slot_buffers.staging,
            texels,
            vk::BufferUsageFlags::TRANSFER_SRC,
            "ui staging",
        )?;
        let mut copies = Vec::new();
        let mut offset = 0usize;
        if let Some(buffer) = slot_buffers.staging.as_mut() {
            for update in &ui.updates {
                let Some(texture) = self.textures.get(&update.id) else { continue };
                let [x, y] = update.pos.unwrap_or([0, 0]);
                let (tw, th) = (texture.image.desc.width, texture.image.desc.height);
                let inside = u64::from(x) + u64::from(update.size[0]) <= u64::from(tw)
                    && u64::from(y) + u64::from(update.size[1]) <= u64::from(th);
                if !inside {
                    tracing::warn!("UI texture {}: an update outside the texture, dropped", update.id);
                    continue;
                }
                buffer.write(offset, &update.rgba);
                let after_copy = copies.iter().any(|c: &UiCopy| c.image == texture.image.raw);
                copies.push(UiCopy {
                    image: texture.image.raw,
                    region: region(offset, [x, y], update.size),
                    after_copy,
                });
                offset += update.rgba.len();
            }
        }
        let ppp = if ui.pixels_per_point.is_finite() && ui.pixels_per_point > 0.0 {
            ui.pixels_per_point
        } else {
            1.0
        };
        let draws = ui.meshes.iter().filter_map(|m| {
            let scissor = scissor(m.clip, ppp, window)?;
            Some(UiDraw {
                texture: m.texture,
                scissor,
                first_index: m.indices.start,
                index_count: m.indices.end - m.indices.start,
                base_vertex: i32::try_from(m.base_vertex).ok()?,
            })
        });
        let screen_points = [window.width as f32 / ppp, window.height as f32 / ppp];
        Ok(UiPrepared {
            vertices: vertex,
            indices: index,
            staging,
            copies,
            draws: draws.collect(),
            constants: UiConstants { screen_points, srgb_target: if srgb { 1.0 } else { 0.0 }, _pad: 0.0 },
        })
    }

    /// Records the upload pass's copies (outside any rendering scope; the graph's barrier made
    /// every destination a transfer destination).
    pub(crate) fn record_uploads(&self, cmd: vk::CommandBuffer, prepared: &UiPrepared) {
        let raw = &self.device.raw;
        for copy in &prepared.copies {
            if copy.after_copy {
                let barrier = [vk::MemoryBarrier2::default()
                    .src_stage_mask(vk::PipelineStageFlags2::COPY)
                    .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                    .dst_stage_mask(vk::PipelineStageFlags2::COPY)
                    .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)];
                // SAFETY: outside any rendering scope.
                unsafe {
                    raw.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&barrier))
                };
            }
            // SAFETY: the staging buffer holds the region's texels; the image is a transfer
            // destination (the pass's barrier).
            unsafe {
                raw.cmd_copy_buffer_to_image(
                    cmd,
                    prepared.staging,
                    copy.image,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &[copy.region],
                )
            };
        }
    }

    /// Records the UI pass's draws into `cmd`, a secondary inside the pass's rendering scope;
    /// `sets[i]` is the set of draw i's texture (`None`: the draw is skipped).
    pub(crate) fn record(
        &self,
        cmd: vk::CommandBuffer,
        pipeline: vk::Pipeline,
        prepared: &UiPrepared,
        sets: &[Option<vk::DescriptorSet>],
        extent: vk::Extent2D,
    ) {
        let raw = &self.device.raw;
        crate::passes::set_viewport(raw, cmd, extent);
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        // SAFETY: `cmd` is a secondary begun for the window's format; the buffers hold this
        // frame's vertices and indices and live until the slot's next frame.
        unsafe {
            raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
            raw.cmd_set_cull_mode(cmd, vk::CullModeFlags::NONE);
            raw.cmd_set_front_face(cmd, vk::FrontFace::COUNTER_CLOCKWISE);
            raw.cmd_push_constants(cmd, self.layout.raw, stages, 0, bytemuck::bytes_of(&prepared.constants));
            raw.cmd_bind_vertex_buffers(cmd, 0, &[prepared.vertices], &[0]);
            raw.cmd_bind_index_buffer(cmd, prepared.indices, 0, vk::IndexType::UINT32);
        }
        let mut bound = None;
        for (draw, set) in prepared.draws.iter().zip(sets) {
            let Some(set) = *set else { continue };
            // SAFETY: as above; the set samples an image in shader-read layout.
            unsafe {
                if bound != Some(set) {
                    raw.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        self.layout.raw,
                        0,
                        &[set],
                        &[],
                    );
                    bound = Some(set);
                }
                raw.cmd_set_scissor(cmd, 0, &[draw.scissor]);
                raw.cmd_draw_indexed(cmd, draw.index_count, 1, draw.first_index, draw.base_vertex, 0);
            }
        }
    }

    /// Forgets textures the UI no longer uses; each image is destroyed once the frames that
    /// sampled it have finished.
    pub(crate) fn free(&mut self, ids: &[u64]) {
        for id in ids {
            self.textures.remove(id);
        }
    }
}

/// A copy of `size` texels at `offset` in the staging buffer to `pos` in an image.
fn region(offset: usize, pos: [u32; 2], size: [u32; 2]) -> vk::BufferImageCopy {
    vk::BufferImageCopy {
        buffer_offset: offset as u64,
        buffer_row_length: 0,
        buffer_image_height: 0,
        image_subresource: vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        },
        image_offset: vk::Offset3D { x: pos[0] as i32, y: pos[1] as i32, z: 0 },
        image_extent: vk::Extent3D { width: size[0], height: size[1], depth: 1 },
    }
}

/// A clip rectangle in points as a scissor in the window's pixels; `None` when nothing of it
/// is on the window.
fn scissor(clip: [f32; 4], ppp: f32, window: vk::Extent2D) -> Option<vk::Rect2D> {
    if clip.iter().any(|c| c.is_nan()) {
        return None;
    }
    let (w, h) = (window.width as f32, window.height as f32);
    let x0 = (clip[0] * ppp).round().clamp(0.0, w);
    let y0 = (clip[1] * ppp).round().clamp(0.0, h);
    let x1 = (clip[2] * ppp).round().clamp(x0, w);
    let y1 = (clip[3] * ppp).round().clamp(y0, h);
    if !(x1 > x0 && y1 > y0) {
        return None;
    }
    Some(vk::Rect2D {
        offset: vk::Offset2D { x: x0 as i32, y: y0 as i32 },
        extent: vk::Extent2D { width: (x1 - x0) as u32, height: (y1 - y0) as u32 },
    })
}

/// `buffer` with room for `size` bytes: grown to the next power of two when too small (the old
/// one is destroyed once the frames using it have finished).
fn ensure(
    device: &Arc<Device>,
    buffer: &mut Option<Buffer>,
    size: usize,
    usage: vk::BufferUsageFlags,
    name: &str,
) -> VkResult<vk::Buffer> {
    let size = size.max(256) as u64;
    if buffer.as_ref().is_none_or(|b| b.desc.size < size) {
        let desc = BufferDesc::upload(size.next_power_of_two(), usage).name(name);
        *buffer = Some(Buffer::new(device, desc)?);
    }
    buffer.as_ref().map(|b| b.raw).ok_or(VkError::Graph(format!("{name}: no buffer")))
}

/// [`ensure`], then writes `data` at the start.
fn fill(
    device: &Arc<Device>,
    buffer: &mut Option<Buffer>,
    data: &[u8],
    usage: vk::BufferUsageFlags,
    name: &str,
) -> VkResult<vk::Buffer> {
    let raw = ensure(device, buffer, data.len(), usage, name)?;
    if let Some(b) = buffer.as_mut() {
        b.write(0, data);
    }
    Ok(raw)
}

#[cfg(test)]
mod tests {
    use super::*;

    const WINDOW: vk::Extent2D = vk::Extent2D { width: 200, height: 100 };

    #[test]
    fn scissors_are_the_clip_in_pixels_cut_to_the_window() {
        let s = scissor([10.0, 5.0, 50.0, 25.0], 2.0, WINDOW).unwrap();
        assert_eq!((s.offset.x, s.offset.y, s.extent.width, s.extent.height), (20, 10, 80, 40));
        let s = scissor([f32::NEG_INFINITY, -100.0, f32::INFINITY, 1e9], 1.0, WINDOW).unwrap();
        assert_eq!((s.offset.x, s.offset.y, s.extent.width, s.extent.height), (0, 0, 200, 100));
    }

    #[test]
    fn empty_inverted_or_off_window_clips_draw_nothing() {
        assert!(scissor([10.0, 10.0, 10.0, 50.0], 1.0, WINDOW).is_none());
        assert!(scissor([50.0, 50.0, 10.0, 10.0], 1.0, WINDOW).is_none());
        assert!(scissor([300.0, 0.0, 400.0, 50.0], 1.0, WINDOW).is_none());
        assert!(scissor([f32::NAN, 0.0, 10.0, 10.0], 1.0, WINDOW).is_none());
    }
}
