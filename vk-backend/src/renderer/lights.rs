//! A frame slot's light data: the shaded lights, their bounding spheres and the shadow views
//! (host-written each frame), and the light-culling pass's grid and index list (device-local,
//! written by the pass), made and grown as frames need them.

use crate::context::Device;
use crate::error::{VkError, VkResult};
use crate::passes::frame_set::{GpuLight, GpuShadowView, HEAD_LIGHTS, SHADOW_VIEWS_BYTES};
use crate::passes::light_cull::CullConstants;
use crate::resources::{Buffer, BufferDesc, TexelBuffer};
use ash::vk;
use coal_engine::frame::FrameScene;
use coal_engine::plan::{light_sphere, FramePlan, LightLoop, MAX_LIGHTS, MAX_SHADOW_VIEWS};
use std::sync::Arc;

/// How a frame's lights lie in the light buffer: the directional ones first (the one with the
/// sun's shadow map first of all), then the point and spot lights, those with a shadow view
/// before the others.
#[derive(Clone, Copy)]
pub(super) struct LightLayout {
    /// Directional lights.
    pub directional: usize,
    /// Whether the first directional light has the sun's shadow map, as shadow view 0.
    pub sun_shadow: bool,
    /// Point and spot lights with a shadow view.
    pub local_shadowed: usize,
    /// The first lights as packed, for the frame uniforms.
    pub head: [GpuLight; HEAD_LIGHTS],
}

/// The light buffers of one frame slot.
pub(super) struct SlotLights {
    /// [`GpuLight`]s, [`MAX_LIGHTS`] of them, as `vec4` texels (four per light).
    pub lights: TexelBuffer,
    /// The point and spot lights' spheres in cluster space (`vec4` texels, one each).
    spheres: TexelBuffer,
    /// [`GpuShadowView`]s, [`MAX_SHADOW_VIEWS`] of them.
    pub shadow_views: Buffer,
    /// The culling pass's grid (a counter, then offset and count per cluster, `uvec4` texels)
    /// and index list (`uint` texels).
    clusters: Option<[TexelBuffer; 2]>,
    /// One-texel stand-ins for the grid and the index list before the first culled frame (a
    /// frame without culling never reads them, but the frame set binds something of their
    /// formats).
    unculled: [TexelBuffer; 2],
    index: usize,
}

/// The grid's texels (`uvec4`) and the index list's (`uint`).
const GRID_FORMAT: (vk::Format, u64) = (vk::Format::R32G32B32A32_UINT, 16);
const INDEX_FORMAT: (vk::Format, u64) = (vk::Format::R32_UINT, 4);

impl SlotLights {
    pub fn new(device: &Arc<Device>, index: usize) -> VkResult<SlotLights> {
        let lights =
            BufferDesc::upload((MAX_LIGHTS * std::mem::size_of::<GpuLight>()) as u64, Default::default())
                .name(format!("lights (slot {index})"));
        let spheres = BufferDesc::upload((MAX_LIGHTS * 16) as u64, Default::default())
            .name(format!("light spheres (slot {index})"));
        let limit = u64::from(device.properties.limits.max_uniform_buffer_range);
        if limit < SHADOW_VIEWS_BYTES {
            return Err(VkError::NoDevice(format!(
                "the device's uniform buffers hold {limit} bytes; the shadow views need {SHADOW_VIEWS_BYTES}"
            )));
        }
        let views = BufferDesc::upload(SHADOW_VIEWS_BYTES, vk::BufferUsageFlags::UNIFORM_BUFFER)
            .name(format!("shadow views (slot {index})"));
        let unculled = |(format, bytes): (vk::Format, u64), what: &str| {
            let desc = BufferDesc::gpu(bytes, Default::default()).name(format!("no {what} (slot {index})"));
            TexelBuffer::new(device, desc, format, bytes)
        };
        Ok(SlotLights {
            lights: TexelBuffer::new(device, lights, vk::Format::R32G32B32A32_SFLOAT, 16)?,
            spheres: TexelBuffer::new(device, spheres, vk::Format::R32G32B32A32_SFLOAT, 16)?,
            shadow_views: Buffer::new(device, views)?,
            clusters: None,
            unculled: [unculled(GRID_FORMAT, "light grid")?, unculled(INDEX_FORMAT, "light indices")?],
            index,
        })
    }

    /// Writes the lights `plan` shades (its previous frame in this slot has retired), and their
    /// spheres when it culls them; returns how the lights are laid out, and the culling pass's
    /// constants when there is one.
    pub fn write(
        &mut self,
        device: &Arc<Device>,
        frame: &FrameScene,
        plan: &FramePlan,
    ) -> VkResult<(LightLayout, Option<CullConstants>)> {
        let selection = &plan.lights;
        let view_of = |i: usize| plan.shadow_views.iter().position(|v| v.light == i);
        // In each group the lights with a shadow view come first: the shaders loop over those
        // with a shadow lookup and over the rest without one (a branch per light would cost
        // every light the lookup on CPU devices, which run both sides of a branch).
        let shadowed_first = |lights: &[usize]| {
            let (mut with, without): (Vec<usize>, Vec<usize>) =
                lights.iter().partition(|&&i| view_of(i).is_some());
            let shadowed = with.len();
            with.extend(without);
            (with, shadowed)
        };
        let (directional, sun) = shadowed_first(&selection.order[..selection.directional]);
        let (local, local_shadowed) = shadowed_first(selection.local());
        let packed: Vec<GpuLight> =
            directional.iter().chain(&local).map(|&i| GpuLight::new(&frame.lights[i], view_of(i))).collect();
        self.lights.buffer.write(0, bytemuck::cast_slice(&packed));
        let mut head = [GpuLight::default(); HEAD_LIGHTS];
        for (slot, light) in head.iter_mut().zip(&packed) {
            *slot = *light;
        }
        // The shaders read the sun's view as the first (the shadow kind declares it first).
        let sun_shadow = sun > 0 && directional.first().and_then(|&i| view_of(i)) == Some(0);
        let layout = LightLayout { directional: directional.len(), sun_shadow, local_shadowed, head };
        let views: Vec<GpuShadowView> =
            plan.shadow_views.iter().take(MAX_SHADOW_VIEWS).map(GpuShadowView::new).collect();
        self.shadow_views.write(0, bytemuck::cast_slice(&views));
        let LightLoop::Clustered(grid) = &selection.shading else { return Ok((layout, None)) };
        let spheres: Vec<[f32; 4]> = (local.iter())
            .map(|&i| light_sphere(&frame.lights[i]).map_or([0.0; 4], |(c, r)| grid.sphere(c, r).to_array()))
            .collect();
        self.spheres.buffer.write(0, bytemuck::cast_slice(&spheres));
        // Room for every cluster each light can be listed in: the list never overflows, and
        // holds no more than the frame's lights can fill. (Past the device's limit on texels a
        // cluster allocated past the end keeps the lights that fit.)
        let reach: u64 = spheres.iter().map(|&s| grid.reach(s.into())).sum();
        let texels = u64::from(device.properties.limits.max_texel_buffer_elements);
        let capacity = reach.clamp(1, texels) as usize;
        self.reserve(device, grid.count(), capacity)?;
        let first = directional.len() as u32;
        let mut constants = CullConstants::new(grid, local.len() as u32, first, capacity as u32);
        constants.limits[2] = local_shadowed as u32;
        Ok((layout, Some(constants)))
    }

    /// Makes the grid hold `clusters` cells and the index list `capacity` entries at least.
    fn reserve(&mut self, device: &Arc<Device>, clusters: usize, capacity: usize) -> VkResult<()> {
        let grid_bytes = GRID_FORMAT.1 * (1 + clusters as u64);
        let index_bytes = INDEX_FORMAT.1 * capacity.max(1) as u64;
        let fits = |b: &[TexelBuffer; 2]| {
            b[0].buffer.desc.size >= grid_bytes && b[1].buffer.desc.size >= index_bytes
        };
        if self.clusters.as_ref().is_some_and(fits) {
            return Ok(());
        }
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let slot = self.index;
        // Room to grow: a moving camera changes the lists' size every frame, and a buffer made
        // per frame would churn the allocator.
        let most = INDEX_FORMAT.1 * u64::from(device.properties.limits.max_texel_buffer_elements);
        let index_bytes = index_bytes.next_power_of_two().min(most);
        let grid = BufferDesc::gpu(grid_bytes, usage).name(format!("light grid (slot {slot})"));
        let indices = BufferDesc::gpu(index_bytes, usage).name(format!("light indices (slot {slot})"));
        // Dropped buffers are retired: destroyed once the frames that use them have finished.
        self.clusters = Some([
            TexelBuffer::new(device, grid, GRID_FORMAT.0, GRID_FORMAT.1)?,
            TexelBuffer::new(device, indices, INDEX_FORMAT.0, INDEX_FORMAT.1)?,
        ]);
        Ok(())
    }

    /// The spheres' view, and the grid and index list, as the culling pass binds them, once
    /// made.
    pub fn cull_bindings(&self) -> Option<(vk::BufferView, [vk::Buffer; 2])> {
        self.clusters
            .as_ref()
            .map(|[grid, indices]| (self.spheres.view, [grid.buffer.raw, indices.buffer.raw]))
    }

    /// The grid and index list the lit passes read, or their stand-ins before the first culled
    /// frame.
    fn cluster_texels(&self) -> &[TexelBuffer; 2] {
        self.clusters.as_ref().unwrap_or(&self.unculled)
    }

    /// The grid's and the index list's buffers (the graph's barriers name them).
    pub fn cluster_buffers(&self) -> [vk::Buffer; 2] {
        self.cluster_texels().each_ref().map(|t| t.buffer.raw)
    }

    /// The grid's and the index list's views (the frame set binds them).
    pub fn cluster_views(&self) -> [vk::BufferView; 2] {
        self.cluster_texels().each_ref().map(|t| t.view)
    }
}
