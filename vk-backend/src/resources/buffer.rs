//! Buffers: a description, an allocation, deferred destruction.

use crate::context::{Device, LiveObjects};
use crate::error::{VkError, VkResult};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
pub use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// What a buffer is: size, usage, where its memory lives, and its debug name.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct BufferDesc {
    /// Size in bytes (at least 1).
    pub size: u64,
    /// Vulkan usage flags.
    pub usage: vk::BufferUsageFlags,
    /// Device-local, upload or readback memory.
    pub location: MemoryLocation,
    /// Debug name of the buffer and its allocation.
    pub name: String,
}

impl BufferDesc {
    /// A device-local buffer filled by a transfer.
    pub fn gpu(size: u64, usage: vk::BufferUsageFlags) -> Self {
        BufferDesc {
            size,
            usage: usage | vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuOnly,
            name: String::from("buffer"),
        }
    }

    /// A host-visible buffer the CPU writes every frame (uniforms) or once (staging).
    pub fn upload(size: u64, usage: vk::BufferUsageFlags) -> Self {
        BufferDesc { size, usage, location: MemoryLocation::CpuToGpu, name: String::from("upload buffer") }
    }

    /// A host-visible buffer the device copies into for the CPU to read.
    pub fn readback(size: u64) -> Self {
        BufferDesc {
            size,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
            name: String::from("readback buffer"),
        }
    }

    /// Sets the debug name.
    pub fn name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }
}

/// A Vulkan buffer and its memory. Dropping it retires both until the device is done with them.
pub struct Buffer {
    /// The Vulkan handle.
    pub raw: vk::Buffer,
    /// What it was created from.
    pub desc: BufferDesc,
    allocation: Option<Allocation>,
    device: Arc<Device>,
}

impl Buffer {
    /// Creates an uninitialised buffer.
    pub fn new(device: &Arc<Device>, desc: BufferDesc) -> VkResult<Buffer> {
        let info = vk::BufferCreateInfo::default()
            .size(desc.size.max(1))
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info on a live device.
        let raw =
            unsafe { device.raw.create_buffer(&info, None) }.map_err(VkError::call("vkCreateBuffer"))?;
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let allocation = device
            .allocator()
            .allocate(&AllocationCreateDesc {
                name: &desc.name,
                requirements,
                location: desc.location,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|e| {
                // SAFETY: the buffer was never bound or used.
                unsafe { device.raw.destroy_buffer(raw, None) };
                VkError::Allocation { name: desc.name.clone(), message: e.to_string() }
            })?;
        // SAFETY: the allocation satisfies the buffer's requirements and is not bound elsewhere.
        unsafe { device.raw.bind_buffer_memory(raw, allocation.memory(), allocation.offset()) }
            .map_err(VkError::call("vkBindBufferMemory"))?;
        device.set_name(raw, &desc.name);
        LiveObjects::add(&device.live().buffers, 1);
        LiveObjects::add(&device.live().bytes, allocation.size() as i64);
        Ok(Buffer { raw, desc, allocation: Some(allocation), device: device.clone() })
    }

    /// Creates a device-local buffer holding `data`, uploaded through a staging buffer.
    pub fn with_data(device: &Arc<Device>, desc: BufferDesc, data: &[u8]) -> VkResult<Buffer> {
        let desc = BufferDesc { size: data.len() as u64, ..desc };
        if desc.location != MemoryLocation::GpuOnly {
            let mut buffer = Buffer::new(device, desc)?;
            buffer.write(0, data);
            return Ok(buffer);
        }
        let buffer = Buffer::new(device, desc)?;
        let mut staging = Buffer::new(
            device,
            BufferDesc::upload(data.len() as u64, vk::BufferUsageFlags::TRANSFER_SRC)
                .name(format!("{} (staging)", buffer.desc.name)),
        )?;
        staging.write(0, data);
        device.one_shot(&format!("upload {}", buffer.desc.name), |cmd| {
            let region = vk::BufferCopy::default().size(data.len() as u64);
            // SAFETY: both buffers are live and large enough; `cmd` is recording.
            unsafe { device.raw.cmd_copy_buffer(cmd, staging.raw, buffer.raw, &[region]) };
        })?;
        Ok(buffer)
    }

    /// Copies `data` into a host-visible buffer at `offset`. Panics on device-local memory or
    /// when the data does not fit: both are caller bugs.
    pub fn write(&mut self, offset: usize, data: &[u8]) {
        let name = self.desc.name.clone();
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .unwrap_or_else(|| panic!("buffer {name} is not host-visible"));
        slice[offset..offset + data.len()].copy_from_slice(data);
    }

    /// The mapped bytes of a host-visible buffer, to write in place. Panics on device-local
    /// memory (a caller bug).
    pub fn mapped_mut(&mut self) -> &mut [u8] {
        let name = &self.desc.name;
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .unwrap_or_else(|| panic!("buffer {name} is not host-visible"))
    }

    /// The mapped bytes of a host-visible buffer.
    pub fn mapped(&self) -> &[u8] {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .unwrap_or_else(|| panic!("buffer {} is not host-visible", self.desc.name))
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        let raw = self.raw;
        let allocation = self.allocation.take();
        self.device.retire(move |device| {
            // SAFETY: retire runs once the device has finished every submission that could use it.
            unsafe { device.raw.destroy_buffer(raw, None) };
            if let Some(allocation) = allocation {
                LiveObjects::add(&device.live().bytes, -(allocation.size() as i64));
                let _ = device.allocator().free(allocation);
            }
            LiveObjects::add(&device.live().buffers, -1);
        });
    }
}
