//! The passes that draw the scene's meshes from the camera: forward (opaque), transparent
//! (blended, back to front) and the deferred G-buffer; chunked over the workers.

use super::{PassExec, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::renderer::record::{attachment_formats, Recorder};
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::PassKind;

/// Forward, transparent and G-buffer passes.
pub(super) struct Geometry;

impl PassExec for Geometry {
    fn chunked(&self) -> bool {
        true
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        let pass = &f.plan.graph.passes[index];
        let (colors, _) = attachment_formats(pass, f.images);
        let filters = crate::passes::forward::shadow_variant(f.plan);
        let (shaders, cache) = (&r.shaders, &r.pipeline_cache);
        let pipeline = match (&pass.kind, colors.first().copied()) {
            (PassKind::GBuffer, _) => Some(r.forward.gbuffer_pipeline(shaders, cache, &colors)?),
            (PassKind::Transparent, Some(f)) => {
                Some(r.forward.transparent_pipeline(shaders, cache, f, filters)?)
            }
            (_, Some(f)) => Some(r.forward.pipeline(shaders, cache, f, filters)?),
            (_, None) => None,
        };
        Ok(Prepared { pipeline, sets: vec![Some(f.frame_set)], constants: Vec::new() })
    }

    fn record(
        &self,
        cx: &Recorder,
        cmd: vk::CommandBuffer,
        index: usize,
        prepared: &Prepared,
        chunk: &Chunk,
    ) {
        let (Some(pipeline), Some(Some(frame_set)), Some(gpu)) =
            (prepared.pipeline, prepared.sets.first(), cx.gpu)
        else {
            return;
        };
        let list = &cx.plan.lists[index];
        cx.forward.record_chunk(cmd, pipeline, *frame_set, gpu, cx.frame, list, chunk, cx.extent(index));
    }
}
