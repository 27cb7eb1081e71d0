//! Set 0 of the lit passes (forward, transparent, deferred lighting, sky): the frame's uniform
//! block, the sun's shadow map and the shadow atlas (each through three samplers), the DFG
//! table, the shaded lights, the light-culling pass's lists and the shadow views. Its layout is
//! shaders-glsl/frame.glsl's.

use crate::context::Device;
use crate::error::VkResult;
use crate::pipelines::DescriptorSetLayout;
use ash::vk;
use coal_engine::frame::FrameLight;
use coal_engine::plan::{shaded_range, ShadowMap, ShadowView, CUBE_FACES};
use coal_engine::scene::LightKind;

/// Shadow images (the sun's map, the atlas), each bound through every sampler of
/// [`FrameSetContents::samplers`], from binding 1.
const SHADOW_BINDINGS: u32 = 6;
/// Binding of the DFG table: after the uniforms (0) and the shadow images.
const DFG_BINDING: u32 = 1 + SHADOW_BINDINGS;
/// Binding of the shaded lights; the culling pass's grid and index list and the shadow views
/// follow.
const LIGHTS_BINDING: u32 = DFG_BINDING + 1;
/// Texel buffers after the DFG table: the lights, the culling pass's grid and index list.
const TEXEL_BINDINGS: u32 = 3;
/// The shadow views' uniform block, after them.
const SHADOW_VIEWS_BINDING: u32 = LIGHTS_BINDING + TEXEL_BINDINGS;

/// One light as the shaders see it: `Light` in shaders-glsl/frame.glsl.
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuLight {
    /// World position, range.
    pub position_range: [f32; 4],
    /// Unit travel direction, kind (0 directional, 1 point, 2 spot).
    pub direction_kind: [f32; 4],
    /// Colour times intensity.
    pub radiance: [f32; 4],
    /// cos(inner), cos(outer), shadow map (negative: none).
    pub cone: [f32; 4],
}

impl GpuLight {
    /// Packs a frame light; `shadow` is its shadow map's index, if it has one.
    pub fn new(light: &FrameLight, shadow: Option<usize>) -> GpuLight {
        let kind = match light.kind {
            LightKind::Directional => 0.0,
            LightKind::Point => 1.0,
            LightKind::Spot => 2.0,
        };
        GpuLight {
            position_range: light.position.extend(shaded_range(light)).into(),
            direction_kind: light.direction.normalize_or(glam::Vec3::NEG_Y).extend(kind).into(),
            radiance: light.radiance.extend(0.0).into(),
            cone: [light.cos_inner, light.cos_outer, shadow.map_or(-1.0, |s| s as f32), 0.0],
        }
    }
}

/// Per-frame uniforms (binding 0): `FrameUniforms` in shaders-glsl/frame.glsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniforms {
    /// World to clip.
    pub view_proj: [[f32; 4]; 4],
    /// Camera position (w unused).
    pub camera_pos: [f32; 4],
    /// The unit view direction (w unused): depth is measured along it.
    pub camera_forward: [f32; 4],
    /// Ambient from above.
    pub sky_ambient: [f32; 4],
    /// Ambient from below.
    pub ground_ambient: [f32; 4],
    /// The clear colour (where nothing was drawn).
    pub background: [f32; 4],
    /// x: lights in use, y: 1 with energy compensation, z: light model override (0 none, 1 PBR,
    /// 2 Blinn-Phong), w: 1 when the sky pass has a skybox image.
    pub light_count: [u32; 4],
    /// The froxel grid's tiles across, down and depth slices; w: directional lights (first).
    pub clusters: [u32; 4],
    /// The grid's depth slicing (`ClusterGrid::depth_params`).
    pub cluster_depth: [f32; 4],
    /// The output's width and height in pixels.
    pub viewport: [f32; 4],
    /// x: shadow views in the views buffer, y: 1 when the first light has the sun's shadow
    /// map (through shadow view 0), z: point and spot lights with a shadow view (the first ones
    /// after the directional).
    pub shadows: [u32; 4],
    /// The first [`HEAD_LIGHTS`] lights again: the loops over every light read them from here,
    /// uniform data CPU devices load far faster than the light buffer.
    pub head: [GpuLight; HEAD_LIGHTS],
}

/// Lights the frame uniforms repeat (`HEAD_LIGHTS` in shaders-glsl/frame.glsl).
pub const HEAD_LIGHTS: usize = 64;

/// Bytes of the shadow views' uniform block: `MAX_SHADOW_VIEWS` views (shaders-glsl/shadow.glsl).
pub const SHADOW_VIEWS_BYTES: u64 =
    (coal_engine::plan::MAX_SHADOW_VIEWS * std::mem::size_of::<GpuShadowView>()) as u64;

/// One shadow view as the shaders see it: `ShadowView` in shaders-glsl/shadow.glsl.
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuShadowView {
    /// Clip-from-world of each face (one for directional and spot lights).
    pub faces: [[[f32; 4]; 4]; CUBE_FACES],
    /// Each face's region of its image in uv: min x, min y, max x, max y (all 0 for a face no
    /// pass draws).
    pub rects: [[f32; 4]; CUBE_FACES],
    /// Texel size, normal offset, perspective flag, filter.
    pub params: [f32; 4],
    /// Faces, PCSS emitter size, near, far.
    pub extra: [f32; 4],
    /// x: the image, 0 the sun's map and 1 the atlas.
    pub map: [u32; 4],
}

impl GpuShadowView {
    /// Packs `view`.
    pub fn new(view: &ShadowView) -> GpuShadowView {
        let mut out = GpuShadowView::default();
        let (w, h) = (view.extent.0.max(1) as f32, view.extent.1.max(1) as f32);
        for (f, face) in view.faces.iter().enumerate().take(CUBE_FACES) {
            out.faces[f] = face.clip_from_world.to_cols_array_2d();
            let [x, y, fw, fh] = face.viewport.map(|v| v as f32);
            // An undrawn face's region holds nothing: an empty rectangle tells the shaders so.
            out.rects[f] = if face.drawn { [x / w, y / h, (x + fw) / w, (y + fh) / h] } else { [0.0; 4] };
        }
        out.params = view.params.to_array();
        out.extra = view.extra.to_array();
        out.map = [(view.map == ShadowMap::Atlas) as u32, 0, 0, 0];
        out
    }
}

/// The layout of set 0.
pub fn frame_set_layout(device: &std::sync::Arc<Device>) -> VkResult<DescriptorSetLayout> {
    let binding = |binding: u32, ty: vk::DescriptorType, stages: vk::ShaderStageFlags| {
        vk::DescriptorSetLayoutBinding::default()
            .binding(binding)
            .descriptor_type(ty)
            .descriptor_count(1)
            .stage_flags(stages)
    };
    let fragment = vk::ShaderStageFlags::FRAGMENT;
    let mut bindings =
        vec![binding(0, vk::DescriptorType::UNIFORM_BUFFER, vk::ShaderStageFlags::VERTEX | fragment)];
    // The sun's map through the linear comparing, raw-depth and nearest comparing samplers
    // (1..=3), the atlas the same way (4..=6); then the DFG lookup table (ambient specular,
    // energy compensation).
    for b in 1..=DFG_BINDING {
        bindings.push(binding(b, vk::DescriptorType::COMBINED_IMAGE_SAMPLER, fragment));
    }
    for b in LIGHTS_BINDING..LIGHTS_BINDING + TEXEL_BINDINGS {
        bindings.push(binding(b, vk::DescriptorType::UNIFORM_TEXEL_BUFFER, fragment));
    }
    bindings.push(binding(SHADOW_VIEWS_BINDING, vk::DescriptorType::UNIFORM_BUFFER, fragment));
    DescriptorSetLayout::new(device, &bindings, "frame set layout")
}

/// What set 0 holds for one frame.
pub struct FrameSetContents {
    /// The uniform block ([`FrameUniforms`]).
    pub uniforms: vk::Buffer,
    /// The shaded lights ([`GpuLight`] each) as `vec4` texels.
    pub lights: vk::BufferView,
    /// The culling pass's grid (`uvec4` texels) and index list (`uint` texels); without
    /// culling any views of those formats (unread).
    pub clusters: [vk::BufferView; 2],
    /// The shadow views: a uniform buffer of [`SHADOW_VIEWS_BYTES`].
    pub shadow_views: vk::Buffer,
    /// The sun's shadow map and the atlas; `fallback` stands in for one the frame lacks.
    pub shadow_maps: [Option<vk::ImageView>; 2],
    /// A depth view for the bindings without a map.
    pub fallback: vk::ImageView,
    /// The linear comparing sampler (one tap is a hardware 2x2 PCF), the raw-depth one (PCSS's
    /// blocker search) and the nearest comparing one (`shadow_filter=off`).
    pub samplers: [vk::Sampler; 3],
    /// The DFG table's view and sampler.
    pub dfg: (vk::ImageView, vk::Sampler),
}

/// Writes `contents` into `set`, which no submitted frame uses.
pub fn write_frame_set(device: &Device, set: vk::DescriptorSet, contents: &FrameSetContents) {
    let whole = |buffer| [vk::DescriptorBufferInfo { buffer, offset: 0, range: vk::WHOLE_SIZE }];
    let uniforms = whole(contents.uniforms);
    let texels = [[contents.lights], [contents.clusters[0]], [contents.clusters[1]]];
    let views = whole(contents.shadow_views);
    let images: Vec<[vk::DescriptorImageInfo; 1]> = (0..SHADOW_BINDINGS as usize)
        .map(|k| {
            [vk::DescriptorImageInfo {
                sampler: contents.samplers[k % 3],
                image_view: contents.shadow_maps[k / 3].unwrap_or(contents.fallback),
                image_layout: vk::ImageLayout::DEPTH_READ_ONLY_OPTIMAL,
            }]
        })
        .collect();
    let dfg = [vk::DescriptorImageInfo {
        sampler: contents.dfg.1,
        image_view: contents.dfg.0,
        image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
    }];
    let write = |binding: u32, ty: vk::DescriptorType| {
        vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(ty)
    };
    let mut writes = vec![write(0, vk::DescriptorType::UNIFORM_BUFFER).buffer_info(&uniforms)];
    for (k, info) in images.iter().enumerate() {
        writes.push(write(1 + k as u32, vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(info));
    }
    writes.push(write(DFG_BINDING, vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(&dfg));
    for (k, view) in texels.iter().enumerate() {
        writes.push(
            write(LIGHTS_BINDING + k as u32, vk::DescriptorType::UNIFORM_TEXEL_BUFFER)
                .texel_buffer_view(view),
        );
    }
    writes.push(write(SHADOW_VIEWS_BINDING, vk::DescriptorType::UNIFORM_BUFFER).buffer_info(&views));
    // SAFETY: no submitted frame uses the set (caller's contract); the buffers, views and
    // samplers are alive for the frame.
    unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
}
