//! A frame's instance data: what the mesh passes' vertex shaders read through
//! `gl_InstanceIndex` (shaders-glsl/instance.glsl).
//!
//! Two host-visible storage buffers per frame slot:
//! - **records**: one [`GpuInstance`] per draw of the frame (at the draw's index in
//!   `FrameScene::draws`), written once and read by every pass, shadow maps included;
//! - **draws**: every pass's `DisplayList::instances` (draw indices) one list after the other,
//!   list `i` from `first[i]` on.
//!
//! A `DrawInstanced { first, count }` of list `i` is recorded as one `vkCmdDrawIndexed` with
//! `count` instances from `first_instance = first[i] + first`. `gl_InstanceIndex` includes
//! `firstInstance` (Vulkan: InstanceIndex), so instance `k` of the draw reads
//! `records[draws[first_instance + k]]`: a group's copies and a single draw take the same path.
//!
//! Synchronization: nothing in the render graph. The CPU writes a slot's buffers before the
//! `vkQueueSubmit` of the frame that reads them, into host-coherent memory (gpu-allocator's
//! `CpuToGpu` location requires HOST_COHERENT), and a queue submission makes every host write
//! made before it available and visible to the device (Vulkan, "Host Write Ordering
//! Guarantees"), so no barrier is needed. A slot's buffers are rewritten only once its previous
//! frame has retired (`Renderer::begin_frame` waits for it), so the device never reads memory the
//! CPU is writing; a buffer outgrown is retired, not destroyed, while a frame may still read it.

use crate::context::Device;
use crate::error::VkResult;
use crate::pipelines::DescriptorSetLayout;
use crate::resources::{Buffer, BufferDesc};
use ash::vk;
use coal_engine::display_list::DisplayList;
use coal_engine::frame::{DrawItem, FrameScene};
use rayon::prelude::*;
use std::sync::Arc;

/// One draw as the vertex shaders see it: `Instance` in shaders-glsl/instance.glsl (std430,
/// 112 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuInstance {
    /// Object to world.
    pub model: [[f32; 4]; 4],
    /// Columns of the cofactor of the model's upper 3x3 (the normal matrix, exact for zero and
    /// negative scale); the first column's w is 1 when the draw receives shadows.
    pub normal: [[f32; 4]; 3],
}

impl GpuInstance {
    /// The record of `item`.
    pub fn of(item: &DrawItem) -> GpuInstance {
        let n = item.normal_matrix();
        let receives = if item.receives_shadows { 1.0 } else { 0.0 };
        GpuInstance {
            model: item.world.to_cols_array_2d(),
            normal: [
                n.x_axis.extend(receives).into(),
                n.y_axis.extend(0.0).into(),
                n.z_axis.extend(0.0).into(),
            ],
        }
    }
}

/// Where a list's instances start in the frame's draws buffer, with the set that holds it: what
/// a pass needs to record its instanced draws.
#[derive(Clone, Copy, Debug)]
pub struct InstanceBinding {
    /// The instance set (records at binding 0, draws at binding 1).
    pub set: vk::DescriptorSet,
    /// The list's first entry in the draws buffer (added to each draw's `first_instance`).
    pub first: u32,
}

/// The layout of the instance set: binding 0 the records, binding 1 the draw indices, both
/// read by vertex shaders.
pub fn instance_set_layout(device: &Arc<Device>) -> VkResult<DescriptorSetLayout> {
    let binding = |b| {
        vk::DescriptorSetLayoutBinding::default()
            .binding(b)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::VERTEX)
    };
    DescriptorSetLayout::new(device, &[binding(0), binding(1)], "instance set layout")
}

/// Records below which writing them on the calling thread is quicker than handing out work.
const PARALLEL_RECORDS: usize = 4096;

/// Entries both buffers start with, so a frame's first draws do not grow them.
const INITIAL_CAPACITY: usize = 256;

/// One frame slot's instance buffers, grown (to the next power of two) when a frame needs more.
pub struct FrameInstances {
    records: Buffer,
    draws: Buffer,
    name: String,
    device: Arc<Device>,
}

fn storage_buffer(device: &Arc<Device>, bytes: usize, name: String) -> VkResult<Buffer> {
    Buffer::new(device, BufferDesc::upload(bytes as u64, vk::BufferUsageFlags::STORAGE_BUFFER).name(name))
}

impl FrameInstances {
    /// Empty buffers named after `name` (the slot).
    pub fn new(device: &Arc<Device>, name: &str) -> VkResult<FrameInstances> {
        Ok(FrameInstances {
            records: storage_buffer(
                device,
                INITIAL_CAPACITY * size_of::<GpuInstance>(),
                format!("{name} instances"),
            )?,
            draws: storage_buffer(device, INITIAL_CAPACITY * 4, format!("{name} instance draws"))?,
            name: name.to_owned(),
            device: device.clone(),
        })
    }

    /// Writes the record of every draw of `frame` and the instances of every list of `lists`
    /// (records in parallel on `workers`, if given, when there are many); returns where each
    /// list's instances start. The frame that used these buffers last must have retired.
    pub fn write(
        &mut self,
        frame: &FrameScene,
        lists: &[DisplayList],
        workers: Option<&rayon::ThreadPool>,
    ) -> VkResult<Vec<u32>> {
        let record_bytes = frame.draws.len() * size_of::<GpuInstance>();
        let total: usize = lists.iter().map(|l| l.instances.len()).sum();
        // A list of another frame would make the shaders read past the records: a caller bug.
        let in_frame = |l: &DisplayList| l.instances.iter().all(|&i| (i as usize) < frame.draws.len());
        assert!(lists.iter().all(in_frame), "a display list draws a draw its frame does not have");
        if self.records.desc.size < record_bytes as u64 {
            let capacity = frame.draws.len().next_power_of_two() * size_of::<GpuInstance>();
            self.records = storage_buffer(&self.device, capacity, format!("{} instances", self.name))?;
        }
        if self.draws.desc.size < total as u64 * 4 {
            let capacity = total.next_power_of_two() * 4;
            self.draws = storage_buffer(&self.device, capacity, format!("{} instance draws", self.name))?;
        }
        let records: &mut [GpuInstance] =
            bytemuck::cast_slice_mut(&mut self.records.mapped_mut()[..record_bytes]);
        let fill = |(records, draws): (&mut [GpuInstance], &[DrawItem])| {
            records.iter_mut().zip(draws).for_each(|(r, d)| *r = GpuInstance::of(d));
        };
        match workers {
            Some(workers) if records.len() >= PARALLEL_RECORDS => {
                let per_task = records.len().div_ceil(workers.current_num_threads().max(1));
                let tasks = records.par_chunks_mut(per_task).zip(frame.draws.par_chunks(per_task));
                workers.install(|| tasks.for_each(fill));
            }
            _ => fill((records, &frame.draws)),
        }
        let draws: &mut [u32] = bytemuck::cast_slice_mut(&mut self.draws.mapped_mut()[..total * 4]);
        let mut first = Vec::with_capacity(lists.len());
        let mut at = 0;
        for list in lists {
            first.push(at as u32);
            draws[at..at + list.instances.len()].copy_from_slice(&list.instances);
            at += list.instances.len();
        }
        Ok(first)
    }

    /// Points `set` (of [`instance_set_layout`]) at the buffers: call after [`Self::write`],
    /// which may have replaced them.
    pub fn write_set(&self, set: vk::DescriptorSet) {
        let records =
            [vk::DescriptorBufferInfo { buffer: self.records.raw, offset: 0, range: vk::WHOLE_SIZE }];
        let draws = [vk::DescriptorBufferInfo { buffer: self.draws.raw, offset: 0, range: vk::WHOLE_SIZE }];
        let write = |binding, info| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(binding)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(info)
        };
        // SAFETY: no submission still using the set is pending (the caller's slot retired, or the
        // set is new); the buffers live until retired.
        unsafe { self.device.raw.update_descriptor_sets(&[write(0, &records), write(1, &draws)], &[]) };
    }
}
