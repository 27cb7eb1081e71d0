//! Samplers described by hashable values.

use crate::context::Device;
use crate::error::{VkError, VkResult};
use ash::vk;
use std::sync::Arc;

/// How a texture is sampled. Hashable so samplers can be shared by description.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerDesc {
    /// Magnification and minification filter.
    pub filter: vk::Filter,
    /// Filter between mip levels.
    pub mipmap: vk::SamplerMipmapMode,
    /// Addressing in u, v and w.
    pub address: vk::SamplerAddressMode,
    /// Anisotropic filtering (used only when the device enabled it).
    pub anisotropy: bool,
    /// Depth comparison for shadow maps.
    pub compare: Option<vk::CompareOp>,
}

impl SamplerDesc {
    /// Trilinear, repeating, anisotropic: material textures.
    pub const MATERIAL: SamplerDesc = SamplerDesc {
        filter: vk::Filter::LINEAR,
        mipmap: vk::SamplerMipmapMode::LINEAR,
        address: vk::SamplerAddressMode::REPEAT,
        anisotropy: true,
        compare: None,
    };
    /// Bilinear, clamped: full-screen passes.
    pub const LINEAR_CLAMP: SamplerDesc = SamplerDesc {
        filter: vk::Filter::LINEAR,
        mipmap: vk::SamplerMipmapMode::NEAREST,
        address: vk::SamplerAddressMode::CLAMP_TO_EDGE,
        anisotropy: false,
        compare: None,
    };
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
            .mag_filter(desc.filter)
            .min_filter(desc.filter)
            .mipmap_mode(desc.mipmap)
            .address_mode_u(desc.address)
            .address_mode_v(desc.address)
            .address_mode_w(desc.address)
            .anisotropy_enable(anisotropy)
            .max_anisotropy(if anisotropy { device.max_anisotropy() } else { 1.0 })
            .compare_enable(desc.compare.is_some())
            .compare_op(desc.compare.unwrap_or(vk::CompareOp::ALWAYS))
            .max_lod(vk::LOD_CLAMP_NONE);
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
