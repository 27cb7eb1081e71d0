//! Per-frame-slot resources: the primary command buffer, the frame's uniforms, instance data and
//! descriptor sets, the transient images, and each worker's command pool for secondaries.

use super::lights::SlotLights;
use super::set_cache::SetCache;
use crate::context::Device;
use crate::error::{VkError, VkResult};
use crate::instances::FrameInstances;
use crate::passes::frame_set::{write_frame_set, FrameSetContents, FrameUniforms};
use crate::resources::{Buffer, BufferDesc};
use ash::vk;
use std::sync::Arc;

/// Descriptor sets one pool of a slot holds: the frame set plus one per post pass, and more
/// pools are added if a slot ever needs more.
const SETS_PER_FRAME: u32 = 64;

fn create_pool(device: &Device, name: &str) -> VkResult<vk::CommandPool> {
    // SAFETY: plain object creation; each pool is used by one thread at a time (see owners).
    let pool = unsafe {
        device.raw.create_command_pool(
            &vk::CommandPoolCreateInfo::default()
                .queue_family_index(device.queue_family)
                .flags(vk::CommandPoolCreateFlags::TRANSIENT),
            None,
        )
    }
    .map_err(VkError::call("vkCreateCommandPool"))?;
    device.set_name(pool, name);
    Ok(pool)
}

/// Resources of one frame in flight, reused once that frame's submission retired.
pub(super) struct FrameSlot {
    index: usize,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    pub uniforms: Buffer,
    /// The frame's instance records and each pass's instances (see `crate::instances`).
    pub instances: FrameInstances,
    descriptors: SetCache,
    /// The shaded lights and the light-culling pass's buffers.
    pub lights: SlotLights,
    /// The finite checks' counters (host-visible), made on the first frame that checks.
    pub finite_counts: Option<Buffer>,
    /// Host-visible copies of the shadow maps, one per map, kept and reused by every capture
    /// this slot records (a capture made while the shadow-map panel is open, every half second).
    pub shadow_captures: Vec<Buffer>,
    pub submitted: u64,
    /// Two timestamps per pass (begin, end) of the slot's last frame.
    pub timestamps: vk::QueryPool,
    /// (pass name, frame) of each timestamp pair written by the slot's last frame.
    pub timed_passes: Vec<(String, u64)>,
    device: Arc<Device>,
}

/// Passes a frame can time (two queries each).
pub(super) const MAX_TIMED_PASSES: u32 = 64;

impl FrameSlot {
    pub fn new(device: &Arc<Device>, index: usize) -> VkResult<FrameSlot> {
        let pool = create_pool(device, &format!("frame slot {index} primary pool"))?;
        // SAFETY: allocation from the pool just created.
        let cmd = unsafe {
            device.raw.allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(pool)
                    .level(vk::CommandBufferLevel::PRIMARY)
                    .command_buffer_count(1),
            )
        }
        .map_err(VkError::call("vkAllocateCommandBuffers"))?[0];
        device.set_name(cmd, &format!("frame slot {index} primary"));
        let uniforms = Buffer::new(
            device,
            BufferDesc::upload(
                std::mem::size_of::<FrameUniforms>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
            )
            .name(format!("frame uniforms (slot {index})")),
        )?;
        let descriptors = SetCache::new(
            device,
            SETS_PER_FRAME,
            &[
                // The frame sets' uniforms and shadow views.
                vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: 8 },
                vk::DescriptorPoolSize {
                    // The finite checks' counters, the instance set's two buffers, and a few
                    // light-cull sets' two each.
                    ty: vk::DescriptorType::STORAGE_BUFFER,
                    descriptor_count: coal_engine::plan::MAX_FINITE_CHECKS as u32 + 2 + 24,
                },
                // A few frame sets' lights, light grid and index list, and light-cull sets'
                // spheres.
                vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_TEXEL_BUFFER, descriptor_count: 32 },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    descriptor_count: SETS_PER_FRAME * 2,
                },
            ],
            &format!("frame slot {index} descriptors"),
        )?;
        // SAFETY: plain object creation.
        let timestamps = unsafe {
            device.raw.create_query_pool(
                &vk::QueryPoolCreateInfo::default()
                    .query_type(vk::QueryType::TIMESTAMP)
                    .query_count(MAX_TIMED_PASSES * 2),
                None,
            )
        }
        .map_err(VkError::call("vkCreateQueryPool"))?;
        device.set_name(timestamps, &format!("frame slot {index} timestamps"));
        Ok(FrameSlot {
            index,
            pool,
            cmd,
            uniforms,
            instances: FrameInstances::new(device, &format!("frame slot {index}"))?,
            lights: SlotLights::new(device, index)?,
            descriptors,
            finite_counts: None,
            shadow_captures: Vec::new(),
            submitted: 0,
            timestamps,
            timed_passes: Vec::new(),
            device: device.clone(),
        })
    }

    /// Hands last use's sets out again: the slot's previous frame has retired
    /// (`Renderer::begin_frame`).
    pub fn reset_descriptors(&mut self) {
        self.descriptors.recycle();
    }

    /// Set 0 of the lit passes, holding `contents`.
    pub fn frame_set(
        &self,
        device: &Device,
        layout: vk::DescriptorSetLayout,
        contents: &FrameSetContents,
    ) -> VkResult<vk::DescriptorSet> {
        let set = self.descriptors.take(layout, &format!("frame set (slot {})", self.index))?;
        write_frame_set(device, set, contents);
        Ok(set)
    }

    /// The light-culling pass's set: the slot's spheres, grid and index list (bindings 0..=2),
    /// once [`SlotLights::write`] has made them.
    pub fn light_cull_set(
        &self,
        device: &Device,
        layout: vk::DescriptorSetLayout,
    ) -> VkResult<Option<vk::DescriptorSet>> {
        let Some((spheres, buffers)) = self.lights.cull_bindings() else { return Ok(None) };
        let set = self.descriptors.take(layout, &format!("light cull set (slot {})", self.index))?;
        let spheres = [spheres];
        let infos =
            buffers.map(|buffer| [vk::DescriptorBufferInfo { buffer, offset: 0, range: vk::WHOLE_SIZE }]);
        let write = |binding: u32, ty: vk::DescriptorType| {
            vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(ty)
        };
        let mut writes = vec![write(0, vk::DescriptorType::UNIFORM_TEXEL_BUFFER).texel_buffer_view(&spheres)];
        for (b, info) in infos.iter().enumerate() {
            writes.push(write(1 + b as u32, vk::DescriptorType::STORAGE_BUFFER).buffer_info(info));
        }
        // SAFETY: the set is new; the buffers are alive for the frame.
        unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        Ok(Some(set))
    }

    /// The instance set of this frame: the slot's instance buffers, as [`FrameInstances::write`]
    /// left them.
    pub fn instance_set(&self, layout: vk::DescriptorSetLayout) -> VkResult<vk::DescriptorSet> {
        let set = self.descriptors.take(layout, &format!("instance set (slot {})", self.index))?;
        self.instances.write_set(set);
        Ok(set)
    }

    /// The finite check's set: the image (binding 0) and the slot's counters (binding 1).
    pub fn finite_set(
        &self,
        device: &Device,
        layout: vk::DescriptorSetLayout,
        image: (vk::ImageView, vk::Sampler),
    ) -> VkResult<vk::DescriptorSet> {
        let counts = self.finite_counts.as_ref().map_or(vk::Buffer::null(), |b| b.raw);
        let set = self.descriptors.take(layout, &format!("finite check set (slot {})", self.index))?;
        let image = [vk::DescriptorImageInfo {
            sampler: image.1,
            image_view: image.0,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }];
        let buffer = [vk::DescriptorBufferInfo { buffer: counts, offset: 0, range: vk::WHOLE_SIZE }];
        let writes = [
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&image),
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(1)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&buffer),
        ];
        // SAFETY: the set is new; the view, sampler and buffer are alive for the frame.
        unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        Ok(set)
    }

    /// A set of combined image samplers, binding i = `views[i]`, all in SHADER_READ_ONLY_OPTIMAL
    /// (post passes' inputs, the G-buffer).
    pub fn image_set(
        &self,
        device: &Device,
        layout: vk::DescriptorSetLayout,
        views: &[vk::ImageView],
        sampler: vk::Sampler,
    ) -> VkResult<vk::DescriptorSet> {
        let pairs: Vec<_> = views.iter().map(|&v| (v, sampler)).collect();
        self.image_set_samplers(device, layout, &pairs)
    }

    /// [`FrameSlot::image_set`] with a sampler per binding (the sky pass filters its skybox but
    /// reads depth texel by texel).
    pub fn image_set_samplers(
        &self,
        device: &Device,
        layout: vk::DescriptorSetLayout,
        bindings: &[(vk::ImageView, vk::Sampler)],
    ) -> VkResult<vk::DescriptorSet> {
        let set = self.descriptors.take(layout, &format!("image set (slot {})", self.index))?;
        let infos: Vec<[vk::DescriptorImageInfo; 1]> = bindings
            .iter()
            .map(|&(view, sampler)| {
                [vk::DescriptorImageInfo {
                    sampler,
                    image_view: view,
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                }]
            })
            .collect();
        let writes: Vec<_> = infos
            .iter()
            .enumerate()
            .map(|(i, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(i as u32)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(info)
            })
            .collect();
        // SAFETY: the set is new; the views and sampler are alive for the frame.
        unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        Ok(set)
    }

    /// Reads the pass timestamps of the slot's last frame (it has retired) as
    /// (pass, frame, begin ticks, end ticks).
    pub fn read_timestamps(&mut self, device: &Device) -> Vec<(String, u64, u64, u64)> {
        let count = self.timed_passes.len();
        if count == 0 {
            return Vec::new();
        }
        let mut ticks = vec![0u64; count * 2];
        // SAFETY: the frame that wrote these queries has finished (its slot was waited for).
        let ok = unsafe {
            device.raw.get_query_pool_results(self.timestamps, 0, &mut ticks, vk::QueryResultFlags::TYPE_64)
        };
        let passes = std::mem::take(&mut self.timed_passes);
        if ok.is_err() {
            return Vec::new();
        }
        passes
            .into_iter()
            .zip(ticks.chunks_exact(2))
            .map(|((name, frame), t)| (name, frame, t[0], t[1]))
            .collect()
    }

    /// Resets the primary's pool and begins the primary.
    pub fn begin(&mut self, device: &Device) -> VkResult<vk::CommandBuffer> {
        // SAFETY: the slot's previous submission retired, so the pool is idle.
        unsafe {
            device
                .raw
                .reset_command_pool(self.pool, vk::CommandPoolResetFlags::empty())
                .map_err(VkError::call("vkResetCommandPool"))?;
            device
                .raw
                .begin_command_buffer(
                    self.cmd,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .map_err(VkError::call("vkBeginCommandBuffer"))?;
        }
        Ok(self.cmd)
    }
}

impl Drop for FrameSlot {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
        // SAFETY: idle device; the command buffer is freed with its pool.
        unsafe {
            self.device.raw.destroy_command_pool(self.pool, None);
            self.device.raw.destroy_query_pool(self.timestamps, None);
        }
    }
}

/// One worker's command pool for one frame slot, with the secondaries it handed out, reused
/// every time the slot comes round.
pub(super) struct WorkerPools {
    pool: vk::CommandPool,
    buffers: Vec<vk::CommandBuffer>,
    used: usize,
    name: String,
    device: Arc<Device>,
}

impl WorkerPools {
    pub fn new(device: &Arc<Device>, slot: usize, worker: usize) -> VkResult<WorkerPools> {
        let name = format!("worker {worker} slot {slot}");
        Ok(WorkerPools {
            pool: create_pool(device, &format!("{name} secondary pool"))?,
            buffers: Vec::new(),
            used: 0,
            name,
            device: device.clone(),
        })
    }

    /// Resets the pool for a new frame of its slot (whose previous frame retired).
    pub fn reset(&mut self, device: &Device) -> VkResult<()> {
        // SAFETY: no secondary from this pool is pending execution.
        unsafe { device.raw.reset_command_pool(self.pool, vk::CommandPoolResetFlags::empty()) }
            .map_err(VkError::call("vkResetCommandPool"))?;
        self.used = 0;
        Ok(())
    }

    /// The next free secondary command buffer, allocated on first need.
    pub fn secondary(&mut self, device: &Device, pass: &str) -> VkResult<vk::CommandBuffer> {
        if self.used == self.buffers.len() {
            // SAFETY: the pool is only touched by the worker that owns it.
            let cmd = unsafe {
                device.raw.allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(self.pool)
                        .level(vk::CommandBufferLevel::SECONDARY)
                        .command_buffer_count(1),
                )
            }
            .map_err(VkError::call("vkAllocateCommandBuffers"))?[0];
            self.buffers.push(cmd);
        }
        let cmd = self.buffers[self.used];
        self.used += 1;
        device.set_name(cmd, &format!("{} {pass} #{}", self.name, self.used));
        Ok(cmd)
    }
}

impl Drop for WorkerPools {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
        // SAFETY: idle device; secondaries are freed with their pool.
        unsafe { self.device.raw.destroy_command_pool(self.pool, None) };
    }
}
