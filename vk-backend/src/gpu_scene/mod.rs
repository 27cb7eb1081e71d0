//! A scene's meshes, textures and materials on the device.
//!
//! Materials and the sky are uploaded by [`GpuScene::upload`]. Meshes and textures only get
//! their buffers and images there: a frame's upload pass fills them (`crate::streaming`), so
//! that loading a large model never stalls the thread that renders. Until then a mesh is not
//! drawn and a material samples a placeholder. Each material has a descriptor set per frame
//! slot, rewritten once the slot's last frame has finished.

mod materials;
mod meshes;
mod textures;

pub use materials::{material_set_bindings, SLOT_BINDINGS};

use crate::context::Device;
use crate::error::VkResult;
use crate::resources::{Buffer, Image, ImageDesc};
use ash::vk;
use coal_engine::frame::{MaterialId, MeshId, SceneAssets};
use coal_engine::mesh::MeshData;
use coal_engine::plan::Uploads;
use coal_engine::texture::TextureData;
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

/// What the materials of a pass's display lists call for (see [`GpuScene::material_use`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MaterialUse {
    /// An alpha-masked material: the pass needs the shader variant with the alpha test.
    pub masked: bool,
    /// A material lit by the PBR model.
    pub pbr: bool,
    /// A material lit by the Blinn-Phong model.
    pub blinn_phong: bool,
}

impl MaterialUse {
    /// What a pass assumes without a scene: either light model (the shader that shades any
    /// material), no alpha test.
    pub const UNKNOWN: MaterialUse = MaterialUse { masked: false, pbr: true, blinn_phong: true };
}

/// Everything of a [`SceneAssets`] on the device: meshes, textures (resident or on their way),
/// descriptor sets per material and frame slot.
pub struct GpuScene {
    /// Indexed like `SceneAssets::materials`: the material's back faces are drawn, not culled.
    pub material_double_sided: Vec<bool>,
    /// Indexed like `SceneAssets::materials`: the material is alpha-masked (drawn through a discard).
    pub material_masked: Vec<bool>,
    /// Indexed like `SceneAssets::materials`: the material is lit by the Blinn-Phong model.
    pub material_blinn_phong: Vec<bool>,
    /// The skybox, RGBA16F equirectangular, when the scene has one.
    pub skybox: Option<Arc<Image>>,
    /// The sky's texels the image was made from (its identity across uploads), and the image.
    sky: Option<(Arc<coal_engine::skybox::SkyboxImage>, Arc<Image>)>,
    meshes: meshes::SceneMeshes,
    textures: textures::SceneTextures,
    materials: materials::GpuMaterials,
    placeholders: Arc<materials::Placeholders>,
    /// The frame slot whose material sets are bound (see [`GpuScene::begin_slot`]).
    slot: usize,
}

/// A mesh for a frame's upload pass to fill: its index, buffers and data.
pub(crate) struct MeshUpload {
    pub(crate) index: usize,
    pub(crate) gpu: Arc<GpuMesh>,
    pub(crate) source: Arc<MeshData>,
}

/// A texture for a frame's upload pass to fill: its index, image and texels.
pub(crate) struct TextureUpload {
    pub(crate) index: usize,
    pub(crate) image: Arc<Image>,
    pub(crate) source: Arc<TextureData>,
    /// Level 0 is given and the rest blitted (else every level comes from the CPU).
    pub(crate) blits: bool,
}

impl GpuScene {
    /// `mesh`'s buffers, filled or not (for code that records without drawing; the passes ask
    /// [`GpuScene::drawable`]).
    pub fn mesh(&self, mesh: MeshId) -> Option<&GpuMesh> {
        self.meshes.entries.get(mesh.0 as usize).map(|m| &*m.gpu)
    }

    /// Binds `mesh`'s vertex and index buffers (nothing for an unknown mesh).
    pub fn bind_mesh(&self, device: &ash::Device, cmd: vk::CommandBuffer, mesh: MeshId) {
        if let Some(m) = self.mesh(mesh) {
            // SAFETY: `cmd` is recording; the buffers live as long as `self`.
            unsafe {
                device.cmd_bind_vertex_buffers(cmd, 0, &[m.vertices.raw], &[0]);
                device.cmd_bind_index_buffer(cmd, m.indices.raw, 0, vk::IndexType::UINT32);
            }
        }
    }

    /// Binds `material`'s descriptor set of the current frame slot as set 1 of `layout` (the
    /// set every pass that draws materials puts them at); `false`, binding nothing, for an
    /// unknown material.
    pub fn bind_material(
        &self,
        device: &ash::Device,
        cmd: vk::CommandBuffer,
        layout: vk::PipelineLayout,
        material: MaterialId,
    ) -> bool {
        let Some(set) = self.material_set(material) else { return false };
        // SAFETY: `cmd` is recording with a pipeline of `layout`; the set lives as long as `self`.
        unsafe {
            device.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, layout, 1, &[set], &[])
        };
        true
    }

    /// `material`'s descriptor set of the current frame slot.
    pub fn material_set(&self, material: MaterialId) -> Option<vk::DescriptorSet> {
        self.materials.set(self.slot, material.0 as usize)
    }

    /// What the materials `lists` bind call for, in one pass over their commands.
    pub fn material_use<'a>(
        &self,
        lists: impl IntoIterator<Item = &'a coal_engine::display_list::DisplayList>,
    ) -> MaterialUse {
        let mut used = MaterialUse::default();
        for command in lists.into_iter().flat_map(|l| &l.commands) {
            if let coal_engine::display_list::DrawCommand::BindMaterial(m) = command {
                let m = m.0 as usize;
                used.masked |= self.material_masked.get(m) == Some(&true);
                match self.material_blinn_phong.get(m) {
                    Some(true) => used.blinn_phong = true,
                    Some(false) => used.pbr = true,
                    None => {}
                }
            }
        }
        used
    }

    /// The bound `mesh`, when there is one, it exists, a frame has filled it and it has
    /// triangles: what a `DrawInstanced` command draws.
    pub fn drawable(&self, mesh: Option<MeshId>) -> Option<&GpuMesh> {
        let index = mesh?.0 as usize;
        let m = self.meshes.entries.get(index).filter(|_| self.meshes.is_resident(index))?;
        Some(&*m.gpu).filter(|m| m.index_count > 0)
    }

    /// Meshes and textures no frame has uploaded yet (meshes not drawn, materials showing
    /// placeholders).
    pub fn pending(&self) -> Uploads {
        Uploads { meshes: self.meshes.pending() as u32, textures: self.textures.pending() as u32 }
    }

    /// Uploads `assets`' materials and sky; materials get sets of `material_layout`. Meshes
    /// and textures wait for the upload passes of a renderer's frames.
    pub fn upload(
        device: &Arc<Device>,
        assets: &SceneAssets,
        material_layout: vk::DescriptorSetLayout,
    ) -> VkResult<GpuScene> {
        GpuScene::upload_after(device, assets, material_layout, None)
    }

    /// [`GpuScene::upload`] for a scene replacing `previous`: every mesh and texture `previous`
    /// held (the same `Arc`) keeps its buffers or image and residency, so an edit of the scene
    /// uploads only what is new.
    pub fn upload_after(
        device: &Arc<Device>,
        assets: &SceneAssets,
        material_layout: vk::DescriptorSetLayout,
        previous: Option<&GpuScene>,
    ) -> VkResult<GpuScene> {
        let meshes = meshes::SceneMeshes::new(device, &assets.meshes, previous.map(|p| &p.meshes))?;
        let textures = textures::SceneTextures::new(device, &assets.textures, previous.map(|p| &p.textures))?;
        let skybox = match (&assets.skybox, previous.and_then(|p| p.sky.as_ref())) {
            // The same sky as before (an edit elsewhere): its image as it is.
            (Some(sky), Some((held, image))) if Arc::ptr_eq(sky, held) => Some((sky.clone(), image.clone())),
            (Some(sky), _) => Some((sky.clone(), Arc::new(upload_sky(device, sky)?))),
            (None, _) => None,
        };
        let placeholders = match previous {
            Some(p) => p.placeholders.clone(),
            None => Arc::new(materials::Placeholders::new(device)?),
        };
        let materials =
            materials::GpuMaterials::upload(device, assets, &textures, &placeholders, material_layout)?;
        Ok(GpuScene {
            meshes,
            material_double_sided: materials.double_sided.clone(),
            material_masked: materials.masked.clone(),
            material_blinn_phong: materials.blinn_phong.clone(),
            skybox: skybox.as_ref().map(|(_, image)| image.clone()),
            sky: skybox,
            textures,
            materials,
            placeholders,
            slot: 0,
        })
    }

    /// Starts recording a frame in slot `slot`, whose previous frame has finished: rewrites
    /// the slot's sets that still show placeholders for textures resident now, and binds the
    /// slot's sets from here on.
    pub fn begin_slot(&mut self, device: &Device, slot: usize) {
        self.materials.refresh(device, slot, &self.textures, &self.placeholders);
        self.slot = slot;
    }

    /// What the next upload pass takes with `budget` bytes: the pending meshes, then textures,
    /// that fit together, at least one (see `textures::batch_len`).
    pub(crate) fn upload_batch(&self, budget: Option<u64>) -> Uploads {
        let sizes = self.meshes.pending_sizes().chain(self.textures.pending_sizes());
        let count = textures::batch_len(sizes, budget);
        let meshes = count.min(self.meshes.pending());
        Uploads { meshes: meshes as u32, textures: (count - meshes) as u32 }
    }

    /// Takes the pending meshes and textures of `batch` for the upload pass being recorded:
    /// they count as resident from this frame on (the textures' materials' sets are rewritten).
    pub(crate) fn take_uploads(&mut self, batch: Uploads) -> (Vec<MeshUpload>, Vec<TextureUpload>) {
        let meshes = (self.meshes.take(batch.meshes as usize).into_iter())
            .map(|m| (m, &self.meshes.entries[m]))
            .map(|(index, e)| MeshUpload { index, gpu: e.gpu.clone(), source: e.source.clone() })
            .collect();
        let (taken, shown) = self.textures.take(batch.textures as usize);
        self.materials.textures_resident(&shown);
        let textures = (taken.into_iter().map(|t| (t, &self.textures.entries[t])))
            .map(|(index, e)| TextureUpload {
                index,
                image: e.image.clone(),
                source: e.source.clone(),
                blits: e.blits,
            })
            .collect();
        (meshes, textures)
    }

    /// Puts meshes and textures taken for a frame that failed before it was submitted back at
    /// the front of their queues, not resident: their copies never ran, so nothing may draw or
    /// sample them (the textures' material sets go back to placeholders).
    pub(crate) fn give_back(&mut self, meshes: &[usize], textures: &[usize]) {
        self.meshes.give_back(meshes);
        let shown = self.textures.give_back(textures);
        self.materials.textures_resident(&shown);
    }
}

/// The sky as an RGBA16F image (one queue wait: a new sky is rare, and the editor's uploads
/// after other edits keep the old image).
fn upload_sky(device: &Arc<Device>, sky: &coal_engine::skybox::SkyboxImage) -> VkResult<Image> {
    let bytes: Vec<u8> =
        sky.texels.iter().flatten().flat_map(|&x| f32_to_f16_bits(x).to_le_bytes()).collect();
    let desc = ImageDesc::texture(sky.width, sky.height, vk::Format::R16G16B16A16_SFLOAT, 1).name("skybox");
    Image::with_mips(device, desc, &[bytes])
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
