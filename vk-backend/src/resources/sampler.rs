//! Samplers described by hashable values.

use crate::context::Device;
use crate::error::{VkError, VkResult};
use ash::vk;
use std::sync::Arc;

/// How a texture is sampled. Hashable so samplers can be shared by description.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerDesc {
    /// Magnification filter.
    pub mag: vk::Filter,
    /// Minification filter.
    pub min: vk::Filter,
    /// Filter between mip levels.
    pub mipmap: vk::SamplerMipmapMode,
    /// Whether levels past the first are read at all (a glTF sampler without a mipmap filter
    /// reads only the first).
    pub mip_levels: bool,
    /// Addressing in u and v (w follows u).
    pub address: [vk::SamplerAddressMode; 2],
    /// Anisotropic filtering (used only when the device enabled it).
    pub anisotropy: bool,
    /// Depth comparison for shadow maps.
    pub compare: Option<vk::CompareOp>,
}

impl SamplerDesc {
    /// Trilinear, repeating, anisotropic: material textures.
    pub const MATERIAL: SamplerDesc = SamplerDesc {
        mag: vk::Filter::LINEAR,
        min: vk::Filter::LINEAR,
        mipmap: vk::SamplerMipmapMode::LINEAR,
        mip_levels: true,
        address: [vk::SamplerAddressMode::REPEAT; 2],
        anisotropy: true,
        compare: None,
    };
    /// Bilinear, clamped: full-screen passes.
    pub const LINEAR_CLAMP: SamplerDesc = SamplerDesc {
        mag: vk::Filter::LINEAR,
        min: vk::Filter::LINEAR,
        mipmap: vk::SamplerMipmapMode::NEAREST,
        mip_levels: true,
        address: [vk::SamplerAddressMode::CLAMP_TO_EDGE; 2],
        anisotropy: false,
        compare: None,
    };
    /// Nearest texel, clamped: exact reads of depth and G-buffer images.
    pub const NEAREST_CLAMP: SamplerDesc =
        SamplerDesc { mag: vk::Filter::NEAREST, min: vk::Filter::NEAREST, ..SamplerDesc::LINEAR_CLAMP };
}

/// A Vulkan sampler.
pub struct Sampler {
    /// The Vulkan handle.
    pub raw: vk::Sampler,
    /// What it was created from.
    pub desc: SamplerDesc,
    device: Arc<Device>,
}

impl Sampler {
    /// Creates a sampler; `name` becomes its debug name.
    pub fn new(device: &Arc<Device>, desc: SamplerDesc, name: &str) -> VkResult<Sampler> {
        let anisotropy = desc.anisotropy && device.max_anisotropy() > 1.0;
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(desc.mag)
            .min_filter(desc.min)
            .mipmap_mode(desc.mipmap)
            .address_mode_u(desc.address[0])
            .address_mode_v(desc.address[1])
            .address_mode_w(desc.address[0])
            .anisotropy_enable(anisotropy)
            .max_anisotropy(if anisotropy { device.max_anisotropy() } else { 1.0 })
            .compare_enable(desc.compare.is_some())
            .compare_op(desc.compare.unwrap_or(vk::CompareOp::ALWAYS))
            // 0.25, not 0: the spec's way to get the minification filter without mips.
            .max_lod(if desc.mip_levels { vk::LOD_CLAMP_NONE } else { 0.25 });
        // SAFETY: valid create info on a live device.
        let raw =
            unsafe { device.raw.create_sampler(&info, None) }.map_err(VkError::call("vkCreateSampler"))?;
        device.set_name(raw, name);
        Ok(Sampler { raw, desc, device: device.clone() })
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        let raw = self.raw;
        // SAFETY: destroyed once no submission can use it.
        self.device.retire(move |d| unsafe { d.raw.destroy_sampler(raw, None) });
    }
}
