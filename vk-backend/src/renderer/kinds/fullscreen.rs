//! Full-screen passes, one secondary each: the post-processing chain (bloom, blur, grayscale,
//! tonemapping) and the deferred path's lighting and sky, which read the G-buffer.

use super::{PassExec, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::passes::post::PostConstants;
use crate::passes::PostShader;
use crate::renderer::record::{attachment_formats, tonemapper_code, FrameImage, Recorder};
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{Access, PassKind};

/// A post-processing step: up to two sampled inputs and its constants.
pub(super) struct Post;

/// The fragment shader of a post-processing pass kind.
fn post_shader(kind: &PassKind) -> Option<PostShader> {
    match kind {
        PassKind::Tonemap => Some(PostShader::Tonemap),
        PassKind::BloomBright => Some(PostShader::BloomBright),
        PassKind::BloomDown { .. } => Some(PostShader::BloomDown),
        PassKind::BloomUp { .. } => Some(PostShader::BloomUp),
        PassKind::Blur => Some(PostShader::Blur),
        PassKind::Grayscale => Some(PostShader::Grayscale),
        _ => None,
    }
}

impl PassExec for Post {
    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        let pass = &f.plan.graph.passes[index];
        let (Some(shader), (colors, _)) = (post_shader(&pass.kind), attachment_formats(pass, f.images))
        else {
            return Ok(Prepared::default());
        };
        let pipeline = match colors.first() {
            Some(&format) => Some(r.post.pipeline(&r.pipeline_cache, shader, format)?),
            None => None,
        };
        let inputs: Vec<&FrameImage> = pass.reads.iter().filter_map(|(id, _)| f.images.get(id)).collect();
        let a = inputs.first().map_or(r.dummy_color.view, |i| i.view);
        let b = inputs.get(1).map_or(r.dummy_color.view, |i| i.view);
        let set = r.slots[f.slot].image_set(&r.device, r.post.set_layout.raw, &[a, b], r.linear_clamp.raw)?;
        let extent = inputs.first().map_or(vk::Extent2D { width: 1, height: 1 }, |i| i.extent);
        let texel = [1.0 / extent.width as f32, 1.0 / extent.height as f32, 0.0, 0.0];
        let s = &f.plan.settings;
        let params = match shader {
            PostShader::Tonemap => [
                s.exposure,
                tonemapper_code(s.tonemapper),
                if inputs.len() > 1 { s.bloom_intensity } else { 0.0 },
                0.0,
            ],
            PostShader::BloomBright => [s.bloom_threshold, 0.0, 0.0, 0.0],
            // The plan carries the step's own parameters (a blur's direction and width).
            _ => f.plan.lists.get(index).map_or([0.0; 4], |l| l.params),
        };
        let constants = bytemuck::bytes_of(&PostConstants { params, texel }).to_vec();
        Ok(Prepared { pipeline, sets: vec![Some(set)], constants })
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        let (Some(pipeline), Some(Some(set))) = (prepared.pipeline, prepared.sets.first()) else { return };
        let constants: PostConstants = bytemuck::pod_read_unaligned(&prepared.constants);
        cx.post.record(cmd, pipeline, *set, &constants, cx.extent(index));
    }
}

/// The deferred lighting pass and the sky: set 0 is the frame's, set 1 the G-buffer's.
pub(super) struct DeferredFullscreen;

impl PassExec for DeferredFullscreen {
    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        let pass = &f.plan.graph.passes[index];
        let Some(&format) = attachment_formats(pass, f.images).0.first() else {
            return Ok(Prepared::default());
        };
        let filters = crate::passes::forward::shadow_variant(f.plan);
        let (shaders, cache) = (&r.shaders, &r.pipeline_cache);
        let pipeline = match pass.kind {
            PassKind::Skybox => r.deferred.sky_pipeline(shaders, cache, format)?,
            _ => r.deferred.pipeline(shaders, cache, format, filters)?,
        };
        let mut sampled =
            pass.reads.iter().filter(|(_, a)| *a == Access::Sampled).filter_map(|(id, _)| f.images.get(id));
        let layout = r.deferred.gbuffer_layout.raw;
        let set = match pass.kind {
            // The sky reads the depth at the G-buffer set's depth binding, and the skybox, if the
            // scene has one, at its first (filtered, wrapping around the horizon).
            PassKind::Skybox => {
                let depth = sampled.next().map_or(r.dummy_depth.view, |i| i.view);
                let sky = r.scene.as_ref().and_then(|s| s.skybox.as_ref()).map(|i| i.view);
                let bindings = [
                    (sky.unwrap_or(r.dummy_color.view), r.linear_repeat.raw),
                    (r.dummy_color.view, r.nearest_clamp.raw),
                    (depth, r.nearest_clamp.raw),
                ];
                r.slots[f.slot].image_set_samplers(&r.device, layout, &bindings)?
            }
            // Nearest: the lighting pass reads texels exactly, and D32 depth cannot be filtered.
            _ => {
                let views: Vec<vk::ImageView> = sampled.map(|i| i.view).collect();
                r.slots[f.slot].image_set(&r.device, layout, &views, r.nearest_clamp.raw)?
            }
        };
        Ok(Prepared {
            pipeline: Some(pipeline),
            sets: vec![Some(f.frame_set), Some(set)],
            constants: Vec::new(),
        })
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        let (Some(pipeline), [Some(frame), Some(gbuffer)]) = (prepared.pipeline, prepared.sets.as_slice())
        else {
            return;
        };
        cx.deferred.record(cmd, pipeline, [*frame, *gbuffer], &cx.world_from_clip, cx.extent(index));
    }
}
