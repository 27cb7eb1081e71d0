//! A scene's meshes, textures and materials on the device.

use crate::context::Device;
use crate::error::VkResult;
use crate::pipelines::DescriptorPool;
use crate::resources::{Buffer, BufferDesc, Image, ImageDesc, Sampler, SamplerDesc};
use ash::vk;
use coal_engine::frame::SceneAssets;
use coal_engine::texture::{ColorSpace, TextureData};
use std::sync::Arc;

/// A mesh's vertex and index buffers.
pub struct GpuMesh {
    /// Interleaved `coal_engine::mesh::Vertex` data.
    pub vertices: Buffer,
    /// `u32` indices.
    pub indices: Buffer,
    /// Number of indices.
    pub index_count: u32,
}

/// The material parameters as the shaders see them (std140).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct MaterialUniforms {
    pub base_color: [f32; 4],
    pub params: [f32; 4],
}

/// Everything of a [`SceneAssets`] uploaded: meshes, textures, one descriptor set per material.
pub struct GpuScene {
    /// Meshes, indexed like `SceneAssets::meshes`.
    pub meshes: Vec<GpuMesh>,
    /// Descriptor sets (set 1 of the forward pass), indexed like `SceneAssets::materials`.
    pub material_sets: Vec<vk::DescriptorSet>,
    /// The skybox, RGBA16F equirectangular, when the scene has one.
    pub skybox: Option<Image>,
    _textures: Vec<Image>,
    _material_buffer: Buffer,
    _sampler: Sampler,
    _pool: DescriptorPool,
}

impl GpuScene {
    /// Binds `mesh`'s vertex and index buffers (nothing for an unknown mesh).
    pub fn bind_mesh(&self, device: &ash::Device, cmd: vk::CommandBuffer, mesh: coal_engine::frame::MeshId) {
        if let Some(m) = self.meshes.get(mesh.0 as usize) {
            // SAFETY: `cmd` is recording; the buffers live as long as `self`.
            unsafe {
                device.cmd_bind_vertex_buffers(cmd, 0, &[m.vertices.raw], &[0]);
                device.cmd_bind_index_buffer(cmd, m.indices.raw, 0, vk::IndexType::UINT32);
            }
        }
    }

    /// The bound `mesh`, when there is one, it exists and it has triangles: what a
    /// `DrawInstanced` command draws.
    pub fn drawable(&self, mesh: Option<coal_engine::frame::MeshId>) -> Option<&GpuMesh> {
        self.meshes.get(mesh?.0 as usize).filter(|m| m.index_count > 0)
    }

    /// Uploads `assets`; materials get sets of `material_layout`.
    pub fn upload(
        device: &Arc<Device>,
        assets: &SceneAssets,
        material_layout: vk::DescriptorSetLayout,
    ) -> VkResult<GpuScene> {
        let meshes = upload_meshes(device, assets)?;
        let textures = upload_textures(device, assets)?;
        let skybox = match &assets.skybox {
            Some(sky) => {
                let bytes: Vec<u8> =
                    sky.texels.iter().flatten().flat_map(|&x| f32_to_f16_bits(x).to_le_bytes()).collect();
                let desc = ImageDesc::texture(sky.width, sky.height, vk::Format::R16G16B16A16_SFLOAT, 1)
                    .name("skybox");
                Some(Image::with_mips(device, desc, &[bytes])?)
            }
            None => None,
        };
        let sampler = Sampler::new(device, SamplerDesc::MATERIAL, "material sampler")?;
        let (white, flat_normal) = (textures.len() - 2, textures.len() - 1);
        let align = device.properties.limits.min_uniform_buffer_offset_alignment.max(16) as usize;
        let stride = std::mem::size_of::<MaterialUniforms>().next_multiple_of(align);
        let material_buffer = Buffer::with_data(
            device,
            BufferDesc::gpu(0, vk::BufferUsageFlags::UNIFORM_BUFFER).name("material uniforms"),
            &material_bytes(assets, stride, white),
        )?;
        let count = assets.materials.len().max(1) as u32;
        let pool = DescriptorPool::new(
            device,
            count,
            &[
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    descriptor_count: 2 * count,
                },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: count },
            ],
            "material descriptor pool",
        )?;
        let mut material_sets = Vec::with_capacity(assets.materials.len());
        for (i, m) in assets.materials.iter().enumerate() {
            let set = pool.allocate(material_layout, &format!("material {}", m.material.name))?;
            let base = textures[m.base_color_texture.filter(|&t| t < white).unwrap_or(white)].view;
            let normal = textures[m.normal_texture.filter(|&t| t < white).unwrap_or(flat_normal)].view;
            let uniforms = (material_buffer.raw, (i * stride) as u64);
            write_material_set(device, set, (base, normal), sampler.raw, uniforms);
            material_sets.push(set);
        }
        Ok(GpuScene {
            meshes,
            material_sets,
            skybox,
            _textures: textures,
            _material_buffer: material_buffer,
            _sampler: sampler,
            _pool: pool,
        })
    }
}

/// Vertex and index buffers of every mesh. An empty buffer is invalid: a mesh with no triangles
/// gets one dummy vertex and index, and draws nothing (index_count 0).
fn upload_meshes(device: &Arc<Device>, assets: &SceneAssets) -> VkResult<Vec<GpuMesh>> {
    let zeros = [0u8; 64];
    let mut meshes = Vec::with_capacity(assets.meshes.len());
    for mesh in &assets.meshes {
        let vertices: &[u8] = bytemuck::cast_slice(&mesh.vertices);
        let indices: &[u8] = bytemuck::cast_slice(&mesh.indices);
        meshes.push(GpuMesh {
            vertices: Buffer::with_data(
                device,
                BufferDesc::gpu(0, vk::BufferUsageFlags::VERTEX_BUFFER)
                    .name(format!("{} vertices", mesh.name)),
                if vertices.is_empty() { &zeros } else { vertices },
            )?,
            indices: Buffer::with_data(
                device,
                BufferDesc::gpu(0, vk::BufferUsageFlags::INDEX_BUFFER).name(format!("{} indices", mesh.name)),
                if indices.is_empty() { &zeros[..4] } else { indices },
            )?,
            index_count: mesh.indices.len() as u32,
        });
    }
    Ok(meshes)
}

/// The scene's textures with their mips, then two fallbacks: white (no base colour map) and a
/// flat normal.
fn upload_textures(device: &Arc<Device>, assets: &SceneAssets) -> VkResult<Vec<Image>> {
    let (white, flat) = (TextureData::solid([255; 4]), TextureData::solid([128, 128, 255, 255]));
    let mut textures = Vec::with_capacity(assets.textures.len() + 2);
    for texture in assets.textures.iter().chain([&white, &flat]) {
        let format = match texture.color_space {
            ColorSpace::Srgb => vk::Format::R8G8B8A8_SRGB,
            ColorSpace::Linear => vk::Format::R8G8B8A8_UNORM,
        };
        let desc = ImageDesc::texture(texture.width, texture.height, format, texture.mips.len() as u32)
            .name(texture.name.clone());
        textures.push(Image::with_mips(device, desc, &texture.mips)?);
    }
    Ok(textures)
}

/// Every material's uniforms, `stride` bytes apart (textures at or past `white` are fallbacks).
fn material_bytes(assets: &SceneAssets, stride: usize, white: usize) -> Vec<u8> {
    let mut bytes = vec![0u8; stride * assets.materials.len().max(1)];
    for (i, m) in assets.materials.iter().enumerate() {
        let light_model = match m.material.light_model {
            coal_engine::material::LightModel::Pbr => 0.0,
            coal_engine::material::LightModel::BlinnPhong => 1.0,
        };
        let normal_mapped = if m.normal_texture.is_some_and(|t| t < white) { 1.0 } else { 0.0 };
        let uniforms = MaterialUniforms {
            base_color: m.material.base_color,
            params: [m.material.metallic, m.material.roughness, light_model, normal_mapped],
        };
        bytes[i * stride..i * stride + std::mem::size_of::<MaterialUniforms>()]
            .copy_from_slice(bytemuck::bytes_of(&uniforms));
    }
    bytes
}

/// Writes a material's set: base colour (binding 0), uniforms at `uniforms.1` in buffer
/// `uniforms.0` (binding 1), normal map (binding 2).
fn write_material_set(
    device: &Device,
    set: vk::DescriptorSet,
    (base, normal): (vk::ImageView, vk::ImageView),
    sampler: vk::Sampler,
    uniforms: (vk::Buffer, u64),
) {
    let image = |view| {
        [vk::DescriptorImageInfo {
            sampler,
            image_view: view,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }]
    };
    let (base_info, normal_info) = (image(base), image(normal));
    let buffer_info = [vk::DescriptorBufferInfo {
        buffer: uniforms.0,
        offset: uniforms.1,
        range: std::mem::size_of::<MaterialUniforms>() as u64,
    }];
    let writes = [
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(0)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&base_info),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(1)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .buffer_info(&buffer_info),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(2)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&normal_info),
    ];
    // SAFETY: the set is freshly allocated and not in use by any command buffer.
    unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
}

/// The nearest half float to `x` (round to nearest even), saturating to the largest finite one;
/// NaN stays NaN. For uploading HDR data as RGBA16F.
pub(crate) fn f32_to_f16_bits(x: f32) -> u16 {
    let bits = x.to_bits();
    let sign = ((bits >> 16) & 0x8000) as u16;
    if x.is_nan() {
        return sign | 0x7e00;
    }
    let a = x.abs();
    if a >= 65520.0 {
        // 65504 is the largest half; everything that would round above it saturates.
        return sign | 0x7bff;
    }
    if a < 2f32.powi(-14) {
        // Zero or subnormal: a multiple of 2^-24.
        return sign | (a / 2f32.powi(-24)).round_ties_even() as u16;
    }
    let exponent = ((bits >> 23) & 0xff) as i32 - 127 + 15;
    let mantissa = bits & 0x7f_ffff;
    // Round the 23-bit mantissa to 10 bits, ties to even; a carry bumps the exponent.
    let round = mantissa + 0xfff + ((mantissa >> 13) & 1);
    let value = ((exponent as u32) << 10) + (round >> 13);
    sign | value as u16
}

#[cfg(test)]
mod tests {
    use super::f32_to_f16_bits;

    #[test]
    fn half_conversion_rounds_and_saturates() {
        assert_eq!(f32_to_f16_bits(0.0), 0);
        assert_eq!(f32_to_f16_bits(1.0), 0x3c00);
        assert_eq!(f32_to_f16_bits(-2.0), 0xc000);
        assert_eq!(f32_to_f16_bits(0.5), 0x3800);
        assert_eq!(f32_to_f16_bits(65504.0), 0x7bff);
        assert_eq!(f32_to_f16_bits(1e9), 0x7bff);
        assert_eq!(f32_to_f16_bits(f32::INFINITY), 0x7bff);
        assert_eq!(f32_to_f16_bits(2f32.powi(-24)), 1);
        assert_eq!(f32_to_f16_bits(2f32.powi(-26)), 0);
        assert_eq!(f32_to_f16_bits(1.0 + 2f32.powi(-11)), 0x3c00, "a tie rounds to even");
        assert_eq!(f32_to_f16_bits(1.0 + 3.0 * 2f32.powi(-11)), 0x3c02, "a tie rounds to even (up)");
        assert_eq!(f32_to_f16_bits(0.1), 0x2e66);
    }
}
