//! Shadow-map captures for the editor's panel: the sun's map and the shadow atlas copied into
//! host memory right after their last use in a frame (no stall), with the region of every face
//! each holds.

use super::FramePlan;
use crate::context::Device;
use crate::error::VkResult;
use crate::graph::map_access;
use crate::renderer::record::FrameImage;
use crate::sync::{image_barrier_raw, ImageAccess};
use ash::vk;
use coal_engine::graph::{Access, ResourceId};
use std::collections::HashMap;
use std::sync::Arc;

/// A shadow image being copied into host memory by a frame in flight, into the slot's
/// `shadow_captures[index]`.
pub(super) struct PendingCapture {
    pub(super) index: usize,
    pub(super) info: ShadowMapReadback,
}

/// One face of a shadow view in a captured image.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowRegion {
    /// Index of the light in the frame's light list.
    pub light: usize,
    /// The face (0 for directional and spot lights; +X, -X, +Y, -Y, +Z, -Z for point lights).
    pub face: usize,
    /// Faces of the light's view (1, or 6 for a point light).
    pub faces: usize,
    /// x, y, width, height in texels.
    pub rect: [u32; 4],
    /// Rendered with a perspective projection (spot and point lights).
    pub perspective: bool,
    /// Near and far distance of its projection.
    pub near_far: (f32, f32),
}

/// One shadow image of the last frame, read back: depth as the image stores it, and where each
/// face is in it.
#[derive(Clone, Debug)]
pub struct ShadowMapReadback {
    /// "sun shadow map" or "shadow atlas".
    pub name: String,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Stored depth per texel, row-major.
    pub depth: Vec<f32>,
    /// The faces it holds.
    pub regions: Vec<ShadowRegion>,
}

impl ShadowMapReadback {
    /// Sets every texel outside the regions to 1 (far, lit): each face clears and renders only
    /// its region, so what lies between regions is whatever the memory held before.
    pub fn clear_outside_regions(&mut self) {
        let width = self.width as usize;
        if width == 0 {
            return;
        }
        for (y, row) in self.depth.chunks_mut(width).enumerate() {
            let y = y as u32;
            let mut spans: Vec<(usize, usize)> = (self.regions.iter())
                .filter(|r| y >= r.rect[1] && y - r.rect[1] < r.rect[3])
                .map(|r| (r.rect[0] as usize, (r.rect[0] as usize + r.rect[2] as usize).min(width)))
                .collect();
            spans.sort_unstable();
            let mut x = 0;
            for (start, end) in spans {
                let from = x.min(width);
                row[from..start.min(width).max(from)].fill(1.0);
                x = x.max(end);
            }
            row[x.min(width)..].fill(1.0);
        }
    }
}

/// How the last pass of `plan` that touches `id` uses it: the state the frame leaves it in.
fn last_access(plan: &FramePlan, id: ResourceId) -> Option<Access> {
    (plan.graph.passes.iter())
        .flat_map(|p| p.reads.iter().chain(&p.writes))
        .filter(|(r, _)| *r == id)
        .map(|(_, a)| *a)
        .next_back()
}

/// The faces of `plan`'s shadow views that render into image `id`.
fn regions_of(plan: &FramePlan, id: ResourceId) -> Vec<ShadowRegion> {
    (plan.shadow_views.iter())
        .filter(|v| plan.shadow_maps.of(v) == Some(id))
        .flat_map(|v| {
            (v.faces.iter().enumerate()).filter(|(_, f)| f.drawn).map(|(face, f)| ShadowRegion {
                light: v.light,
                face,
                faces: v.faces.len(),
                rect: f.viewport,
                perspective: v.params.z > 0.5,
                near_far: (v.extra.z, v.extra.w),
            })
        })
        .collect()
}

/// Records copies of `plan`'s shadow images (the sun's map, the atlas) into the frame slot's
/// readback `buffers` (the one of image k reused while it is large enough; the host has read
/// the slot's last capture), then one barrier that makes them visible to the host and holds the
/// rest of the frame until the copies are done.
pub(super) fn record_shadow_copies(
    device: &Arc<Device>,
    cmd: vk::CommandBuffer,
    plan: &FramePlan,
    images: &HashMap<ResourceId, FrameImage>,
    buffers: &mut Vec<crate::resources::Buffer>,
) -> VkResult<Vec<PendingCapture>> {
    let mut copies = Vec::new();
    let maps = [(plan.shadow_maps.sun, "sun shadow map"), (plan.shadow_maps.atlas, "shadow atlas")];
    for (id, name) in maps {
        let Some((id, image)) = id.and_then(|id| Some((id, images.get(&id)?))) else { continue };
        let last = last_access(plan, id).map_or(ImageAccess::DepthAttachment, map_access);
        let (w, h) = (image.extent.width, image.extent.height);
        let bytes = u64::from(w) * u64::from(h) * 4;
        let index = copies.len();
        if buffers.get(index).is_none_or(|b| b.desc.size < bytes) {
            let desc = crate::resources::BufferDesc::readback(bytes).name(format!("{name} capture"));
            let buffer = crate::resources::Buffer::new(device, desc)?;
            // A smaller one it replaces was last used by this slot's previous frame, finished.
            match buffers.get_mut(index) {
                Some(old) => *old = buffer,
                None => buffers.push(buffer),
            }
        }
        let buffer = &buffers[index];
        let range = vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::DEPTH,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        };
        image_barrier_raw(device, cmd, image.image, range, last, ImageAccess::TransferSrc);
        let region = crate::readback::whole_image_region(vk::ImageAspectFlags::DEPTH, w, h);
        // SAFETY: the image is a transfer source now and the buffer holds every texel.
        unsafe {
            device.raw.cmd_copy_image_to_buffer(
                cmd,
                image.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer.raw,
                &[region],
            )
        };
        let regions = regions_of(plan, id);
        let info =
            ShadowMapReadback { name: name.to_owned(), width: w, height: h, depth: Vec::new(), regions };
        copies.push(PendingCapture { index, info });
    }
    if !copies.is_empty() {
        // The host reads the copies once the frame is done; and the rest of the frame, which
        // may reuse the maps' memory for other images, waits for the copies to finish reading.
        let barrier = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST | vk::PipelineStageFlags2::ALL_COMMANDS)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)];
        // SAFETY: outside any rendering scope; the dependency info lives for the call.
        unsafe {
            device.raw.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&barrier))
        };
    }
    Ok(copies)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn region(rect: [u32; 4]) -> ShadowRegion {
        ShadowRegion { light: 0, face: 0, faces: 1, rect, perspective: false, near_far: (0.0, 1.0) }
    }

    #[test]
    fn texels_outside_every_region_read_as_far() {
        // 6x4: 2x2 at (1, 0), 2x3 at (3, 1), and 1x1 inside that one (overlapping spans count once).
        let mut map = ShadowMapReadback {
            name: "shadow atlas".to_owned(),
            width: 6,
            height: 4,
            depth: vec![0.5; 24],
            regions: vec![region([1, 0, 2, 2]), region([3, 1, 2, 3]), region([3, 1, 1, 1])],
        };
        map.clear_outside_regions();
        let rows: Vec<String> = (map.depth.chunks(6))
            .map(|r| r.iter().map(|&d| if d == 0.5 { 'r' } else { '.' }).collect())
            .collect();
        assert_eq!(rows, [".rr...", ".rrrr.", "...rr.", "...rr."]);
    }
}
