//! Materials on the device: one uniform block and one descriptor set each (set 1 of the passes
//! that draw meshes), and one sampler per distinct glTF sampler state.

use super::textures::SceneTextures;
use crate::context::Device;
use crate::error::VkResult;
use crate::pipelines::DescriptorPool;
use crate::renderer::FRAMES_IN_FLIGHT;
use crate::resources::{Buffer, BufferDesc, Image, ImageDesc, Sampler, SamplerDesc};
use ash::vk;
use coal_engine::frame::{MaterialAsset, SceneAssets, TextureSlot};
use coal_engine::material::{AlphaMode, LightModel};
use coal_engine::texture::sampling::{Filter, SamplerState, Wrap};
use std::collections::HashMap;
use std::sync::Arc;

/// Binding of each texture slot in the material set, indexed like [`TextureSlot::ALL`];
/// binding 1 is the uniform block. Must match shaders-glsl/material.glsl.
pub const SLOT_BINDINGS: [u32; TextureSlot::COUNT] = [0, 3, 2, 4, 5];

/// The material parameters as the shaders see them (std140; see material.glsl).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct MaterialUniforms {
    pub base_color: [f32; 4],
    /// Metallic, roughness, light model (0 PBR, 1 Blinn-Phong), normal scale.
    pub params: [f32; 4],
    /// Emissive factor, occlusion strength.
    pub emissive: [f32; 4],
    /// Alpha mode (0 opaque, 1 mask, 2 blend), cutoff, unused, unused.
    pub alpha: [f32; 4],
    /// Per slot two rows of its UV transform; `w` of the first row is the UV set, or -1 when
    /// the slot has no texture (the shader then skips the lookup).
    pub slots: [[f32; 4]; 2 * TextureSlot::COUNT],
}

impl MaterialUniforms {
    /// The block of `m`; `texture_count` is how many real textures the scene has (an index
    /// past it is a fallback, read as no texture).
    pub(crate) fn of(m: &MaterialAsset, texture_count: usize) -> MaterialUniforms {
        let material = &m.material;
        let light_model = match material.light_model {
            LightModel::Pbr => 0.0,
            LightModel::BlinnPhong => 1.0,
        };
        let (mode, cutoff) = match material.alpha_mode {
            AlphaMode::Opaque => (0.0, 0.0),
            AlphaMode::Mask { cutoff } => (1.0, cutoff),
            AlphaMode::Blend => (2.0, 0.0),
        };
        let mut slots = [[0.0; 4]; 2 * TextureSlot::COUNT];
        for slot in TextureSlot::ALL {
            let sampling = m.sampling(slot);
            let [r0, r1] = sampling.transform.rows();
            let present = m.texture(slot).is_some_and(|t| t < texture_count);
            let set = if present { f32::from(sampling.uv_set.min(1)) } else { -1.0 };
            slots[2 * slot as usize] = [r0[0], r0[1], r0[2], set];
            slots[2 * slot as usize + 1] = [r1[0], r1[1], r1[2], 0.0];
        }
        let [er, eg, eb] = material.emissive;
        MaterialUniforms {
            base_color: material.base_color,
            params: [material.metallic, material.roughness, light_model, material.normal_scale],
            emissive: [er, eg, eb, material.occlusion_strength],
            alpha: [mode, cutoff, 0.0, 0.0],
            slots,
        }
    }
}

/// The Vulkan sampler description of a material's sampler state.
fn sampler_desc(s: &SamplerState) -> SamplerDesc {
    let filter = |f: Filter| match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    };
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    let mipmap = match s.mipmaps {
        Some(Filter::Linear) => vk::SamplerMipmapMode::LINEAR,
        _ => vk::SamplerMipmapMode::NEAREST,
    };
    SamplerDesc {
        mag: filter(s.mag),
        min: filter(s.min),
        mipmap,
        mip_levels: s.mipmaps.is_some(),
        address: s.wrap.map(wrap),
        // Anisotropy only where the file asked for smooth minification across mips.
        anisotropy: s.min == Filter::Linear && s.mipmaps == Some(Filter::Linear),
        compare: None,
    }
}

/// Every material's uniform block, sampler and descriptor sets (one per frame slot, so that a
/// set is rewritten only while no frame in flight uses it), and which are double-sided.
pub(crate) struct GpuMaterials {
    /// `sets[slot][material]`.
    sets: Vec<Vec<vk::DescriptorSet>>,
    /// `stale[slot][material]`: the set shows a placeholder for a texture resident now.
    stale: Vec<Vec<bool>>,
    /// Per material, per texture slot: the texture (when it has one) and its sampler.
    bindings: Vec<[(Option<usize>, vk::Sampler); TextureSlot::COUNT]>,
    /// Indexed like the sets: back faces are drawn.
    pub double_sided: Vec<bool>,
    /// Indexed like the sets: alpha-masked.
    pub masked: Vec<bool>,
    /// Indexed like the sets: lit by the Blinn-Phong model (else PBR).
    pub blinn_phong: Vec<bool>,
    /// The uniform block's buffer and the stride between materials.
    buffer: (Buffer, u64),
    _samplers: HashMap<SamplerState, Sampler>,
    _pool: DescriptorPool,
}

/// The 1x1 views a material set shows where a slot has no texture, or one not resident yet.
pub(crate) struct Placeholders {
    /// White: no tint, full metalness and roughness factors, no occlusion, the emissive factor.
    white: Image,
    /// (0.5, 0.5, 1): the unbent normal.
    flat_normal: Image,
    /// Black: no emission while an emissive texture is on its way.
    black: Image,
}

impl Placeholders {
    /// Uploads the three placeholders.
    pub(crate) fn new(device: &Arc<Device>) -> VkResult<Placeholders> {
        let solid = |rgba: [u8; 4], name: &str| {
            let desc = ImageDesc::texture(1, 1, vk::Format::R8G8B8A8_UNORM, 1).name(name);
            Image::with_mips(device, desc, &[rgba.to_vec()])
        };
        Ok(Placeholders {
            white: solid([255; 4], "white placeholder")?,
            flat_normal: solid([128, 128, 255, 255], "flat normal placeholder")?,
            black: solid([0, 0, 0, 255], "black placeholder")?,
        })
    }

    /// What `slot` shows: `texture`'s image once resident, else its placeholder.
    fn view(&self, slot: TextureSlot, texture: Option<usize>, textures: &SceneTextures) -> vk::ImageView {
        match texture.filter(|&t| t < textures.entries.len()) {
            Some(t) if textures.is_resident(t) => textures.entries[t].image.view,
            _ if slot == TextureSlot::Normal => self.flat_normal.view,
            Some(_) if slot == TextureSlot::Emissive => self.black.view,
            _ => self.white.view,
        }
    }
}

impl GpuMaterials {
    /// Uploads the uniforms of `assets`' materials and writes their sets of `layout`, each
    /// texture as resident as `textures` says.
    pub(crate) fn upload(
        device: &Arc<Device>,
        assets: &SceneAssets,
        textures: &SceneTextures,
        placeholders: &Placeholders,
        layout: vk::DescriptorSetLayout,
    ) -> VkResult<GpuMaterials> {
        let texture_count = assets.textures.len();
        let align = device.properties.limits.min_uniform_buffer_offset_alignment.max(16) as usize;
        let stride = std::mem::size_of::<MaterialUniforms>().next_multiple_of(align);
        let mut bytes = vec![0u8; stride * assets.materials.len().max(1)];
        for (i, m) in assets.materials.iter().enumerate() {
            let uniforms = MaterialUniforms::of(m, texture_count);
            bytes[i * stride..i * stride + std::mem::size_of::<MaterialUniforms>()]
                .copy_from_slice(bytemuck::bytes_of(&uniforms));
        }
        let buffer = Buffer::with_data(
            device,
            BufferDesc::gpu(0, vk::BufferUsageFlags::UNIFORM_BUFFER).name("material uniforms"),
            &bytes,
        )?;
        let mut samplers = HashMap::new();
        for state in assets.materials.iter().flat_map(|m| m.sampling.iter().map(|s| s.sampler)) {
            if let std::collections::hash_map::Entry::Vacant(e) = samplers.entry(state) {
                e.insert(Sampler::new(device, sampler_desc(&state), &format!("material sampler {state:?}"))?);
            }
        }
        let bindings: Vec<_> = (assets.materials.iter())
            .map(|m| {
                TextureSlot::ALL.map(|slot| {
                    (m.texture(slot).filter(|&t| t < texture_count), samplers[&m.sampling(slot).sampler].raw)
                })
            })
            .collect();
        let count = (assets.materials.len() * FRAMES_IN_FLIGHT).max(1) as u32;
        let pool = DescriptorPool::new(
            device,
            count,
            &[
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    descriptor_count: TextureSlot::COUNT as u32 * count,
                },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: count },
            ],
            "material descriptor pool",
        )?;
        let mut sets = Vec::with_capacity(FRAMES_IN_FLIGHT);
        for slot in 0..FRAMES_IN_FLIGHT {
            let names =
                assets.materials.iter().map(|m| format!("material {} (slot {slot})", m.material.name));
            sets.push(names.map(|name| pool.allocate(layout, &name)).collect::<VkResult<Vec<_>>>()?);
        }
        let double_sided = assets.materials.iter().map(|m| m.material.double_sided).collect();
        let masked = assets.materials.iter().map(|m| m.material.alpha_cutoff().is_some()).collect();
        let blinn_phong =
            assets.materials.iter().map(|m| m.material.light_model == LightModel::BlinnPhong).collect();
        let materials = GpuMaterials {
            stale: vec![vec![false; bindings.len()]; FRAMES_IN_FLIGHT],
            sets,
            bindings,
            double_sided,
            masked,
            blinn_phong,
            buffer: (buffer, stride as u64),
            _samplers: samplers,
            _pool: pool,
        };
        for slot in 0..FRAMES_IN_FLIGHT {
            for m in 0..materials.bindings.len() {
                materials.write(device, slot, m, textures, placeholders);
            }
        }
        Ok(materials)
    }

    /// Material `material`'s set for frame slot `slot`.
    pub(crate) fn set(&self, slot: usize, material: usize) -> Option<vk::DescriptorSet> {
        self.sets.get(slot)?.get(material).copied()
    }

    /// Marks the sets of every material that samples one of `textures` (resident now, or no
    /// longer) stale.
    pub(crate) fn textures_resident(&mut self, textures: &[usize]) {
        for (m, bindings) in self.bindings.iter().enumerate() {
            if bindings.iter().any(|(t, _)| t.is_some_and(|t| textures.contains(&t))) {
                self.stale.iter_mut().for_each(|slot| slot[m] = true);
            }
        }
    }

    /// Rewrites frame slot `slot`'s stale sets. The slot's previous frame must have finished:
    /// its sets are not in use.
    pub(crate) fn refresh(
        &mut self,
        device: &Device,
        slot: usize,
        textures: &SceneTextures,
        placeholders: &Placeholders,
    ) {
        let Some(stale) = self.stale.get(slot) else { return };
        let stale: Vec<usize> = (0..stale.len()).filter(|&m| stale[m]).collect();
        for m in stale {
            self.write(device, slot, m, textures, placeholders);
            self.stale[slot][m] = false;
        }
    }

    /// Writes material `m`'s set of slot `slot`.
    fn write(
        &self,
        device: &Device,
        slot: usize,
        m: usize,
        textures: &SceneTextures,
        placeholders: &Placeholders,
    ) {
        let images = TextureSlot::ALL.map(|s| {
            let (texture, sampler) = self.bindings[m][s as usize];
            (placeholders.view(s, texture, textures), sampler)
        });
        let (buffer, stride) = &self.buffer;
        write_set(device, self.sets[slot][m], &images, (buffer.raw, m as u64 * stride));
    }
}

/// Writes a material's set: each slot's (view, sampler) at [`SLOT_BINDINGS`], the uniform
/// block at `uniforms.1` in buffer `uniforms.0` at binding 1.
fn write_set(
    device: &Device,
    set: vk::DescriptorSet,
    images: &[(vk::ImageView, vk::Sampler); TextureSlot::COUNT],
    uniforms: (vk::Buffer, u64),
) {
    let infos = images.map(|(image_view, sampler)| {
        [vk::DescriptorImageInfo {
            sampler,
            image_view,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }]
    });
    let buffer_info = [vk::DescriptorBufferInfo {
        buffer: uniforms.0,
        offset: uniforms.1,
        range: std::mem::size_of::<MaterialUniforms>() as u64,
    }];
    let mut writes: Vec<vk::WriteDescriptorSet> = infos
        .iter()
        .zip(SLOT_BINDINGS)
        .map(|(info, binding)| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(binding)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(info)
        })
        .collect();
    writes.push(
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(1)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .buffer_info(&buffer_info),
    );
    // SAFETY: no command buffer pending execution uses the set (a fresh one, or its slot's
    // frame has finished).
    unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
}

/// The material set layout: the uniform block at binding 1, a combined image sampler per
/// texture slot at [`SLOT_BINDINGS`].
pub fn material_set_bindings() -> Vec<vk::DescriptorSetLayoutBinding<'static>> {
    let mut bindings = vec![vk::DescriptorSetLayoutBinding::default()
        .binding(1)
        .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
        .descriptor_count(1)
        .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
    for binding in SLOT_BINDINGS {
        bindings.push(
            vk::DescriptorSetLayoutBinding::default()
                .binding(binding)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT),
        );
    }
    bindings
}

#[cfg(test)]
mod tests {
    use super::*;
    use coal_engine::material::Material;
    use coal_engine::texture::sampling::UvTransform;

    #[test]
    fn the_uniform_block_marks_each_present_slot_with_its_uv_set_and_the_rest_absent() {
        let mut m = MaterialAsset::new(Material { alpha_mode: AlphaMode::mask(0.3), ..Material::default() });
        m.occlusion_texture = Some(0);
        m.sampling[TextureSlot::Occlusion as usize].uv_set = 1;
        m.sampling[TextureSlot::Occlusion as usize].transform =
            UvTransform { offset: [0.5, 0.25], rotation: 0.0, scale: [2.0, 3.0] };
        // Index 7 is past the scene's one texture: a fallback, so no texture.
        m.emissive_texture = Some(7);
        let u = MaterialUniforms::of(&m, 1);
        let set = |slot: TextureSlot| u.slots[2 * slot as usize][3];
        assert_eq!(set(TextureSlot::Occlusion), 1.0);
        for slot in [
            TextureSlot::BaseColor,
            TextureSlot::MetallicRoughness,
            TextureSlot::Normal,
            TextureSlot::Emissive,
        ] {
            assert_eq!(set(slot), -1.0, "{slot:?}");
        }
        let o = 2 * TextureSlot::Occlusion as usize;
        assert_eq!((u.slots[o], u.slots[o + 1]), ([2.0, 0.0, 0.5, 1.0], [0.0, 3.0, 0.25, 0.0]));
        assert_eq!(u.alpha[..2], [1.0, 0.3]);
        assert_eq!(std::mem::size_of::<MaterialUniforms>(), 14 * 16, "std140: 14 vec4s");
    }
}
