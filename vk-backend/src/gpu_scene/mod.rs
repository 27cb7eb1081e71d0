//! A scene's meshes, textures and materials on the device.

mod materials;

pub use materials::{material_set_bindings, SLOT_BINDINGS};

use crate::context::Device;
use crate::error::VkResult;
use crate::resources::{Buffer, BufferDesc, Image, ImageDesc};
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

/// Everything of a [`SceneAssets`] uploaded: meshes, textures, one descriptor set per material.
pub struct GpuScene {
    /// Meshes, indexed like `SceneAssets::meshes`.
    pub meshes: Vec<GpuMesh>,
    /// Descriptor sets (set 1 of the forward pass), indexed like `SceneAssets::materials`.
    pub material_sets: Vec<vk::DescriptorSet>,
    /// Indexed like the sets: the material's back faces are drawn, not culled.
    pub material_double_sided: Vec<bool>,
    /// Indexed like the sets: the material is alpha-masked (drawn through a discard).
    pub material_masked: Vec<bool>,
    /// The skybox, RGBA16F equirectangular, when the scene has one.
    pub skybox: Option<Image>,
    _textures: Vec<Image>,
    _materials: materials::GpuMaterials,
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

    /// Binds `material`'s descriptor set as set 1 of `layout` (the set every pass that draws
    /// materials puts them at); `false`, binding nothing, for an unknown material.
    pub fn bind_material(
        &self,
        device: &ash::Device,
        cmd: vk::CommandBuffer,
        layout: vk::PipelineLayout,
        material: coal_engine::frame::MaterialId,
    ) -> bool {
        let Some(&set) = self.material_sets.get(material.0 as usize) else { return false };
        // SAFETY: `cmd` is recording with a pipeline of `layout`; the set lives as long as `self`.
        unsafe {
            device.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, layout, 1, &[set], &[])
        };
        true
    }

    /// Whether `list` binds an alpha-masked material: its pass then needs the shader variant
    /// with the alpha test.
    pub fn binds_masked_material(&self, list: &coal_engine::display_list::DisplayList) -> bool {
        list.commands.iter().any(|c| match c {
            coal_engine::display_list::DrawCommand::BindMaterial(m) => {
                self.material_masked.get(m.0 as usize) == Some(&true)
            }
            _ => false,
        })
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
        let fallbacks = materials::Fallbacks {
            white: textures[textures.len() - 2].view,
            flat_normal: textures[textures.len() - 1].view,
        };
        let materials =
            materials::GpuMaterials::upload(device, assets, &textures, &fallbacks, material_layout)?;
        Ok(GpuScene {
            meshes,
            material_sets: materials.sets.clone(),
            material_double_sided: materials.double_sided.clone(),
            material_masked: materials.masked.clone(),
            skybox,
            _textures: textures,
            _materials: materials,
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

/// The scene's textures with their mips (made on the device), then two fallbacks: white (no base colour map) and a
/// flat normal.
fn upload_textures(device: &Arc<Device>, assets: &SceneAssets) -> VkResult<Vec<Image>> {
    let (white, flat) = (TextureData::solid([255; 4]), TextureData::solid([128, 128, 255, 255]));
    let mut textures = Vec::with_capacity(assets.textures.len() + 2);
    // Asked once per format, not per texture.
    let formats =
        [vk::Format::R8G8B8A8_SRGB, vk::Format::R8G8B8A8_UNORM].map(|f| (f, Image::can_blit_mips(device, f)));
    for texture in assets.textures.iter().chain([&white, &flat]) {
        let (format, blits) = match texture.color_space {
            ColorSpace::Srgb => formats[0],
            ColorSpace::Linear => formats[1],
        };
        let desc = ImageDesc::texture(texture.width, texture.height, format, texture.mips.len() as u32)
            .name(texture.name.clone());
        let image = match texture.mips.as_slice() {
            // Loaders give one level: the rest is blitted on the device, or made on the CPU
            // where the format cannot be blitted.
            [level0] if texture.width > 1 || texture.height > 1 => {
                if blits {
                    Image::with_generated_mips(device, desc, level0)?
                } else {
                    Image::with_mips(device, desc, &texture.clone().with_cpu_mips().mips)?
                }
            }
            mips => Image::with_mips(device, desc, mips)?,
        };
        textures.push(image);
    }
    Ok(textures)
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
