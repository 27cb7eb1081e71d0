//! Shadow-map faces: depth-only draws of the casters a light's face sees, chunked over the
//! workers (the pipeline is the shadow pass's one).

use super::{PassExec, Prepared};
use crate::renderer::record::Recorder;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::PassKind;

/// One face of one light's shadow map.
pub(super) struct ShadowMap;

impl PassExec for ShadowMap {
    fn chunked(&self) -> bool {
        true
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, _: &Prepared, chunk: &Chunk) {
        let PassKind::Shadow { light, face } = cx.plan.graph.passes[index].kind else { return };
        let Some(gpu) = cx.gpu else { return };
        let view = cx.plan.shadow_views.iter().find(|v| v.light == light);
        if let Some((view, face)) = view.and_then(|v| Some((v, v.faces.get(face as usize)?))) {
            cx.shadow.record_chunk(cmd, gpu, cx.frame, view, face, &cx.plan.lists[index], chunk);
        }
    }
}
