//! Images and their views, described by hashable values; texture upload.

use super::buffer::{Buffer, BufferDesc};
use crate::context::{Device, LiveObjects};
use crate::error::{VkError, VkResult};
use crate::sync::{image_barrier, image_barrier_raw, ImageAccess};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// What an image is. Hashable so transient images can be reused by description.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Texel format.
    pub format: vk::Format,
    /// Vulkan usage flags.
    pub usage: vk::ImageUsageFlags,
    /// Number of mip levels.
    pub mip_levels: u32,
    /// Number of array layers (6 for a cube).
    pub layers: u32,
    /// A cube map (views as `CUBE`).
    pub cube: bool,
    /// Debug name.
    pub name: String,
}

impl ImageDesc {
    /// A colour render target that can also be sampled and copied out.
    pub fn color_target(width: u32, height: u32, format: vk::Format) -> Self {
        ImageDesc {
            width,
            height,
            format,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT
                | vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::TRANSFER_SRC,
            mip_levels: 1,
            layers: 1,
            cube: false,
            name: String::from("color target"),
        }
    }

    /// A depth buffer.
    pub fn depth(width: u32, height: u32, format: vk::Format) -> Self {
        ImageDesc {
            width,
            height,
            format,
            usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            mip_levels: 1,
            layers: 1,
            cube: false,
            name: String::from("depth"),
        }
    }

    /// A sampled texture with `mip_levels` levels filled by transfers.
    pub fn texture(width: u32, height: u32, format: vk::Format, mip_levels: u32) -> Self {
        ImageDesc {
            width,
            height,
            format,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            mip_levels,
            layers: 1,
            cube: false,
            name: String::from("texture"),
        }
    }

    /// Sets the debug name.
    pub fn name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The aspect a view of this format covers.
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        format_aspect(self.format)
    }
}

/// The aspect of a format: depth for depth formats, colour otherwise.
pub fn format_aspect(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D16_UNORM | vk::Format::D32_SFLOAT | vk::Format::X8_D24_UNORM_PACK32 => {
            vk::ImageAspectFlags::DEPTH
        }
        vk::Format::D24_UNORM_S8_UINT | vk::Format::D32_SFLOAT_S8_UINT | vk::Format::D16_UNORM_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// A Vulkan image, its memory and a view of the whole resource.
pub struct Image {
    /// The Vulkan handle.
    pub raw: vk::Image,
    /// A view of every mip and layer.
    pub view: vk::ImageView,
    /// What it was created from.
    pub desc: ImageDesc,
    allocation: Option<Allocation>,
    device: Arc<Device>,
}

impl Image {
    /// Creates an image in the `UNDEFINED` layout, in memory of its own.
    pub fn new(device: &Arc<Device>, desc: ImageDesc) -> VkResult<Image> {
        UnboundImage::new(device, desc)?.own_memory(device)
    }

    /// Creates a sampled texture and uploads `mips` (tightly packed texels, level 0 first), leaving
    /// it in `SHADER_READ_ONLY_OPTIMAL`.
    pub fn with_mips(device: &Arc<Device>, desc: ImageDesc, mips: &[Vec<u8>]) -> VkResult<Image> {
        let desc = ImageDesc { mip_levels: mips.len().max(1) as u32, ..desc };
        let image = Image::new(device, desc)?;
        let total: usize = mips.iter().map(Vec::len).sum();
        let mut staging = staging_for(device, &image, total)?;
        let mut offsets = Vec::with_capacity(mips.len());
        let mut offset = 0usize;
        for data in mips {
            staging.write(offset, data);
            offsets.push(offset as u64);
            offset += data.len();
        }
        device.one_shot(&format!("upload {}", image.desc.name), |cmd| {
            image_barrier(device, cmd, &image, ImageAccess::Undefined, ImageAccess::TransferDst);
            record_level_copies(device, cmd, &image, staging.raw, &offsets);
            image_barrier(device, cmd, &image, ImageAccess::TransferDst, ImageAccess::SampledFragment);
        })?;
        Ok(image)
    }

    /// Whether the device can make mips of `format` with linear blits (optimal tiling).
    pub fn can_blit_mips(device: &Device, format: vk::Format) -> bool {
        // SAFETY: a query on the device's own physical device.
        let props =
            unsafe { device.instance.raw.get_physical_device_format_properties(device.physical, format) };
        let needed = vk::FormatFeatureFlags::BLIT_SRC
            | vk::FormatFeatureFlags::BLIT_DST
            | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR;
        props.optimal_tiling_features.contains(needed)
    }

    /// Creates a sampled texture with a full mip chain, uploads `level0` (tightly packed texels)
    /// and makes every further level on the device (see [`record_mip_blits`]), leaving it in
    /// `SHADER_READ_ONLY_OPTIMAL`. See [`Image::can_blit_mips`].
    pub fn with_generated_mips(device: &Arc<Device>, desc: ImageDesc, level0: &[u8]) -> VkResult<Image> {
        let image = Image::with_mip_chain(device, desc)?;
        let mut staging = staging_for(device, &image, level0.len())?;
        staging.write(0, level0);
        device.one_shot(&format!("upload {} and blit its mips", image.desc.name), |cmd| {
            image_barrier(device, cmd, &image, ImageAccess::Undefined, ImageAccess::TransferDst);
            record_level_copies(device, cmd, &image, staging.raw, &[0]);
            record_mip_blits(device, cmd, &image);
            image_barrier(device, cmd, &image, ImageAccess::TransferDst, ImageAccess::SampledFragment);
        })?;
        Ok(image)
    }

    /// Creates a sampled texture of `desc`'s size with every mip level down to 1x1, usable as a
    /// blit source and destination (for [`record_mip_blits`]).
    pub fn with_mip_chain(device: &Arc<Device>, desc: ImageDesc) -> VkResult<Image> {
        let levels = 32 - desc.width.max(desc.height).max(1).leading_zeros();
        let usage = desc.usage | vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST;
        Image::new(device, ImageDesc { mip_levels: levels, usage, ..desc })
    }

    /// Width and height as an extent.
    pub fn extent(&self) -> vk::Extent2D {
        vk::Extent2D { width: self.desc.width, height: self.desc.height }
    }
}

/// Records copies of `image`'s first `offsets.len()` levels, level n's tightly packed texels at
/// `offsets[n]` in `buffer`; the image must be a transfer destination.
pub fn record_level_copies(
    device: &Device,
    cmd: vk::CommandBuffer,
    image: &Image,
    buffer: vk::Buffer,
    offsets: &[u64],
) {
    let regions: Vec<vk::BufferImageCopy> = (offsets.iter().enumerate())
        .map(|(level, &offset)| {
            let (width, height) = mip_size(image, level as u32);
            vk::BufferImageCopy::default()
                .buffer_offset(offset)
                .image_subresource(color_layers(level as u32))
                .image_extent(vk::Extent3D { width: width as u32, height: height as u32, depth: 1 })
        })
        .collect();
    // SAFETY: the caller's contract: a transfer destination, and the buffer holds each level.
    unsafe {
        device.raw.cmd_copy_buffer_to_image(
            cmd,
            buffer,
            image.raw,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &regions,
        )
    };
}

/// Records the blits that make every level of `image` past the first from the one above it: a
/// linear blit each (a 2x2 box for even sides; sRGB formats filter in linear light). Every
/// level must be a transfer destination with level 0 written, and every level is one again
/// afterwards (each source level goes back from `TRANSFER_SRC`), so whoever tracks the image
/// as a whole sees the state it handed over.
pub fn record_mip_blits(device: &Device, cmd: vk::CommandBuffer, image: &Image) {
    let levels = image.desc.mip_levels;
    let range = |mip: u32, count: u32| vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: mip,
        level_count: count,
        base_array_layer: 0,
        layer_count: 1,
    };
    for mip in 1..levels {
        // The level above is complete: read it while this one is written.
        let above = range(mip - 1, 1);
        image_barrier_raw(device, cmd, image.raw, above, ImageAccess::TransferDst, ImageAccess::TransferSrc);
        let ((sw, sh), (dw, dh)) = (mip_size(image, mip - 1), mip_size(image, mip));
        let blit = vk::ImageBlit::default()
            .src_subresource(color_layers(mip - 1))
            .src_offsets([vk::Offset3D::default(), vk::Offset3D { x: sw, y: sh, z: 1 }])
            .dst_subresource(color_layers(mip))
            .dst_offsets([vk::Offset3D::default(), vk::Offset3D { x: dw, y: dh, z: 1 }]);
        // SAFETY: source and destination levels are in the layouts named, inside the image.
        unsafe {
            device.raw.cmd_blit_image(
                cmd,
                image.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                image.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[blit],
                vk::Filter::LINEAR,
            )
        };
    }
    if levels > 1 {
        let sources = range(0, levels - 1);
        image_barrier_raw(
            device,
            cmd,
            image.raw,
            sources,
            ImageAccess::TransferSrc,
            ImageAccess::TransferDst,
        );
    }
}

/// Width and height of `image`'s level `mip`, as blit offsets.
fn mip_size(image: &Image, mip: u32) -> (i32, i32) {
    ((image.desc.width >> mip).max(1) as i32, (image.desc.height >> mip).max(1) as i32)
}

/// Level `mip` of a colour image's only layer.
fn color_layers(mip: u32) -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: mip,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// A host-visible buffer of `bytes` to upload `image`'s texels from, named after it.
fn staging_for(device: &Arc<Device>, image: &Image, bytes: usize) -> VkResult<Buffer> {
    Buffer::new(
        device,
        BufferDesc::upload(bytes as u64, vk::BufferUsageFlags::TRANSFER_SRC)
            .name(format!("{} (staging)", image.desc.name)),
    )
}

/// An image created without memory: its requirements are known, and [`UnboundImage::bind`] or
/// [`UnboundImage::place`] gives it memory and a view. Destroyed at once if dropped unbound
/// (no submission can have used it).
pub struct UnboundImage {
    raw: vk::Image,
    /// What it was created from.
    pub desc: ImageDesc,
    /// Size, alignment and memory types it needs.
    pub requirements: vk::MemoryRequirements,
    device: Arc<Device>,
}

impl UnboundImage {
    /// Creates the image (no memory yet).
    pub fn new(device: &Arc<Device>, desc: ImageDesc) -> VkResult<UnboundImage> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D { width: desc.width.max(1), height: desc.height.max(1), depth: 1 })
            .mip_levels(desc.mip_levels.max(1))
            .array_layers(desc.layers.max(1))
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .flags(if desc.cube {
                vk::ImageCreateFlags::CUBE_COMPATIBLE
            } else {
                vk::ImageCreateFlags::empty()
            })
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info on a live device.
        let raw = unsafe { device.raw.create_image(&info, None) }.map_err(VkError::call("vkCreateImage"))?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.raw.get_image_memory_requirements(raw) };
        Ok(UnboundImage { raw, desc, requirements, device: device.clone() })
    }

    /// Gives the image memory of its own (freed with it).
    pub fn own_memory(self, device: &Arc<Device>) -> VkResult<Image> {
        let allocation = device
            .allocator()
            .allocate(&AllocationCreateDesc {
                name: &self.desc.name,
                requirements: self.requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|e| VkError::Allocation { name: self.desc.name.clone(), message: e.to_string() })?;
        // SAFETY: the memory handle stays valid while the allocation lives, which the image owns.
        let memory = unsafe { allocation.memory() };
        let offset = allocation.offset();
        self.bind(memory, offset, Some(allocation))
    }

    /// Places the image at `offset` in `block` (shared with other images whose lifetimes do not
    /// overlap); the block must outlive it.
    pub fn place(self, block: &MemoryBlock, offset: u64) -> VkResult<Image> {
        self.bind(block.memory, block.offset + offset, None)
    }

    /// Binds `memory` at `offset` and creates the view; `allocation`, if any, is owned (freed
    /// with the image).
    fn bind(self, memory: vk::DeviceMemory, offset: u64, allocation: Option<Allocation>) -> VkResult<Image> {
        let this = std::mem::ManuallyDrop::new(self);
        // SAFETY: moved out of a ManuallyDrop that is never used again, so each field is taken once.
        let (raw, desc, device) =
            unsafe { (this.raw, std::ptr::read(&this.desc), std::ptr::read(&this.device)) };
        let destroy = |device: &Device| {
            // SAFETY: never used by any submission.
            unsafe { device.raw.destroy_image(raw, None) };
        };
        // SAFETY: the memory satisfies the image's requirements at this offset (the caller's
        // allocation or placement).
        if let Err(e) = unsafe { device.raw.bind_image_memory(raw, memory, offset) } {
            destroy(&device);
            if let Some(allocation) = allocation {
                let _ = device.allocator().free(allocation);
            }
            return Err(VkError::call("vkBindImageMemory")(e));
        }
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(if desc.cube { vk::ImageViewType::CUBE } else { vk::ImageViewType::TYPE_2D })
            .format(desc.format)
            .subresource_range(full_range(&desc));
        // SAFETY: the image is bound; the range is its whole resource.
        let view = match unsafe { device.raw.create_image_view(&view_info, None) } {
            Ok(view) => view,
            Err(e) => {
                destroy(&device);
                if let Some(allocation) = allocation {
                    let _ = device.allocator().free(allocation);
                }
                return Err(VkError::call("vkCreateImageView")(e));
            }
        };
        device.set_name(raw, &desc.name);
        device.set_name(view, &format!("{} view", desc.name));
        LiveObjects::add(&device.live().images, 1);
        if let Some(a) = &allocation {
            LiveObjects::add(&device.live().bytes, a.size() as i64);
        }
        Ok(Image { raw, view, desc, allocation, device })
    }
}

impl Drop for UnboundImage {
    fn drop(&mut self) {
        // SAFETY: an unbound image cannot have been used by any command.
        unsafe { self.device.raw.destroy_image(self.raw, None) };
    }
}

/// One block of device memory that several images are placed in (transient aliasing); freed
/// once no submission can use it, after the images placed in it.
pub struct MemoryBlock {
    memory: vk::DeviceMemory,
    offset: u64,
    size: u64,
    allocation: Option<Allocation>,
    device: Arc<Device>,
}

impl MemoryBlock {
    /// Allocates `size` bytes aligned to `alignment` in a memory type of `type_bits`.
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        size: u64,
        alignment: u64,
        type_bits: u32,
    ) -> VkResult<MemoryBlock> {
        let requirements = vk::MemoryRequirements {
            size: size.max(1),
            alignment: alignment.max(1),
            memory_type_bits: type_bits,
        };
        let allocation = device
            .allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|e| VkError::Allocation { name: name.into(), message: e.to_string() })?;
        LiveObjects::add(&device.live().bytes, allocation.size() as i64);
        // SAFETY: the memory handle stays valid while the allocation lives (until our Drop).
        let memory = unsafe { allocation.memory() };
        Ok(MemoryBlock {
            memory,
            offset: allocation.offset(),
            size: allocation.size(),
            allocation: Some(allocation),
            device: device.clone(),
        })
    }

    /// Its size in bytes.
    pub fn size(&self) -> u64 {
        self.size
    }
}

impl Drop for MemoryBlock {
    fn drop(&mut self) {
        let allocation = self.allocation.take();
        self.device.retire(move |device| {
            if let Some(allocation) = allocation {
                LiveObjects::add(&device.live().bytes, -(allocation.size() as i64));
                let _ = device.allocator().free(allocation);
            }
        });
    }
}

/// Every mip and layer of an image.
pub fn full_range(desc: &ImageDesc) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: desc.aspect(),
        base_mip_level: 0,
        level_count: desc.mip_levels.max(1),
        base_array_layer: 0,
        layer_count: desc.layers.max(1),
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        let (raw, view, allocation) = (self.raw, self.view, self.allocation.take());
        self.device.retire(move |device| {
            // SAFETY: retire runs once no submission can use the image or its view.
            unsafe {
                device.raw.destroy_image_view(view, None);
                device.raw.destroy_image(raw, None);
            }
            if let Some(allocation) = allocation {
                LiveObjects::add(&device.live().bytes, -(allocation.size() as i64));
                let _ = device.allocator().free(allocation);
            }
            LiveObjects::add(&device.live().images, -1);
        });
    }
}
