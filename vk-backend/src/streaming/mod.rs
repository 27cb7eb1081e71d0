//! Scene uploads inside the frame: a frame whose scene has meshes or textures waiting takes a
//! batch of them (as many as the renderer's byte budget allows), writes their bytes into the
//! staging ring, and its graph's upload pass copies them into their buffers and images and
//! blits the mips, before any pass draws. Nothing waits on the device: the ring's space comes
//! back when the frame that read it has finished, and what does not fit gets a staging buffer
//! of its own, freed the same way.

mod ring;

use crate::context::Device;
use crate::error::VkResult;
use crate::gpu_scene::{GpuMesh, MeshUpload, TextureUpload};
use crate::resources::{record_level_copies, record_mip_blits, Buffer, BufferDesc, Image};
use ash::vk;
use ring::StagingRing;
use std::sync::Arc;

/// Bytes of the staging ring: four 2048x2048 RGBA8 first levels.
pub const RING_BYTES: u64 = 64 << 20;

/// One mesh of a frame's upload pass: its buffers, and where their contents lie.
pub(crate) struct StagedMesh {
    /// Its index in the scene's meshes.
    pub(crate) index: usize,
    pub(crate) gpu: Arc<GpuMesh>,
    buffer: vk::Buffer,
    /// Offsets in `buffer` of the vertices and the indices, and their sizes.
    regions: [(u64, u64); 2],
}

/// What a frame's upload pass copies.
#[derive(Default)]
pub(crate) struct Staged {
    pub(crate) meshes: Vec<StagedMesh>,
    pub(crate) textures: Vec<StagedTexture>,
}

impl Staged {
    /// The scene indices of the meshes and the textures.
    pub(crate) fn indices(&self) -> (Vec<usize>, Vec<usize>) {
        (self.meshes.iter().map(|m| m.index).collect(), self.textures.iter().map(|t| t.index).collect())
    }
}

/// One texture of a frame's upload pass: the image, and where each level it copies lies.
pub(crate) struct StagedTexture {
    /// Its index in the scene's textures.
    pub(crate) index: usize,
    pub(crate) image: Arc<Image>,
    buffer: vk::Buffer,
    /// Offsets in `buffer` of the levels copied (the first only, when the rest are blitted).
    offsets: Vec<u64>,
    blits: bool,
}

/// The staging ring and the frames' own staging buffers; made on the first upload.
#[derive(Default)]
pub(crate) struct UploadStream {
    ring: Option<StagingRing>,
    /// Staging buffers of what the ring could not hold this frame; dropped once the
    /// frame is submitted, so destroyed after it finishes (`Device::retire`).
    overflow: Vec<Buffer>,
}

impl UploadStream {
    /// Writes the bytes of `meshes` and `textures` into the ring (or buffers of their own) for
    /// this frame.
    pub(crate) fn stage(
        &mut self,
        device: &Arc<Device>,
        meshes: Vec<MeshUpload>,
        textures: Vec<TextureUpload>,
    ) -> VkResult<Staged> {
        let mut staged = Staged::default();
        for mesh in meshes {
            let parts: [&[u8]; 2] =
                [bytemuck::cast_slice(&mesh.source.vertices), bytemuck::cast_slice(&mesh.source.indices)];
            let (buffer, offsets) = self.write(device, &parts, &mesh.source.name)?;
            let regions = [0, 1].map(|i| (offsets[i], parts[i].len() as u64));
            staged.meshes.push(StagedMesh { index: mesh.index, gpu: mesh.gpu, buffer, regions });
        }
        for texture in textures {
            // Levels from the CPU where the device cannot blit them: rare, and made here.
            let cpu;
            let levels: &[Vec<u8>] = if texture.blits {
                &texture.source.mips[..1]
            } else if texture.source.mips.len() > 1 {
                &texture.source.mips
            } else {
                cpu = (*texture.source).clone().with_cpu_mips();
                &cpu.mips
            };
            let parts: Vec<&[u8]> = levels.iter().map(Vec::as_slice).collect();
            let (buffer, offsets) = self.write(device, &parts, &texture.image.desc.name)?;
            staged.textures.push(StagedTexture {
                index: texture.index,
                image: texture.image,
                buffer,
                offsets,
                blits: texture.blits,
            });
        }
        Ok(staged)
    }

    /// Copies `parts` into one allocation of the ring, or of a buffer of its own (named after
    /// `name`) when the ring has no room now, each part aligned for copies; the buffer and
    /// where each part went.
    fn write(
        &mut self,
        device: &Arc<Device>,
        parts: &[&[u8]],
        name: &str,
    ) -> VkResult<(vk::Buffer, Vec<u64>)> {
        if self.ring.is_none() {
            self.ring = Some(StagingRing::new(device, RING_BYTES)?);
        }
        let align = device.properties.limits.optimal_buffer_copy_offset_alignment.max(16);
        let (offsets, total) = layout(parts, align);
        let ring = self.ring.as_mut().expect("made above");
        let (buffer, base) = match ring.space.alloc(total, align) {
            Some(base) => (&mut ring.buffer, base),
            None => {
                let desc = BufferDesc::upload(total.max(1), vk::BufferUsageFlags::TRANSFER_SRC)
                    .name(format!("{name} (staging)"));
                self.overflow.push(Buffer::new(device, desc)?);
                (self.overflow.last_mut().expect("pushed"), 0)
            }
        };
        for (part, &offset) in parts.iter().zip(&offsets) {
            buffer.write((base + offset) as usize, part);
        }
        Ok((buffer.raw, offsets.iter().map(|o| base + o).collect()))
    }

    /// After the frame is submitted as `value`: its staging is freed once it finishes.
    pub(crate) fn submitted(&mut self, value: u64) {
        if let Some(ring) = self.ring.as_mut() {
            ring.space.close_frame(value);
        }
        self.overflow.clear();
    }

    /// Frees the staging of every frame up to submission `completed`.
    pub(crate) fn retire(&mut self, completed: u64) {
        if let Some(ring) = self.ring.as_mut() {
            ring.space.retire(completed);
        }
    }
}

/// Where each part goes in one allocation, every one at a multiple of `align`; and the size.
fn layout(parts: &[&[u8]], align: u64) -> (Vec<u64>, u64) {
    let mut offsets = Vec::with_capacity(parts.len());
    let mut end = 0u64;
    for part in parts {
        let at = end.next_multiple_of(align);
        offsets.push(at);
        end = at + part.len() as u64;
    }
    (offsets, end)
}

/// Records the copies (and the mip blits) of a frame's upload pass: every buffer and image is a
/// transfer destination (the graph's barriers) and every image is left one, for the graph's
/// barrier to sampling.
pub(crate) fn record(device: &Device, cmd: vk::CommandBuffer, staged: &Staged) {
    for m in &staged.meshes {
        for ((offset, size), dst) in m.regions.into_iter().zip([&m.gpu.vertices, &m.gpu.indices]) {
            if size > 0 {
                let region = vk::BufferCopy { src_offset: offset, dst_offset: 0, size };
                // SAFETY: the staging holds `size` bytes at `offset`; the buffer holds them all.
                unsafe { device.raw.cmd_copy_buffer(cmd, m.buffer, dst.raw, &[region]) };
            }
        }
    }
    for t in &staged.textures {
        record_level_copies(device, cmd, &t.image, t.buffer, &t.offsets);
        if t.blits {
            record_mip_blits(device, cmd, &t.image);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn levels_are_laid_out_aligned_one_after_the_other() {
        let parts: [&[u8]; 3] = [&[0; 20], &[0; 5], &[0; 1]];
        assert_eq!(super::layout(&parts, 16), (vec![0, 32, 48], 49));
    }
}
