//! The forward pass: every draw lit by every light (with shadow maps) and a hemisphere ambient,
//! into HDR colour + depth.

use crate::context::Device;
use crate::error::VkResult;
use crate::gpu_scene::{GpuScene, MaterialUse};
use crate::instances::InstanceBinding;
use crate::passes::set_viewport;
use crate::pipelines::{DescriptorSetLayout, GraphicsPipelineDesc, Pipeline, PipelineCache, PipelineLayout};
use crate::shaders::{ShaderLibrary, ShaderModule};
use crate::targets::DEPTH_FORMAT;
use ash::vk;
use coal_engine::display_list::{Chunk, DisplayList, DrawCommand};
use coal_engine::material::LightModel;
use coal_engine::mesh::Vertex;
use coal_engine::plan::LightLoop;
use coal_engine::settings::DebugView;
use std::collections::HashMap;
use std::mem::offset_of;
use std::sync::Arc;

/// Pipelines, layouts and shaders of the forward pass.
pub struct ForwardPass {
    device: Arc<Device>,
    /// Layout of set 0 (see [`super::frame_set`]).
    pub frame_layout: DescriptorSetLayout,
    /// Layout of set 1 (material texture and uniforms).
    pub material_layout: DescriptorSetLayout,
    /// Layout of set 2, the frame's instance data (also the shadow pass's set 0).
    pub instance_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    vertex: ShaderModule,
    /// forward.frag per shader variant (see [`variant_module`]), compiled on first use.
    fragments: HashMap<u32, ShaderModule>,
    /// gbuffer.frag per shader variant.
    gbuffer_fragments: HashMap<u32, ShaderModule>,
    /// Keyed by (G-buffer, blended transparent, shader variant, attachment formats).
    pipelines: HashMap<(bool, bool, u32, Vec<vk::Format>), Pipeline>,
}

/// Every shadow filter: the variant for callers that do not know the frame's.
pub const ALL_SHADOW_FILTERS: u32 = 0x3f;

/// The variant of a frame's lit shaders: the filters its shadow views use (bits 0-7, see
/// `FramePlan::shadow_filters`; none: no shadow lookups), its light loop (bits 18-19, see
/// [`light_loop_bits`]) and the `VARIANT_*` bits.
pub fn lit_variant(plan: &coal_engine::plan::FramePlan) -> u32 {
    let debug = match plan.settings.debug {
        DebugView::None => 0,
        DebugView::Clusters => VARIANT_DEBUG_CLUSTERS,
    };
    plan.shadow_filters() | light_loop_bits(&plan.lights.shading) | debug
}

/// A lit shader variant bit: the heat map of lights per pixel instead of shading
/// (`COAL_DEBUG_CLUSTERS`, `debug=clusters`).
pub const VARIANT_DEBUG_CLUSTERS: u32 = 1 << 20;

/// Where a lit variant keeps its light loop: `COAL_LIGHT_LOOP` in shaders-glsl/shading.glsl.
const LIGHT_LOOP_SHIFT: u32 = 18;

/// The lit variant bits of a light loop: over every light (none: so a variant made without
/// knowing the frame shades any frame), over the pixel's cluster (2), or no loop (3).
pub fn light_loop_bits(shading: &LightLoop) -> u32 {
    let mode = match shading {
        LightLoop::None => 3,
        LightLoop::All => 0,
        LightLoop::Clustered(_) => 2,
    };
    mode << LIGHT_LOOP_SHIFT
}

/// Lit shader variant bits: the light models the pass's surfaces use, when only one
/// (`COAL_LIGHT_MODELS`; neither bit: both, each pixel picks). CPU devices run both sides of a
/// branch, so a pass that shades only PBR materials should not pay for Blinn-Phong per light.
pub const VARIANT_ONLY_PBR: u32 = 1 << 21;
/// See [`VARIANT_ONLY_PBR`].
pub const VARIANT_ONLY_BLINN_PHONG: u32 = 1 << 22;

/// The light-model bits of a pass whose materials use PBR and Blinn-Phong as `used` says
/// (see [`GpuScene::material_use`]), under the frame's `light_model` setting.
pub fn light_model_bits(setting: Option<LightModel>, used: MaterialUse) -> u32 {
    match (setting, (used.pbr, used.blinn_phong)) {
        (Some(LightModel::Pbr), _) | (None, (true, false)) => VARIANT_ONLY_PBR,
        (Some(LightModel::BlinnPhong), _) | (None, (false, true)) => VARIANT_ONLY_BLINN_PHONG,
        // Both, or no material at all (nothing to shade): the shader that shades either.
        (None, _) => 0,
    }
}

/// A lit shader variant bit past the shadow ones: the alpha test of masked materials is compiled
/// in (`COAL_ALPHA_MASK`), only for passes that draw a masked material, so other passes keep
/// shaders without `discard` and with it the early depth test.
pub const VARIANT_ALPHA_MASK: u32 = 1 << 16;

/// A lit shader variant bit: the G-buffer has its emission target (`COAL_GBUFFER_EMISSION`).
pub const VARIANT_GBUFFER_EMISSION: u32 = 1 << 17;

/// The shader variant of `name` for `variant` (see [`lit_variant`]: the lookups of exactly
/// those filters and maps are compiled in; and the `VARIANT_*` bits), from `modules`, where it
/// is compiled on first use.
pub(crate) fn variant_module(
    modules: &mut HashMap<u32, ShaderModule>,
    device: &Arc<Device>,
    shaders: &ShaderLibrary,
    name: &str,
    variant: u32,
) -> VkResult<vk::ShaderModule> {
    if let Some(module) = modules.get(&variant) {
        return Ok(module.raw);
    }
    let filters = (variant & 0xff).to_string();
    let mut defines = vec![("COAL_SHADOW_FILTERS", filters.as_str())];
    if variant & VARIANT_ALPHA_MASK != 0 {
        defines.push(("COAL_ALPHA_MASK", "1"));
    }
    if variant & VARIANT_GBUFFER_EMISSION != 0 {
        defines.push(("COAL_GBUFFER_EMISSION", "1"));
    }
    if variant & VARIANT_DEBUG_CLUSTERS != 0 {
        defines.push(("COAL_DEBUG_CLUSTERS", "1"));
    }
    if variant & VARIANT_ONLY_PBR != 0 {
        defines.push(("COAL_LIGHT_MODELS", "1"));
    } else if variant & VARIANT_ONLY_BLINN_PHONG != 0 {
        defines.push(("COAL_LIGHT_MODELS", "2"));
    }
    // 0 in the variant is the loop over every light, so callers that know nothing of the frame
    // (`ALL_SHADOW_FILTERS`) get the shader that shades any frame.
    defines.push(match (variant >> LIGHT_LOOP_SHIFT) & 3 {
        3 => ("COAL_LIGHT_LOOP", "0"),
        2 => ("COAL_LIGHT_LOOP", "2"),
        _ => ("COAL_LIGHT_LOOP", "1"),
    });
    let module = shaders.module(device, name, &defines)?;
    let raw = module.raw;
    modules.insert(variant, module);
    Ok(raw)
}

impl ForwardPass {
    /// Compiles the shaders and creates the layouts; pipelines are made per target format on
    /// first use.
    pub fn new(device: &Arc<Device>, shaders: &ShaderLibrary) -> VkResult<ForwardPass> {
        let frame_layout = super::frame_set::frame_set_layout(device)?;
        let material_layout = DescriptorSetLayout::new(
            device,
            &crate::gpu_scene::material_set_bindings(),
            "forward material set layout",
        )?;
        let instance_layout = crate::instances::instance_set_layout(device)?;
        // No push constants: every draw's transforms come from the instance set.
        let layout = PipelineLayout::new(
            device,
            &[frame_layout.raw, material_layout.raw, instance_layout.raw],
            &[],
            "forward pipeline layout",
        )?;
        Ok(ForwardPass {
            device: device.clone(),
            frame_layout,
            material_layout,
            instance_layout,
            layout,
            vertex: shaders.module(device, "forward.vert", &[])?,
            fragments: HashMap::new(),
            gbuffer_fragments: HashMap::new(),
            pipelines: HashMap::new(),
        })
    }

    /// Compiles again the shaders `changed` names (see [`crate::renderer::Renderer::reload_shaders`])
    /// and rebuilds the pipelines made from them; returns how many. The old pipelines are
    /// retired: destroyed once the frames in flight that use them have finished.
    pub(crate) fn reload(
        &mut self,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        changed: &dyn Fn(&str) -> bool,
    ) -> VkResult<usize> {
        let vertex = changed("forward.vert");
        if vertex {
            self.vertex = shaders.module(&self.device, "forward.vert", &[])?;
        }
        if changed("gbuffer.frag") {
            self.gbuffer_fragments.clear();
        }
        if changed("forward.frag") {
            self.fragments.clear();
        }
        let stale = crate::pipelines::take_stale(&mut self.pipelines, |(gbuffer, ..)| {
            vertex || changed(if *gbuffer { "gbuffer.frag" } else { "forward.frag" })
        });
        for (gbuffer, transparent, variant, formats) in &stale {
            self.pipeline_for(shaders, cache, *gbuffer, *transparent, *variant, formats)?;
        }
        Ok(stale.len())
    }

    /// The lit forward pipeline for colour `format` with the fragment shader `variant` (its
    /// shadow filters and maps, see [`ALL_SHADOW_FILTERS`], and `VARIANT_*` bits), created
    /// through `cache` the first time.
    pub fn pipeline(
        &mut self,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        format: vk::Format,
        variant: u32,
    ) -> VkResult<vk::Pipeline> {
        self.pipeline_for(shaders, cache, false, false, variant, &[format])
    }

    /// The transparent pipeline: the forward shader blended over colour by alpha, testing but
    /// not writing depth (blended surfaces must not hide what lies behind them).
    pub fn transparent_pipeline(
        &mut self,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        format: vk::Format,
        variant: u32,
    ) -> VkResult<vk::Pipeline> {
        self.pipeline_for(shaders, cache, false, true, variant, &[format])
    }

    /// The G-buffer pipeline (same vertex stage, layout and state; writes surface attributes
    /// instead of shading) for the G-buffer's colour formats; `variant` holds the `VARIANT_*`
    /// bits (a third format is the emission target).
    pub fn gbuffer_pipeline(
        &mut self,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        formats: &[vk::Format],
        variant: u32,
    ) -> VkResult<vk::Pipeline> {
        let emission = if formats.len() > 2 { VARIANT_GBUFFER_EMISSION } else { 0 };
        self.pipeline_for(shaders, cache, true, false, (variant & VARIANT_ALPHA_MASK) | emission, formats)
    }

    fn pipeline_for(
        &mut self,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        gbuffer: bool,
        transparent: bool,
        variant: u32,
        formats: &[vk::Format],
    ) -> VkResult<vk::Pipeline> {
        let key = (gbuffer, transparent, variant, formats.to_vec());
        if let Some(p) = self.pipelines.get(&key) {
            return Ok(p.raw);
        }
        let fragment = if gbuffer {
            variant_module(&mut self.gbuffer_fragments, &self.device, shaders, "gbuffer.frag", variant)?
        } else {
            variant_module(&mut self.fragments, &self.device, shaders, "forward.frag", variant)?
        };
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: std::mem::size_of::<Vertex>() as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attribute = |location, format, offset: usize| vk::VertexInputAttributeDescription {
            location,
            binding: 0,
            format,
            offset: offset as u32,
        };
        let attributes = [
            attribute(0, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, position)),
            attribute(1, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, normal)),
            attribute(2, vk::Format::R32G32_SFLOAT, offset_of!(Vertex, uv)),
            attribute(3, vk::Format::R32G32B32A32_SFLOAT, offset_of!(Vertex, tangent)),
            attribute(4, vk::Format::R32G32_SFLOAT, offset_of!(Vertex, uv1)),
            attribute(5, vk::Format::R16G16B16A16_UNORM, offset_of!(Vertex, color)),
        ];
        let kind = if gbuffer {
            "gbuffer"
        } else if transparent {
            "transparent"
        } else {
            "forward"
        };
        let name = format!("{kind} pipeline {formats:?}, shader variant {variant:#x}");
        let pipeline = Pipeline::graphics(
            &self.device,
            cache,
            &self.layout,
            &GraphicsPipelineDesc {
                vertex: self.vertex.raw,
                fragment: Some(fragment),
                vertex_bindings: &bindings,
                vertex_attributes: &attributes,
                color_formats: formats,
                depth_format: DEPTH_FORMAT,
                // Reversed Z: nearer is larger.
                depth_compare: vk::CompareOp::GREATER_OR_EQUAL,
                depth_write: !transparent,
                depth_bias: false,
                blend: if transparent {
                    crate::pipelines::Blend::Alpha
                } else {
                    crate::pipelines::Blend::Replace
                },
                name: &name,
            },
        )?;
        let raw = pipeline.raw;
        self.pipelines.insert(key, pipeline);
        Ok(raw)
    }

    /// The pipeline layout of every forward pipeline (sets 0-2: frame, material, instances),
    /// for code that records forward draws without a display list (the recording floor of
    /// `coal bench record`).
    pub fn layout(&self) -> vk::PipelineLayout {
        self.layout.raw
    }

    /// Records one chunk of the forward pass's display list into `cmd` (a secondary command
    /// buffer inside the pass's rendering), restoring the state the chunk starts from; the
    /// list's instances are at `instances` (written for this frame).
    #[allow(clippy::too_many_arguments)]
    pub fn record_chunk(
        &self,
        cmd: vk::CommandBuffer,
        pipeline: vk::Pipeline,
        frame_set: vk::DescriptorSet,
        instances: InstanceBinding,
        gpu: &GpuScene,
        list: &DisplayList,
        chunk: &Chunk,
        extent: vk::Extent2D,
    ) {
        let d = &self.device.raw;
        let bind_material = |material: coal_engine::frame::MaterialId| {
            if gpu.bind_material(d, cmd, self.layout.raw, material) {
                let double_sided = gpu.material_double_sided.get(material.0 as usize) == Some(&true);
                let cull = if double_sided { vk::CullModeFlags::NONE } else { vk::CullModeFlags::BACK };
                // SAFETY: cull mode is dynamic state of every forward pipeline.
                unsafe { d.cmd_set_cull_mode(cmd, cull) };
            }
        };
        let bind_mesh = |mesh| gpu.bind_mesh(d, cmd, mesh);
        let set_winding = |mirrored: bool| super::set_winding(d, cmd, mirrored);
        // SAFETY: `cmd` is a secondary command buffer begun with this pass's attachment formats.
        unsafe {
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
            d.cmd_set_cull_mode(cmd, vk::CullModeFlags::BACK);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout.raw,
                0,
                &[frame_set],
                &[],
            );
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout.raw,
                2,
                &[instances.set],
                &[],
            );
        }
        set_viewport(d, cmd, extent);
        set_winding(chunk.initial.mirrored.unwrap_or(false));
        let mut mesh = chunk.initial.mesh;
        if let Some(m) = chunk.initial.material {
            bind_material(m);
        }
        if let Some(m) = mesh {
            bind_mesh(m);
        }
        for command in &list.commands[chunk.commands.clone()] {
            match *command {
                DrawCommand::BindMaterial(m) => bind_material(m),
                DrawCommand::BindMesh(m) => {
                    bind_mesh(m);
                    mesh = Some(m);
                }
                DrawCommand::SetMirrored(m) => set_winding(m),
                DrawCommand::DrawInstanced { first, count } => {
                    let Some(gpu_mesh) = gpu.drawable(mesh) else { continue };
                    // SAFETY: the mesh's buffers and the instance set are bound; the group's
                    // instances lie inside the draws buffer written for this list.
                    unsafe {
                        d.cmd_draw_indexed(cmd, gpu_mesh.index_count, count, 0, 0, instances.first + first)
                    };
                }
                DrawCommand::BindPipeline(_) | DrawCommand::DrawFullscreen => {}
            }
        }
    }
}
