//! Texel buffers: a buffer and one typed view of it, which shaders read with `texelFetch`.
//!
//! Why not storage buffers: CPU devices (lavapipe) load a storage buffer element by element in
//! a loop over the SIMD lanes, each with its own bounds check, while a texel fetch is one
//! vector gather. For data every pixel reads many times (the lights, the culled light lists)
//! that is several times faster, and GPUs read texel buffers at least as fast.

use super::{Buffer, BufferDesc};
use crate::context::Device;
use crate::error::{VkError, VkResult};
use ash::vk;
use std::sync::Arc;

/// A buffer with a view of it as texels of one format. Dropping it retires both until the
/// device is done with them.
pub struct TexelBuffer {
    /// The view, for `UNIFORM_TEXEL_BUFFER` descriptors (retired before the buffer it views).
    pub view: vk::BufferView,
    /// The buffer.
    pub buffer: Buffer,
    device: Arc<Device>,
}

impl TexelBuffer {
    /// Creates a buffer from `desc` (with `UNIFORM_TEXEL_BUFFER` usage added) viewed as
    /// `format` texels over its whole size. Fails with the device's limit when more texels
    /// than it can view are asked for.
    pub fn new(
        device: &Arc<Device>,
        desc: BufferDesc,
        format: vk::Format,
        texel_bytes: u64,
    ) -> VkResult<TexelBuffer> {
        let texels = desc.size / texel_bytes.max(1);
        let limit = u64::from(device.properties.limits.max_texel_buffer_elements);
        if texels > limit {
            return Err(VkError::NoDevice(format!(
                "{}: {texels} texels, more than the {limit} a texel buffer of this device may hold",
                desc.name
            )));
        }
        let desc = BufferDesc { usage: desc.usage | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER, ..desc };
        let buffer = Buffer::new(device, desc)?;
        let info = vk::BufferViewCreateInfo::default()
            .buffer(buffer.raw)
            .format(format)
            .offset(0)
            .range(vk::WHOLE_SIZE);
        // SAFETY: the buffer is live and has UNIFORM_TEXEL_BUFFER usage; the range fits the
        // device's limit (checked above).
        let view = unsafe { device.raw.create_buffer_view(&info, None) }
            .map_err(VkError::call("vkCreateBufferView"))?;
        device.set_name(view, &buffer.desc.name);
        Ok(TexelBuffer { view, buffer, device: device.clone() })
    }
}

impl Drop for TexelBuffer {
    fn drop(&mut self) {
        let view = self.view;
        self.device.retire(move |device| {
            // SAFETY: retire runs once the device has finished every submission that could use it.
            unsafe { device.raw.destroy_buffer_view(view, None) };
        });
    }
}
