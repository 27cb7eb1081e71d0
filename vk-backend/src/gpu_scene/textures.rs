//! A scene's textures on the device: an image each, created when the scene is uploaded and
//! filled later by the frames' texture upload passes (see `crate::streaming`), in order, as
//! many per frame as the renderer's budget allows. Until then materials sample a placeholder.
//! A texture the previous upload already held (the same `Arc`) keeps its image.

use crate::context::Device;
use crate::error::VkResult;
use crate::resources::{Image, ImageDesc};
use ash::vk;
use coal_engine::texture::{ColorSpace, TextureData};
use std::collections::{HashMap, VecDeque};
use std::sync::Arc;

/// One texture of the scene on the device.
pub(crate) struct SceneTexture {
    /// Its texels on the CPU; held so that the `Arc` names this texture and no other while
    /// the image lives (a freed `Arc`'s address could be reused).
    pub source: Arc<TextureData>,
    /// Its image: every level, once resident.
    pub image: Arc<Image>,
    /// Whether the levels are blitted on the device (else all come from the CPU).
    pub blits: bool,
    /// Whether a submitted frame (or the one being recorded) has filled the image before any
    /// of its passes draws: from then on materials sample it. For a second use of the same
    /// `Arc` (see `alias_of`), the first one's says.
    resident: bool,
    /// The earlier index holding the same `Arc` (a paste shares a texture between materials):
    /// the two share one image, which is uploaded once.
    alias_of: Option<usize>,
}

/// Every texture of a scene, and those still waiting for an upload pass.
pub(crate) struct SceneTextures {
    /// Indexed like `SceneAssets::textures`.
    pub entries: Vec<SceneTexture>,
    /// Textures not yet resident, in upload order (never an alias).
    pending: VecDeque<usize>,
}

impl SceneTextures {
    /// Images for `textures`, reusing `previous`'s image (and residency) of each texture it
    /// held; the others wait for an upload.
    pub(crate) fn new(
        device: &Arc<Device>,
        textures: &[Arc<TextureData>],
        previous: Option<&SceneTextures>,
    ) -> VkResult<SceneTextures> {
        let held: HashMap<*const TextureData, usize> = previous.map_or_else(HashMap::new, |p| {
            (p.entries.iter().enumerate()).map(|(i, e)| (Arc::as_ptr(&e.source), i)).collect()
        });
        // Asked once per format, not per texture.
        let formats = [vk::Format::R8G8B8A8_SRGB, vk::Format::R8G8B8A8_UNORM]
            .map(|f| (f, Image::can_blit_mips(device, f)));
        let mut first: HashMap<*const TextureData, usize> = HashMap::new();
        let mut entries: Vec<SceneTexture> = Vec::with_capacity(textures.len());
        let mut pending = VecDeque::new();
        for (index, texture) in textures.iter().enumerate() {
            let ptr = Arc::as_ptr(texture);
            let (image, blits, resident, alias_of) = if let Some(&i) = first.get(&ptr) {
                (entries[i].image.clone(), entries[i].blits, false, Some(i))
            } else if let (Some(&i), Some(p)) = (held.get(&ptr), previous) {
                let old = &p.entries[i];
                (old.image.clone(), old.blits, p.is_resident(i), None)
            } else {
                let (image, blits) = create_image(device, texture, formats)?;
                (Arc::new(image), blits, false, None)
            };
            first.entry(ptr).or_insert(index);
            if !resident && alias_of.is_none() {
                pending.push_back(index);
            }
            entries.push(SceneTexture { source: texture.clone(), image, blits, resident, alias_of });
        }
        Ok(SceneTextures { entries, pending })
    }

    /// Whether texture `t`'s image is filled (or being filled by the frame being recorded).
    pub(crate) fn is_resident(&self, t: usize) -> bool {
        let Some(e) = self.entries.get(t) else { return false };
        e.alias_of.map_or(e.resident, |first| self.entries[first].resident)
    }

    /// Bytes of the first level of each pending texture, in upload order.
    pub(crate) fn pending_sizes(&self) -> impl Iterator<Item = u64> + '_ {
        self.pending.iter().map(|&t| self.entries[t].source.mips[0].len() as u64)
    }

    /// Takes the next `count` textures from the queue and counts them resident (their upload
    /// pass is being recorded): the ones to upload, and every index that shows one of them.
    pub(crate) fn take(&mut self, count: usize) -> (Vec<usize>, Vec<usize>) {
        let taken: Vec<usize> = self.pending.drain(..count.min(self.pending.len())).collect();
        for &t in &taken {
            self.entries[t].resident = true;
        }
        let shown = self.shown_by(&taken);
        (taken, shown)
    }

    /// Puts `taken` back at the front of the queue, not resident (their frame failed before it
    /// was submitted); every index that shows one of them.
    pub(crate) fn give_back(&mut self, taken: &[usize]) -> Vec<usize> {
        for &t in taken.iter().rev() {
            self.entries[t].resident = false;
            self.pending.push_front(t);
        }
        self.shown_by(taken)
    }

    /// Every index that shows one of the textures `taken` (they and their aliases).
    fn shown_by(&self, taken: &[usize]) -> Vec<usize> {
        (0..self.entries.len()).filter(|&i| taken.contains(&self.entries[i].alias_of.unwrap_or(i))).collect()
    }

    /// Textures still waiting for an upload.
    pub(crate) fn pending(&self) -> usize {
        self.pending.len()
    }
}

/// An unfilled image for `texture` in the format of its colour space (`formats`: the sRGB and
/// the linear one, and whether each can be blitted), and whether its mips will be blitted.
/// Loaders give one level: the rest is blitted, or made on the CPU where the format cannot be
/// blitted (and a texture that came with its levels keeps them).
fn create_image(
    device: &Arc<Device>,
    texture: &TextureData,
    formats: [(vk::Format, bool); 2],
) -> VkResult<(Image, bool)> {
    let (format, blits) = match texture.color_space {
        ColorSpace::Srgb => formats[0],
        ColorSpace::Linear => formats[1],
    };
    let desc = ImageDesc::texture(texture.width, texture.height, format, 1).name(texture.name.clone());
    let blits = blits && texture.mips.len() == 1;
    let image = if blits {
        Image::with_mip_chain(device, desc)?
    } else {
        let levels = if texture.mips.len() == 1 { full_chain(texture) } else { texture.mips.len() };
        Image::new(device, ImageDesc { mip_levels: levels as u32, ..desc })?
    };
    Ok((image, blits))
}

/// Levels of a full chain from `texture`'s size down to 1x1.
fn full_chain(texture: &TextureData) -> usize {
    (32 - texture.width.max(texture.height).max(1).leading_zeros()) as usize
}

/// The length of the longest prefix of `sizes` that fits in `budget` bytes, at least one (a
/// texture larger than the budget goes alone); all of them with no budget.
pub(crate) fn batch_len(sizes: impl Iterator<Item = u64>, budget: Option<u64>) -> usize {
    let Some(budget) = budget else { return sizes.count() };
    let mut total = 0u64;
    let mut count = 0;
    for size in sizes {
        total = total.saturating_add(size);
        if count > 0 && total > budget {
            break;
        }
        count += 1;
    }
    count
}

#[cfg(test)]
mod tests {
    use super::batch_len;

    #[test]
    fn a_batch_fills_the_budget_in_order_and_takes_an_oversized_texture_alone() {
        let sizes = [4u64, 4, 4, 20, 1];
        assert_eq!(batch_len(sizes.into_iter(), Some(8)), 2);
        assert_eq!(batch_len(sizes.into_iter(), Some(11)), 2);
        assert_eq!(batch_len(sizes.into_iter(), Some(12)), 3);
        assert_eq!(batch_len(sizes[3..].iter().copied(), Some(8)), 1, "too big for any budget: alone");
        assert_eq!(batch_len(sizes.into_iter(), None), 5);
        assert_eq!(batch_len(std::iter::empty(), Some(8)), 0);
    }
}
