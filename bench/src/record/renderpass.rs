//! The workload of wgpu's `renderpass` benchmark (wgpu/benches/benches/renderpass.rs) in raw
//! ash: 10,000 draws, each binding the pipeline, a set of 7 sampled textures, 2 vertex
//! buffers and an index buffer and drawing 3 indices, into a 1x1 RGBA8 sRGB target, over
//! 70,000 textures, 20,000 vertex buffers and 10,000 index buffers in shuffled order.

use super::{begin_secondary, call, end, ms, thread_pool, CommandPool};
use coal_engine::bench_stats::{ratio, Spread};
use coal_runtime::CliError;
use coal_vk::context::Device;
use coal_vk::pipelines::PipelineLayout;
use coal_vk::pipelines::{
    DescriptorPool, DescriptorSetLayout, GraphicsPipelineDesc, Pipeline, PipelineCache,
};
use coal_vk::resources::{Image, ImageDesc};
use coal_vk::sync::{image_barrier, ImageAccess};
use coal_vk::{vk, ShaderLibrary};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Draws of the full-size workload (`coal bench record --scale N` divides it).
pub(super) const DRAWS: usize = 10_000;
const TEXTURES_PER_DRAW: usize = 7;
const VERTEX_BUFFERS_PER_DRAW: usize = 2;
const FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;
/// Device memory blocks the 1x1 resources are packed into (a handful of allocations instead
/// of 90,000: drivers cap allocations at `maxMemoryAllocationCount`, often 4096).
const BLOCK: u64 = 64 << 20;

const VERTEX_SHADER: &str = "#version 450
layout(location = 0) in vec4 a;
layout(location = 1) in vec4 b;
void main() {
    // Both attributes are read; every vertex buffer holds the same triangle.
    gl_Position = vec4((a.xy + b.xy) * 0.5, 0.0, 1.0);
}
";

const FRAGMENT_SHADER: &str = "#version 450
#extension GL_EXT_samplerless_texture_functions : require
layout(set = 0, binding = 0) uniform texture2D t0;
layout(set = 0, binding = 1) uniform texture2D t1;
layout(set = 0, binding = 2) uniform texture2D t2;
layout(set = 0, binding = 3) uniform texture2D t3;
layout(set = 0, binding = 4) uniform texture2D t4;
layout(set = 0, binding = 5) uniform texture2D t5;
layout(set = 0, binding = 6) uniform texture2D t6;
layout(location = 0) out vec4 color;
void main() {
    ivec2 p = ivec2(0);
    color = (texelFetch(t0, p, 0) + texelFetch(t1, p, 0) + texelFetch(t2, p, 0) + texelFetch(t3, p, 0)
        + texelFetch(t4, p, 0) + texelFetch(t5, p, 0) + texelFetch(t6, p, 0)) / 7.0;
}
";

/// wyrand, seeded like wgpu's benchmark (0x8BADF00D), with a Fisher-Yates shuffle: the same
/// kind of fixed scattered order, not wgpu's exact permutation.
struct WyRand(u64);

impl WyRand {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0xa076_1d64_78bd_642f);
        let t = u128::from(self.0) * u128::from(self.0 ^ 0xe703_7ed1_a0b4_28db);
        ((t >> 64) ^ t) as u64
    }

    fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            items.swap(i, (self.next() % (i as u64 + 1)) as usize);
        }
    }
}

/// Device memory handed out in order from a few large blocks; freed all at once.
struct Arena {
    memory_type: u32,
    blocks: Vec<vk::DeviceMemory>,
    offset: u64,
}

impl Arena {
    fn place(
        &mut self,
        device: &Device,
        req: vk::MemoryRequirements,
    ) -> Result<(vk::DeviceMemory, u64), CliError> {
        let mut offset = self.offset.next_multiple_of(req.alignment.max(1));
        if self.blocks.is_empty() || offset + req.size > BLOCK {
            let info = vk::MemoryAllocateInfo::default()
                .allocation_size(BLOCK.max(req.size))
                .memory_type_index(self.memory_type);
            // SAFETY: plain allocation; freed in `RenderpassWorkload::drop`.
            let memory =
                unsafe { device.raw.allocate_memory(&info, None) }.map_err(call("vkAllocateMemory"))?;
            self.blocks.push(memory);
            offset = 0;
        }
        self.offset = offset + req.size;
        Ok((*self.blocks.last().unwrap_or(&vk::DeviceMemory::null()), offset))
    }
}

/// A memory type of `bits`, device-local when one is.
fn memory_type(device: &Device, bits: u32) -> u32 {
    // SAFETY: a query on the device's own physical device.
    let props = unsafe { device.instance.raw.get_physical_device_memory_properties(device.physical) };
    let allowed = |i: &u32| bits & (1 << i) != 0;
    let types = 0..props.memory_type_count;
    types
        .clone()
        .filter(allowed)
        .find(|&i| {
            props.memory_types[i as usize].property_flags.contains(vk::MemoryPropertyFlags::DEVICE_LOCAL)
        })
        .or_else(|| types.clone().find(allowed))
        .unwrap_or(0)
}

/// Every object of the workload, created once and reused by every measurement.
struct RenderpassWorkload {
    device: Arc<Device>,
    pipeline: Pipeline,
    layout: PipelineLayout,
    _set_layout: DescriptorSetLayout,
    _descriptors: DescriptorPool,
    /// One set of 7 textures per draw, in shuffled order.
    sets: Vec<vk::DescriptorSet>,
    images: Vec<(vk::Image, vk::ImageView)>,
    /// 2 per draw, shuffled.
    vertex_buffers: Vec<vk::Buffer>,
    /// 1 per draw, shuffled.
    index_buffers: Vec<vk::Buffer>,
    arenas: Vec<Arena>,
    target: Image,
}

impl RenderpassWorkload {
    fn new(device: &Arc<Device>, draws: usize) -> Result<RenderpassWorkload, CliError> {
        let d = &device.raw;
        let mut random = WyRand(0x8BAD_F00D);
        let texture_count = draws * TEXTURES_PER_DRAW;

        // Textures: 1x1, cleared to a colour below.
        let image_info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(FORMAT)
            .extent(vk::Extent3D { width: 1, height: 1, depth: 1 })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST);
        let mut images = Vec::with_capacity(texture_count);
        let mut image_arena: Option<Arena> = None;
        let range = vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        };
        for _ in 0..texture_count {
            // SAFETY: valid create infos; memory bound once, before any use.
            unsafe {
                let image = d.create_image(&image_info, None).map_err(call("vkCreateImage"))?;
                let req = d.get_image_memory_requirements(image);
                let arena = image_arena.get_or_insert_with(|| Arena {
                    memory_type: memory_type(device, req.memory_type_bits),
                    blocks: Vec::new(),
                    offset: 0,
                });
                let (memory, offset) = arena.place(device, req)?;
                d.bind_image_memory(image, memory, offset).map_err(call("vkBindImageMemory"))?;
                let view = d
                    .create_image_view(
                        &vk::ImageViewCreateInfo::default()
                            .image(image)
                            .view_type(vk::ImageViewType::TYPE_2D)
                            .format(FORMAT)
                            .subresource_range(range),
                        None,
                    )
                    .map_err(call("vkCreateImageView"))?;
                images.push((image, view));
            }
        }

        // Buffers: 3 vec4 vertices (a triangle over the pixel) and 3 u32 indices each.
        let vertex_bytes: Vec<u8> = [[-1.0f32, -1.0, 0.0, 1.0], [3.0, -1.0, 0.0, 1.0], [-1.0, 3.0, 0.0, 1.0]]
            .iter()
            .flatten()
            .flat_map(|f| f.to_ne_bytes())
            .collect();
        let index_bytes: Vec<u8> = [0u32, 1, 2].iter().flat_map(|i| i.to_ne_bytes()).collect();
        let mut buffer_arena: Option<Arena> = None;
        let mut make_buffer = |size: usize, usage: vk::BufferUsageFlags| -> Result<vk::Buffer, CliError> {
            let info = vk::BufferCreateInfo::default()
                .size(size as u64)
                .usage(usage | vk::BufferUsageFlags::TRANSFER_DST)
                .sharing_mode(vk::SharingMode::EXCLUSIVE);
            // SAFETY: valid create info; memory bound once, before any use.
            unsafe {
                let buffer = d.create_buffer(&info, None).map_err(call("vkCreateBuffer"))?;
                let req = d.get_buffer_memory_requirements(buffer);
                let arena = buffer_arena.get_or_insert_with(|| Arena {
                    memory_type: memory_type(device, req.memory_type_bits),
                    blocks: Vec::new(),
                    offset: 0,
                });
                let (memory, offset) = arena.place(device, req)?;
                d.bind_buffer_memory(buffer, memory, offset).map_err(call("vkBindBufferMemory"))?;
                Ok(buffer)
            }
        };
        let mut vertex_buffers = (0..draws * VERTEX_BUFFERS_PER_DRAW)
            .map(|_| make_buffer(vertex_bytes.len(), vk::BufferUsageFlags::VERTEX_BUFFER))
            .collect::<Result<Vec<_>, _>>()?;
        let mut index_buffers = (0..draws)
            .map(|_| make_buffer(index_bytes.len(), vk::BufferUsageFlags::INDEX_BUFFER))
            .collect::<Result<Vec<_>, _>>()?;

        // Contents: one submission clears every texture and fills every buffer.
        let to_barriers = |from: ImageAccess, to: ImageAccess| -> Vec<vk::ImageMemoryBarrier2<'static>> {
            let ((old, src_stage, src_access), (new, dst_stage, dst_access)) = (from.info(), to.info());
            images
                .iter()
                .map(|&(image, _)| {
                    vk::ImageMemoryBarrier2::default()
                        .src_stage_mask(src_stage)
                        .src_access_mask(src_access)
                        .dst_stage_mask(dst_stage)
                        .dst_access_mask(dst_access)
                        .old_layout(old)
                        .new_layout(new)
                        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .image(image)
                        .subresource_range(range)
                })
                .collect()
        };
        let to_clear = to_barriers(ImageAccess::Undefined, ImageAccess::TransferDst);
        let to_sampled = to_barriers(ImageAccess::TransferDst, ImageAccess::SampledFragment);
        device.one_shot("renderpass workload contents", |cmd| {
            // SAFETY: `cmd` is recording outside rendering; every image and buffer is bound.
            unsafe {
                d.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&to_clear));
                for (i, &(image, _)) in images.iter().enumerate() {
                    let shade = (i % 251) as f32 / 250.0;
                    let color = vk::ClearColorValue { float32: [shade, 1.0 - shade, 0.5, 1.0] };
                    d.cmd_clear_color_image(
                        cmd,
                        image,
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        &color,
                        &[range],
                    );
                }
                for &buffer in &vertex_buffers {
                    d.cmd_update_buffer(cmd, buffer, 0, &vertex_bytes);
                }
                for &buffer in &index_buffers {
                    d.cmd_update_buffer(cmd, buffer, 0, &index_bytes);
                }
                let buffer_barrier = [vk::MemoryBarrier2::default()
                    .src_stage_mask(vk::PipelineStageFlags2::TRANSFER)
                    .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                    .dst_stage_mask(vk::PipelineStageFlags2::VERTEX_INPUT)
                    .dst_access_mask(vk::AccessFlags2::VERTEX_ATTRIBUTE_READ | vk::AccessFlags2::INDEX_READ)];
                d.cmd_pipeline_barrier2(
                    cmd,
                    &vk::DependencyInfo::default()
                        .memory_barriers(&buffer_barrier)
                        .image_memory_barriers(&to_sampled),
                );
            }
        })?;

        // Descriptor sets: 7 consecutive textures of the shuffled list each, then shuffled.
        let bindings: Vec<_> = (0..TEXTURES_PER_DRAW as u32)
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b)
                    .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            })
            .collect();
        let set_layout = DescriptorSetLayout::new(device, &bindings, "renderpass workload set layout")?;
        let descriptors = DescriptorPool::new(
            device,
            draws as u32,
            &[vk::DescriptorPoolSize {
                ty: vk::DescriptorType::SAMPLED_IMAGE,
                descriptor_count: texture_count as u32,
            }],
            "renderpass workload descriptor pool",
        )?;
        let layouts = vec![set_layout.raw; draws];
        let info =
            vk::DescriptorSetAllocateInfo::default().descriptor_pool(descriptors.raw).set_layouts(&layouts);
        // SAFETY: the pool holds exactly draws sets of this layout.
        let mut sets =
            unsafe { d.allocate_descriptor_sets(&info) }.map_err(call("vkAllocateDescriptorSets"))?;
        let mut views: Vec<vk::ImageView> = images.iter().map(|i| i.1).collect();
        random.shuffle(&mut views);
        let infos: Vec<vk::DescriptorImageInfo> = views
            .iter()
            .map(|&view| vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            })
            .collect();
        // One write per set: its 7 bindings share type and stages, so the update rolls over.
        let writes: Vec<_> = sets
            .iter()
            .zip(infos.chunks_exact(TEXTURES_PER_DRAW))
            .map(|(&set, infos)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(0)
                    .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
                    .image_info(infos)
            })
            .collect();
        // SAFETY: the sets are new; the views are in SHADER_READ_ONLY_OPTIMAL from now on.
        unsafe { d.update_descriptor_sets(&writes, &[]) };
        random.shuffle(&mut sets);
        random.shuffle(&mut vertex_buffers);
        random.shuffle(&mut index_buffers);

        let shaders = ShaderLibrary::from_sources([
            ("renderpass.vert".to_string(), VERTEX_SHADER.to_string()),
            ("renderpass.frag".to_string(), FRAGMENT_SHADER.to_string()),
        ]);
        let vertex = shaders.module(device, "renderpass.vert", &[])?;
        let fragment = shaders.module(device, "renderpass.frag", &[])?;
        let layout = PipelineLayout::new(device, &[set_layout.raw], &[], "renderpass workload layout")?;
        let vertex_bindings: Vec<_> = (0..VERTEX_BUFFERS_PER_DRAW as u32)
            .map(|b| vk::VertexInputBindingDescription {
                binding: b,
                stride: 16,
                input_rate: vk::VertexInputRate::VERTEX,
            })
            .collect();
        let vertex_attributes: Vec<_> = (0..VERTEX_BUFFERS_PER_DRAW as u32)
            .map(|b| vk::VertexInputAttributeDescription {
                location: b,
                binding: b,
                format: vk::Format::R32G32B32A32_SFLOAT,
                offset: 0,
            })
            .collect();
        let cache = PipelineCache::new(device, None)?;
        let pipeline = Pipeline::graphics(
            device,
            &cache,
            &layout,
            &GraphicsPipelineDesc {
                vertex: vertex.raw,
                fragment: Some(fragment.raw),
                vertex_bindings: &vertex_bindings,
                vertex_attributes: &vertex_attributes,
                color_formats: &[FORMAT],
                depth_format: vk::Format::UNDEFINED,
                depth_compare: vk::CompareOp::ALWAYS,
                depth_write: false,
                depth_bias: false,
                blend: coal_vk::pipelines::Blend::Replace,
                name: "renderpass workload pipeline",
            },
        )?;
        let target =
            Image::new(device, ImageDesc::color_target(1, 1, FORMAT).name("renderpass workload target"))?;
        let arenas = image_arena.into_iter().chain(buffer_arena).collect();
        Ok(RenderpassWorkload {
            device: device.clone(),
            pipeline,
            layout,
            _set_layout: set_layout,
            _descriptors: descriptors,
            sets,
            images,
            vertex_buffers,
            index_buffers,
            arenas,
            target,
        })
    }

    /// Records `draws` into `cmd`, each with every bind of wgpu's benchmark.
    fn record(&self, cmd: vk::CommandBuffer, draws: Range<usize>) -> Result<(), CliError> {
        let d = &self.device.raw;
        begin_secondary(&self.device, cmd, &[FORMAT], vk::Format::UNDEFINED)?;
        let extent = vk::Extent2D { width: 1, height: 1 };
        // SAFETY: `cmd` is recording for this format; every handle lives as long as `self`.
        unsafe {
            // Dynamic state once per secondary, as wgpu sets it once per pass.
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline.raw);
            d.cmd_set_viewport(
                cmd,
                0,
                &[vk::Viewport { x: 0.0, y: 0.0, width: 1.0, height: 1.0, min_depth: 0.0, max_depth: 1.0 }],
            );
            d.cmd_set_scissor(cmd, 0, &[vk::Rect2D { offset: vk::Offset2D::default(), extent }]);
            // No culling: every draw covers the pixel, so the fragment shader really samples.
            d.cmd_set_cull_mode(cmd, vk::CullModeFlags::NONE);
            d.cmd_set_front_face(cmd, vk::FrontFace::CLOCKWISE);
            for i in draws {
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline.raw);
                d.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    self.layout.raw,
                    0,
                    &[self.sets[i]],
                    &[],
                );
                for slot in 0..VERTEX_BUFFERS_PER_DRAW {
                    let buffer = self.vertex_buffers[i * VERTEX_BUFFERS_PER_DRAW + slot];
                    d.cmd_bind_vertex_buffers(cmd, slot as u32, &[buffer], &[0]);
                }
                d.cmd_bind_index_buffer(cmd, self.index_buffers[i], 0, vk::IndexType::UINT32);
                d.cmd_draw_indexed(cmd, 3, 1, 0, 0, 0);
            }
        }
        end(&self.device, cmd)
    }

    /// Records the primary (target transition, rendering scope executing `secondaries`),
    /// submits it and waits.
    fn submit(&self, primary: vk::CommandBuffer, secondaries: &[vk::CommandBuffer]) -> Result<(), CliError> {
        let d = &self.device.raw;
        let colors = [vk::RenderingAttachmentInfo::default()
            .image_view(self.target.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)];
        let info = vk::RenderingInfo::default()
            .flags(vk::RenderingFlags::CONTENTS_SECONDARY_COMMAND_BUFFERS)
            .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent: self.target.extent() })
            .layer_count(1)
            .color_attachments(&colors);
        // SAFETY: the primary's pool was reset; the previous frame was waited for, so the
        // target's contents may be discarded.
        unsafe {
            d.begin_command_buffer(
                primary,
                &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .map_err(call("vkBeginCommandBuffer"))?;
            image_barrier(
                &self.device,
                primary,
                &self.target,
                ImageAccess::Undefined,
                ImageAccess::ColorAttachment,
            );
            d.cmd_begin_rendering(primary, &info);
            d.cmd_execute_commands(primary, secondaries);
            d.cmd_end_rendering(primary);
        }
        end(&self.device, primary)?;
        let value = self.device.submit(&[primary], &[], &[], "renderpass workload")?;
        self.device.wait_for(value)?;
        Ok(())
    }
}

impl Drop for RenderpassWorkload {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
        let d = &self.device.raw;
        // SAFETY: the device is idle, so nothing uses these objects any more.
        unsafe {
            for &(image, view) in &self.images {
                d.destroy_image_view(view, None);
                d.destroy_image(image, None);
            }
            for &buffer in self.vertex_buffers.iter().chain(&self.index_buffers) {
                d.destroy_buffer(buffer, None);
            }
            for arena in &self.arenas {
                for &memory in &arena.blocks {
                    d.free_memory(memory, None);
                }
            }
        }
    }
}

/// Table 4's figures and text.
pub(super) struct RenderpassReport {
    pub report: String,
    pub record_single: Duration,
    pub record_multi: Duration,
}

/// Creates the workload once, then times recording and record + submit + wait on 1 thread
/// (one secondary) and on 2 (two secondaries of 5,000 draws), `rounds` each after a warm-up.
pub(super) fn run(device: &Arc<Device>, rounds: usize, draws: usize) -> Result<RenderpassReport, CliError> {
    let t = Instant::now();
    let workload = RenderpassWorkload::new(device, draws)?;
    let setup = t.elapsed();
    let blocks: usize = workload.arenas.iter().map(|a| a.blocks.len()).sum();
    let workers = thread_pool(2)?;
    let pools: Vec<Mutex<CommandPool>> =
        (0..2).map(|_| CommandPool::new(device).map(Mutex::new)).collect::<Result<_, _>>()?;
    let mut primary_pool = CommandPool::new(device)?;
    // (threads, record times, record + submit + wait times); the two take turns each round
    // so a noisy moment of the machine hits both alike.
    let mut rows: Vec<(usize, Vec<Duration>, Vec<Duration>)> =
        [1usize, 2].into_iter().map(|t| (t, Vec::new(), Vec::new())).collect();
    for round in 0..=rounds {
        for (threads, record, whole) in &mut rows {
            let parts: Vec<Range<usize>> =
                (0..*threads).map(|k| k * draws / *threads..(k + 1) * draws / *threads).collect();
            for pool in &pools {
                pool.lock().unwrap_or_else(|e| e.into_inner()).reset()?;
            }
            primary_pool.reset()?;
            let primary = primary_pool.next(vk::CommandBufferLevel::PRIMARY)?;
            let t = Instant::now();
            let secondaries: Vec<vk::CommandBuffer> = workers.install(|| {
                parts
                    .par_iter()
                    .map(|draws| {
                        let worker = rayon::current_thread_index().unwrap_or(0) % pools.len();
                        let mut pool = pools[worker].lock().unwrap_or_else(|e| e.into_inner());
                        let cmd = pool.next(vk::CommandBufferLevel::SECONDARY)?;
                        workload.record(cmd, draws.clone())?;
                        Ok(cmd)
                    })
                    .collect::<Result<_, CliError>>()
            })?;
            let recorded = t.elapsed();
            workload.submit(primary, &secondaries)?;
            if round > 0 {
                record.push(recorded);
                whole.push(t.elapsed());
            }
        }
    }
    let rows: Vec<(usize, Spread, Spread)> = rows
        .into_iter()
        .map(|(t, record, whole)| (t, Spread::of_ms(&record), Spread::of_ms(&whole)))
        .collect();
    let mut report = format!(
        "4. wgpu `renderpass` workload in raw ash: {draws} draws, each binding the pipeline, a set of \
         {TEXTURES_PER_DRAW} sampled 1x1 textures, {VERTEX_BUFFERS_PER_DRAW} vertex buffers and an index \
         buffer, 3 indices, into a 1x1 RGBA8 sRGB target (nothing scaled down)\n"
    );
    report += &format!(
        "   resources: {} textures + {} vertex buffers + {} index buffers = {} in shuffled order \
         (wyrand seed 0x8BADF00D), {} descriptor sets, {blocks} memory blocks; created once in {:.0} ms \
         (not in the times below)\n",
        draws * TEXTURES_PER_DRAW,
        draws * VERTEX_BUFFERS_PER_DRAW,
        draws,
        draws * (TEXTURES_PER_DRAW + VERTEX_BUFFERS_PER_DRAW + 1),
        draws,
        ms(setup)
    );
    report += &format!(
        "   {rounds} rounds after 1 warm-up, the thread counts alternating; median (min-max)\n{:>8} {:>12} {:>24} {:>24}  {}\n",
        "threads", "secondaries", "record ms", "record+submit+wait ms", "1 thread's record over this"
    );
    for (threads, record, whole) in &rows {
        let over = if *threads == 1 { "-".to_owned() } else { ratio(record, &rows[0].1) };
        report += &format!(
            "{threads:>8} {threads:>12} {:>24} {:>24}  {over}\n",
            record.to_string(),
            whole.to_string()
        );
    }
    let seconds = |s: &Spread| Duration::from_secs_f64(s.median / 1e3);
    Ok(RenderpassReport { report, record_single: seconds(&rows[0].1), record_multi: seconds(&rows[1].1) })
}
