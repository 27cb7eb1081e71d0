//! The transient images of one frame slot, placed in shared memory blocks by lifetime: images
//! whose lifetimes in the compiled graph do not overlap alias the same bytes (see
//! `coal_engine::graph::alias`). The layout is kept while frames keep the same images and
//! lifetimes, and rebuilt (the old one retired once its frames are done) when they change.

use super::map_format;
use crate::context::Device;
use crate::error::VkResult;
use crate::resources::{Image, ImageDesc, MemoryBlock, UnboundImage};
use ash::vk;
use coal_engine::graph::alias::{place, AliasPlan, AliasRequest, Lifetime, Placement};
use coal_engine::graph::{CompiledGraph, PriorUse, ResourceId};
use std::collections::HashMap;
use std::sync::Arc;

/// What one transient image is and when it lives: two frames with equal lists share a layout.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Slot {
    resource: ResourceId,
    name: String,
    width: u32,
    height: u32,
    format: vk::Format,
    mips: u32,
    layers: u32,
    lifetime: (usize, usize),
}

/// A view of one mip and layer of a transient image, for a subresource handle.
struct SubresourceView {
    view: vk::ImageView,
    extent: vk::Extent2D,
    device: Arc<Device>,
}

impl Drop for SubresourceView {
    fn drop(&mut self) {
        let view = self.view;
        // SAFETY: retire runs once no submission can use the view.
        self.device.retire(move |device| unsafe { device.raw.destroy_image_view(view, None) });
    }
}

/// Memory the transient images of a slot take, with and without aliasing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TransientMemory {
    /// Images in the layout.
    pub images: usize,
    /// Their memory requirements summed: what they would take each in its own memory.
    pub unaliased_bytes: u64,
    /// The memory they take (the blocks' sizes when aliased).
    pub bytes: u64,
    /// Groups of images that share memory.
    pub groups: usize,
}

/// A set of transient images and the memory they live in: one per frame slot, or one that the
/// slots share (then each frame's first use of an image waits for the previous frame's work:
/// see `Renderer::share_transients`).
///
/// `owner` (e.g. "slot 0", "shared") names the images and blocks for debuggers.
#[derive(Default)]
pub struct TransientImages {
    layout: Vec<Slot>,
    aliased: bool,
    /// Views of single mips and layers, per subresource handle (dropped before the images).
    views: HashMap<ResourceId, SubresourceView>,
    images: HashMap<ResourceId, Image>,
    /// Placements per block (one block per memory-type set), to find earlier occupants.
    plans: Vec<AliasPlan>,
    /// Declared after `images`: dropped (retired) after the images placed in them.
    blocks: Vec<MemoryBlock>,
    memory: TransientMemory,
}

impl TransientImages {
    /// Makes sure every transient image of `graph` at `output` exists, keeping the current
    /// layout if nothing changed. With `alias`, images with disjoint lifetimes share memory;
    /// `keep_alive` images live to the end of the frame (they are read after it).
    pub fn prepare(
        &mut self,
        device: &Arc<Device>,
        graph: &CompiledGraph,
        output: (u32, u32),
        owner: &str,
        alias: bool,
        keep_alive: &[ResourceId],
    ) -> VkResult<()> {
        let layout = layout(graph, output, keep_alive);
        if layout == self.layout && alias == self.aliased && !self.images.is_empty() {
            return self.prepare_views(device, graph);
        }
        self.views.clear();
        // The old images and blocks are destroyed once every submission so far is done
        // (device.retire): a frame still in flight keeps using them until then.
        self.images.clear();
        self.plans.clear();
        self.blocks.clear();
        let mut unbound = Vec::with_capacity(layout.len());
        for s in &layout {
            unbound.push(UnboundImage::new(device, image_desc(s, owner))?);
        }
        let unaliased_bytes = unbound.iter().map(|u| u.requirements.size).sum();
        if alias {
            self.place_in_blocks(device, &layout, unbound, owner)?;
        } else {
            for (s, u) in layout.iter().zip(unbound) {
                let image = u.own_memory(device)?;
                self.images.insert(s.resource, image);
            }
        }
        let bytes = if alias { self.blocks.iter().map(MemoryBlock::size).sum() } else { unaliased_bytes };
        let groups = self.plans.iter().map(|p| p.groups().len()).sum();
        self.memory = TransientMemory { images: layout.len(), unaliased_bytes, bytes, groups };
        self.layout = layout;
        self.aliased = alias;
        self.prepare_views(device, graph)
    }

    /// Makes a view for every subresource handle of `graph` that has none yet (the ids follow
    /// the images, so an unchanged layout keeps its views).
    fn prepare_views(&mut self, device: &Arc<Device>, graph: &CompiledGraph) -> VkResult<()> {
        self.views.retain(|id, _| graph.subresources.iter().any(|(v, _)| v == id));
        for (id, sub) in &graph.subresources {
            let Some(image) = self.images.get(&sub.image) else { continue };
            let stale = self.views.get(id).is_some_and(|v| v.extent != mip_extent(image, sub.mip));
            if self.views.contains_key(id) && !stale {
                continue;
            }
            let range = vk::ImageSubresourceRange {
                aspect_mask: image.desc.aspect(),
                base_mip_level: sub.mip,
                level_count: 1,
                base_array_layer: sub.layer,
                layer_count: 1,
            };
            let info = vk::ImageViewCreateInfo::default()
                .image(image.raw)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(image.desc.format)
                .subresource_range(range);
            // SAFETY: the image is live and bound; the range lies inside it.
            let view = unsafe { device.raw.create_image_view(&info, None) }
                .map_err(crate::error::VkError::call("vkCreateImageView"))?;
            device.set_name(view, &format!("{} mip {} view", image.desc.name, sub.mip));
            let extent = mip_extent(image, sub.mip);
            self.views.insert(*id, SubresourceView { view, extent, device: device.clone() });
        }
        Ok(())
    }

    /// The view and extent of subresource handle `id`.
    pub fn subresource(&self, id: ResourceId) -> Option<(vk::ImageView, vk::Extent2D)> {
        self.views.get(&id).map(|v| (v.view, v.extent))
    }

    /// Places the images in one block per distinct set of memory types they accept.
    fn place_in_blocks(
        &mut self,
        device: &Arc<Device>,
        layout: &[Slot],
        unbound: Vec<UnboundImage>,
        owner: &str,
    ) -> VkResult<()> {
        let mut by_types: Vec<(u32, Vec<(usize, UnboundImage)>)> = Vec::new();
        for (i, u) in unbound.into_iter().enumerate() {
            let bits = u.requirements.memory_type_bits;
            match by_types.iter_mut().find(|(b, _)| *b == bits) {
                Some((_, list)) => list.push((i, u)),
                None => by_types.push((bits, vec![(i, u)])),
            }
        }
        for (bits, list) in by_types {
            let requests: Vec<AliasRequest> = (list.iter())
                .map(|(i, u)| AliasRequest {
                    lifetime: Lifetime {
                        resource: layout[*i].resource,
                        first: layout[*i].lifetime.0,
                        last: layout[*i].lifetime.1,
                    },
                    size: u.requirements.size,
                    align: u.requirements.alignment,
                })
                .collect();
            let plan = place(&requests);
            let alignment = requests.iter().map(|r| r.align).max().unwrap_or(1);
            let name = format!("transients ({owner}, memory types {bits:#x})");
            let block = MemoryBlock::new(device, &name, plan.bytes, alignment, bits)?;
            for ((i, u), placement) in list.into_iter().zip(&plan.placements) {
                self.images.insert(layout[i].resource, u.place(&block, placement.offset)?);
            }
            self.blocks.push(block);
            self.plans.push(plan);
        }
        Ok(())
    }

    /// The image of graph resource `id`, once [`TransientImages::prepare`]d.
    pub fn get(&self, id: ResourceId) -> Option<&Image> {
        self.images.get(&id)
    }

    /// The last uses of the images that occupied `id`'s memory earlier in the frame: its first
    /// use must wait for them (their writes and reads of the same bytes).
    pub fn alias_waits(&self, graph: &CompiledGraph, id: ResourceId) -> Vec<PriorUse> {
        // A subresource handle's memory is its image's.
        let parent_of =
            |r: ResourceId| graph.subresources.iter().find(|(v, _)| *v == r).map_or(r, |(_, s)| s.image);
        let id = parent_of(id);
        let mut waits = Vec::new();
        for plan in &self.plans {
            for p in plan.predecessors(id) {
                let Some(pass) = graph.passes.get(p.request.lifetime.last) else { continue };
                let resource = p.request.lifetime.resource;
                let uses = pass.reads.iter().chain(&pass.writes).filter(|(r, _)| parent_of(*r) == resource);
                waits.extend(uses.map(|&(_, access)| PriorUse { access, pass_type: pass.pass_type }));
            }
        }
        waits.dedup();
        waits
    }

    /// Where each image lives: its block (index), its placement (offset, size, lifetime).
    pub fn placements(&self) -> Vec<(usize, Placement)> {
        (self.plans.iter().enumerate())
            .flat_map(|(block, plan)| plan.placements.iter().map(move |p| (block, *p)))
            .collect()
    }

    /// The memory the current layout takes.
    pub fn memory(&self) -> TransientMemory {
        self.memory
    }
}

/// Every transient image of `graph` with its size, format and lifetime, in graph order.
fn layout(graph: &CompiledGraph, output: (u32, u32), keep_alive: &[ResourceId]) -> Vec<Slot> {
    (graph.transient_lifetimes(keep_alive).into_iter())
        .filter_map(|l| {
            let (_, desc, _) = graph.images.iter().find(|(id, _, _)| *id == l.resource)?;
            let (width, height) = desc.size.resolve(output);
            Some(Slot {
                resource: l.resource,
                name: desc.name.clone(),
                width,
                height,
                format: map_format(desc.format),
                mips: desc.mips.max(1),
                layers: desc.layers.max(1),
                lifetime: (l.first, l.last),
            })
        })
        .collect()
}

/// The Vulkan description of a transient image.
fn image_desc(s: &Slot, owner: &str) -> ImageDesc {
    let desc = if s.format == vk::Format::D32_SFLOAT {
        let mut d = ImageDesc::depth(s.width, s.height, s.format);
        // TRANSFER_SRC: the editor's shadow-map viewer reads shadow maps back.
        d.usage |= vk::ImageUsageFlags::TRANSFER_SRC;
        d
    } else {
        let mut d = ImageDesc::color_target(s.width, s.height, s.format);
        // TRANSFER_SRC: `coal render --check-finite` reads every pass's output back.
        d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::TRANSFER_SRC;
        d
    };
    let mut desc = desc.name(format!("{} ({owner})", s.name));
    desc.mip_levels = s.mips;
    desc.layers = s.layers;
    desc
}

/// The extent of mip `mip` of `image`.
fn mip_extent(image: &Image, mip: u32) -> vk::Extent2D {
    vk::Extent2D { width: (image.desc.width >> mip).max(1), height: (image.desc.height >> mip).max(1) }
}
