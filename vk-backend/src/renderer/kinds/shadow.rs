//! Shadow views: the sun's map of its own, and one shadow atlas every spot and point light's
//! faces are regions of (`coal_engine::plan::atlas`); a depth-only pass per face that sees a
//! caster, confined to its region and chunked over the workers (a face without one is marked
//! undrawn, and read as lit). With `shadow_cache` the images are the renderer's, kept across
//! frames. A shadow-casting light that gets no view is in the graph's culled list, naming the
//! light and why.

use super::{FramePass, Prepared};
use crate::renderer::record::Recorder;
use ash::vk;
use coal_engine::display_list::{Chunk, PipelineKey};
use coal_engine::frame::FrameScene;
use coal_engine::frustum::Frustum;
use coal_engine::graph::{Access, ClearValue, Format, Handle, Image, ImageDesc, PassDef, PassKind};
use coal_engine::plan::atlas::{pack, Region};
use coal_engine::plan::{
    requested_faces, screen_coverage, shadow_view, shadow_view_alone, FramePlan, ListSpec, Planner,
    ShadowFace, ShadowMap, ShadowView, MAX_SHADOW_VIEWS,
};
use coal_engine::scene::LightKind;

/// Face `face` of light `light`'s shadow view.
pub static SHADOW: PassDef = PassDef::graphics("Shadow")
    .with_params(&["light", "face"])
    .omitted_when("no shadow caster in this view's (or cube face's) sight");

/// The shadow views and their faces.
pub(super) struct ShadowMaps;

/// A shadow-casting light that gets a view: its index and the faces that see a caster.
struct Candidate {
    light: usize,
    faces: Vec<usize>,
}

impl FramePass for ShadowMaps {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&SHADOW];
        KINDS
    }

    /// The views into `p.res.shadow_views`, their images into `p.res.sun_map` and
    /// `p.res.shadow_atlas`.
    fn declare(&self, p: &mut Planner) {
        if !p.settings.shadows {
            return;
        }
        let candidates = candidates(p);
        let (frame, settings, camera) = (p.frame, p.settings, &p.frame.camera);
        let (suns, mut local): (Vec<Candidate>, Vec<Candidate>) =
            candidates.into_iter().partition(|c| frame.lights[c.light].kind == LightKind::Directional);
        for sun in suns {
            let size = requested_faces(&frame.lights[sun.light], settings, camera)[0];
            let regions = [Region { x: 0, y: 0, size }];
            let bounds = frame.bounds();
            let light = &frame.lights[sun.light];
            if let Some(view) =
                shadow_view(sun.light, light, &bounds, camera, p.aspect, settings, (&regions, (size, size)))
            {
                let mut map =
                    shadow_image(p, ImageDesc::fixed("sun shadow map", size, size, Format::Depth32Float));
                declare_faces(p, view, &sun.faces, &mut map);
                p.res.sun_map = Some(map);
            }
        }
        // The lights that reach most of the screen get their regions first.
        let coverage = |c: &Candidate| screen_coverage(&frame.lights[c.light], camera);
        local.sort_by(|a, b| coverage(b).total_cmp(&coverage(a)).then(a.light.cmp(&b.light)));
        let requests: Vec<Vec<u32>> =
            local.iter().map(|c| requested_faces(&frame.lights[c.light], settings, camera)).collect();
        let atlas = settings.shadow_atlas_size;
        let placed = pack(atlas, &requests);
        let bounds = frame.bounds();
        for (candidate, regions) in local.into_iter().zip(placed) {
            let light = &frame.lights[candidate.light];
            let view = regions.as_ref().and_then(|regions| {
                shadow_view(
                    candidate.light,
                    light,
                    &bounds,
                    camera,
                    p.aspect,
                    settings,
                    (regions, (atlas, atlas)),
                )
            });
            let Some(view) = view else {
                let reason = format!(
                    "no room for light {} in the shadow atlas (shadow_atlas_size={atlas})",
                    candidate.light
                );
                omit(p, candidate.light, reason);
                continue;
            };
            let mut map = p.res.shadow_atlas.take().unwrap_or_else(|| {
                shadow_image(p, ImageDesc::fixed("shadow atlas", atlas, atlas, Format::Depth32Float))
            });
            declare_faces(p, view, &candidate.faces, &mut map);
            p.res.shadow_atlas = Some(map);
        }
    }

    fn chunked(&self) -> bool {
        true
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, _: &Prepared, chunk: &Chunk) {
        let Some(gpu) = cx.gpu else { return };
        if let Some((view, face)) = shadow_face(cx.plan, index) {
            cx.shadow.record_chunk(cmd, gpu, view, face, cx.instances(index), &cx.plan.lists[index], chunk);
        }
    }
}

/// The view and face pass `index` of `plan` renders, if it is a shadow pass.
pub(in crate::renderer) fn shadow_face(plan: &FramePlan, index: usize) -> Option<(&ShadowView, &ShadowFace)> {
    let kind = plan.graph.passes[index].kind;
    if !kind.is(&SHADOW) {
        return None;
    }
    let (light, face) = (kind.param(0) as usize, kind.param(1) as usize);
    let view = plan.shadow_views.iter().find(|v| v.light == light)?;
    Some((view, view.faces.get(face)?))
}

/// A shadow image: kept by the renderer from frame to frame (imported, last sampled by the
/// previous frame) when `shadow_cache` is on, so a face whose view and casters did not change
/// keeps what an earlier frame rendered; a transient otherwise.
fn shadow_image(p: &mut Planner, desc: ImageDesc) -> Handle<Image> {
    if p.settings.shadow_cache {
        p.graph.import_image(desc, Access::DepthSampled)
    } else {
        p.graph.create_image(desc)
    }
}

/// The graph's line for a shadow-casting light that gets no view.
fn omit(p: &mut Planner, light: usize, reason: String) {
    p.graph.omit(format!("shadow (light {light})"), PassKind::with(&SHADOW, [light as u32, 0]), reason);
}

/// The shadow-casting lights that get a view, in the frame's order, with the faces that see a
/// caster; the others go into the graph's culled list with the reason.
fn candidates(p: &mut Planner) -> Vec<Candidate> {
    let (frame, settings) = (p.frame, p.settings);
    let bounds = frame.bounds();
    let mut sun = None;
    let mut out = Vec::new();
    for (i, light) in frame.lights.iter().enumerate().filter(|(_, l)| l.casts_shadows) {
        // Forced passes keep the views of lights that light nothing in view too.
        let reason = if p.lights.position(i).is_none() && !settings.force_passes {
            Some(format!("light {i} lights nothing in view"))
        } else if light.kind == LightKind::Directional && sun.is_some() {
            Some(format!(
                "light {i}: only one directional light casts a shadow (light {} does)",
                sun.unwrap_or(0)
            ))
        } else if out.len() == MAX_SHADOW_VIEWS {
            Some(format!("light {i}: more than {MAX_SHADOW_VIEWS} shadow-casting lights reach the view"))
        } else {
            None
        };
        if let Some(reason) = reason {
            omit(p, i, reason);
            continue;
        }
        let Some(view) = shadow_view_alone(i, light, &bounds, &frame.camera, p.aspect, settings) else {
            omit(p, i, format!("light {i} has no usable direction, or the scene nothing to shadow"));
            continue;
        };
        let faces: Vec<usize> = (0..view.faces.len())
            .filter(|&f| settings.force_passes || sees_caster(frame, &view, f))
            .collect();
        if faces.is_empty() {
            omit(p, i, format!("no shadow caster in light {i}'s view"));
            continue;
        }
        if light.kind == LightKind::Directional {
            sun = Some(i);
        }
        out.push(Candidate { light: i, faces });
    }
    out
}

/// Whether face `face` of `view` sees a draw that casts shadows.
fn sees_caster(frame: &FrameScene, view: &ShadowView, face: usize) -> bool {
    let frustum = Frustum::from_clip(&view.faces[face].clip_from_world);
    frame.draws.iter().any(|d| d.casts_shadows && frustum.intersects(&d.world_aabb))
}

/// A pass for each of `faces` of `view`, into `map`; the view joins `p.res.shadow_views`, its
/// other faces marked as not drawn.
fn declare_faces(p: &mut Planner, mut view: ShadowView, faces: &[usize], map: &mut Handle<Image>) {
    for (f, face) in view.faces.iter_mut().enumerate() {
        face.drawn = faces.contains(&f);
    }
    let k = p.res.shadow_views.len();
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
            // Standard Z: 1 is the far plane, "lit" for texels no caster reaches. Each face
            // clears and renders its own region only: no pass pays for the whole atlas (on a
            // CPU device a 4096^2 clear cost more than the faces drawn into it), and the
            // texels outside every region are never sampled.
            .render_area(view.faces[face].viewport)
            .write_clear(map, Access::DepthAttachment, ClearValue::Depth(1.0));
    }
    debug_assert!(view.map == ShadowMap::Sun || view.extent.0 == p.settings.shadow_atlas_size);
    p.res.shadow_views.push(view);
}
