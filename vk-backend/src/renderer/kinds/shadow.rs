//! Shadow-map faces: one map per shadow-casting light that sees a caster, a depth-only pass per
//! face that does (the map is cleared to "lit" anyway), chunked over the workers.

use super::{FramePass, Prepared};
use crate::renderer::record::Recorder;
use ash::vk;
use coal_engine::display_list::{Chunk, PipelineKey};
use coal_engine::frustum::Frustum;
use coal_engine::graph::{Access, ClearValue, Format, ImageDesc, PassDef, PassKind};
use coal_engine::plan::{shadow_view, ListSpec, Planner, ShadowFace, ShadowView, MAX_SHADOW_MAPS};

/// Face `face` of light `light`'s shadow map.
pub static SHADOW: PassDef = PassDef::graphics("Shadow")
    .with_params(&["light", "face"])
    .omitted_when("no shadow caster in this map's (or cube face's) view");

/// The shadow maps and their faces.
pub(super) struct ShadowMaps;

impl FramePass for ShadowMaps {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&SHADOW];
        KINDS
    }

    /// Up to [`MAX_SHADOW_MAPS`] maps, into `p.res.shadow_maps` and `p.res.shadow_views`.
    fn declare(&self, p: &mut Planner) {
        if !p.settings.shadows {
            return;
        }
        let (frame, settings) = (p.frame, p.settings);
        let bounds = frame.bounds();
        for (i, light) in frame.lights.iter().enumerate().filter(|(_, l)| l.casts_shadows) {
            if p.res.shadow_views.len() == MAX_SHADOW_MAPS {
                tracing::warn!("more than {MAX_SHADOW_MAPS} shadow-casting lights; light {i} casts none");
                break;
            }
            let Some(view) = shadow_view(i, light, &bounds, &frame.camera, p.aspect, settings) else {
                continue;
            };
            let sees_caster = |face: &ShadowFace| {
                let frustum = Frustum::from_clip(&face.clip_from_world);
                frame.draws.iter().any(|d| d.casts_shadows && frustum.intersects(&d.world_aabb))
            };
            let faces: Vec<usize> = (0..view.faces.len())
                .filter(|&f| settings.force_passes || sees_caster(&view.faces[f]))
                .collect();
            if !faces.is_empty() {
                declare_map(p, view, &faces);
            }
        }
    }

    fn chunked(&self) -> bool {
        true
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, _: &Prepared, chunk: &Chunk) {
        let kind = cx.plan.graph.passes[index].kind;
        let (light, face) = (kind.param(0) as usize, kind.param(1) as usize);
        let Some(gpu) = cx.gpu else { return };
        let view = cx.plan.shadow_views.iter().find(|v| v.light == light);
        if let Some((view, face)) = view.and_then(|v| Some((v, v.faces.get(face)?))) {
            cx.shadow.record_chunk(cmd, gpu, view, face, cx.instances(index), &cx.plan.lists[index], chunk);
        }
    }
}

/// `view`'s map and a pass for each of `faces`.
fn declare_map(p: &mut Planner, view: ShadowView, faces: &[usize]) {
    let k = p.res.shadow_views.len();
    let (w, h) = view.extent;
    let mut map =
        p.graph.create_image(ImageDesc::fixed(format!("shadow map {k}"), w, h, Format::Depth32Float));
    for &face in faces {
        let name = if view.faces.len() == 1 {
            format!("shadow {k}")
        } else {
            format!("shadow {k} {}", ["+x", "-x", "+y", "-y", "+z", "-z"][face])
        };
        let spec = ListSpec::Geometry {
            pipeline: PipelineKey::ShadowDepth,
            clip: view.faces[face].clip_from_world,
            materials: false,
            casters_only: true,
            opaque_only: false,
        };
        p.graph
            .pass(name, PassKind::with(&SHADOW, [view.light as u32, face as u32]), spec)
            // Standard Z: 1 is the far plane, "lit" for faces no caster reaches.
            .write_clear(&mut map, Access::DepthAttachment, ClearValue::Depth(1.0));
    }
    p.res.shadow_maps.push(map);
    p.res.shadow_views.push(view);
}
