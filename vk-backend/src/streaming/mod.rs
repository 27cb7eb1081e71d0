//! Texture uploads inside the frame: a frame whose scene has textures waiting takes a batch of
//! them (as many as the renderer's byte budget allows), writes their texels into the staging
//! ring, and its graph's texture upload pass copies them into their images and blits the
//! mips, before any pass draws. Nothing waits on the device: the ring's space comes back when
//! the frame that read it has finished, and a texture that does not fit gets a staging
//! buffer of its own, freed the same way.

mod ring;

use crate::context::Device;
use crate::error::VkResult;
use crate::gpu_scene::TextureUpload;
use crate::resources::{record_level_copies, record_mip_blits, Buffer, BufferDesc, Image};
use ash::vk;
use ring::StagingRing;
use std::sync::Arc;

/// Bytes of the staging ring: four 2048x2048 RGBA8 first levels.
pub const RING_BYTES: u64 = 64 << 20;

/// One texture of a frame's upload pass: the image, and where each level it copies lies.
pub(crate) struct StagedTexture {
    pub(crate) image: Arc<Image>,
    buffer: vk::Buffer,
    /// Offsets in `buffer` of the levels copied (the first only, when the rest are blitted).
    offsets: Vec<u64>,
    blits: bool,
}

/// The staging ring and the frames' own staging buffers; made on the first upload.
#[derive(Default)]
pub(crate) struct TextureStream {
    ring: Option<StagingRing>,
    /// Staging buffers of this frame's textures the ring could not hold; dropped once the
    /// frame is submitted, so destroyed after it finishes (`Device::retire`).
    overflow: Vec<Buffer>,
}

impl TextureStream {
    /// Writes `uploads`' texels into the ring (or buffers of their own) for this frame.
    pub(crate) fn stage(
        &mut self,
        device: &Arc<Device>,
        uploads: Vec<TextureUpload>,
    ) -> VkResult<Vec<StagedTexture>> {
        if uploads.is_empty() {
            return Ok(Vec::new());
        }
        if self.ring.is_none() {
            self.ring = Some(StagingRing::new(device, RING_BYTES)?);
        }
        let align = device.properties.limits.optimal_buffer_copy_offset_alignment.max(16);
        let mut staged = Vec::with_capacity(uploads.len());
        for upload in uploads {
            // Levels from the CPU where the device cannot blit them: rare, and made here.
            let cpu;
            let levels: &[Vec<u8>] = if upload.blits {
                &upload.source.mips[..1]
            } else if upload.source.mips.len() > 1 {
                &upload.source.mips
            } else {
                cpu = (*upload.source).clone().with_cpu_mips();
                &cpu.mips
            };
            let (offsets, total) = layout(levels, align);
            let ring = self.ring.as_mut().expect("made above");
            let (buffer, base) = match ring.space.alloc(total, align) {
                Some(base) => (&mut ring.buffer, base),
                None => {
                    let name = format!("{} (staging)", upload.image.desc.name);
                    let desc = BufferDesc::upload(total, vk::BufferUsageFlags::TRANSFER_SRC).name(name);
                    self.overflow.push(Buffer::new(device, desc)?);
                    (self.overflow.last_mut().expect("pushed"), 0)
                }
            };
            for (level, &offset) in levels.iter().zip(&offsets) {
                buffer.write((base + offset) as usize, level);
            }
            staged.push(StagedTexture {
                image: upload.image,
                buffer: buffer.raw,
                offsets: offsets.iter().map(|o| base + o).collect(),
                blits: upload.blits,
            });
        }
        Ok(staged)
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

/// Where each level goes in one allocation, every one at a multiple of `align`; and the size.
fn layout(levels: &[Vec<u8>], align: u64) -> (Vec<u64>, u64) {
    let mut offsets = Vec::with_capacity(levels.len());
    let mut end = 0u64;
    for level in levels {
        let at = end.next_multiple_of(align);
        offsets.push(at);
        end = at + level.len() as u64;
    }
    (offsets, end)
}

/// Records the copies (and the mip blits) of a frame's upload pass: every image is a transfer
/// destination (the graph's barrier) and is left one, for the graph's barrier to sampling.
pub(crate) fn record(device: &Device, cmd: vk::CommandBuffer, textures: &[StagedTexture]) {
    for t in textures {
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
        let levels = [vec![0u8; 20], vec![0; 5], vec![0; 1]];
        assert_eq!(super::layout(&levels, 16), (vec![0, 32, 48], 49));
    }
}
