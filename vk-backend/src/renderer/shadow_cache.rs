//! The shadow cache. With `shadow_cache` on, the sun's map and the shadow atlas are images the
//! renderer keeps from frame to frame (the graph imports them), and a shadow face is recorded
//! only when its region does not already hold what it would draw. What it would draw is a key
//! over the face's projection, region and bias and over every command and instance matrix of
//! its display list; anything else that could change the result without changing the list (a
//! new scene, meshes or textures made resident, reloaded shadow shaders) forgets every region.
//! Godot's shadow atlas and Unreal's cached shadow maps skip static lights the same way.

use super::kinds::shadow_face;
use super::record::FrameImage;
use super::Renderer;
use crate::error::VkResult;
use crate::graph::map_access;
use crate::resources::{Image, ImageDesc};
use crate::sync::ImageAccess;
use ash::vk;
use coal_engine::frame::FrameScene;
use coal_engine::graph::ResourceId;
use coal_engine::plan::{FramePlan, ShadowFace, ShadowMap, ShadowView};
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};

/// A region of a kept shadow image and the key of what it holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Held {
    map: ShadowMap,
    rect: [u32; 4],
    key: u64,
}

impl Held {
    /// Whether the two regions share a texel (of the same image).
    fn overlaps(&self, other: &Held) -> bool {
        let [ax, ay, aw, ah] = self.rect.map(u64::from);
        let [bx, by, bw, bh] = other.rect.map(u64::from);
        self.map == other.map && ax < bx + bw && bx < ax + aw && ay < by + bh && by < ay + ah
    }
}

/// The kept images (the sun's map, the atlas), how the last frame that used each left it, and
/// what their regions hold.
pub(super) struct ShadowCache {
    images: [Option<Image>; 2],
    access: [ImageAccess; 2],
    held: Vec<Held>,
}

impl Default for ShadowCache {
    fn default() -> Self {
        ShadowCache { images: [None, None], access: [ImageAccess::Undefined; 2], held: Vec::new() }
    }
}

/// The index of `map`'s image in [`ShadowCache::images`].
fn slot(map: ShadowMap) -> usize {
    match map {
        ShadowMap::Sun => 0,
        ShadowMap::Atlas => 1,
    }
}

/// What the cache decided for one frame.
#[derive(Default)]
pub(super) struct CachedFaces {
    /// Per pass of the plan: a shadow face whose region already holds it (not recorded).
    pub(super) skipped: Vec<bool>,
    /// The faces recorded into kept images, which their regions hold once the frame is submitted.
    rendered: Vec<Held>,
}

impl CachedFaces {
    /// How many of the frame's shadow faces were not recorded.
    pub(super) fn skipped_count(&self) -> usize {
        self.skipped.iter().filter(|s| **s).count()
    }
}

impl ShadowCache {
    /// Forgets what every region holds: the next frame renders all of its faces.
    pub(super) fn forget(&mut self) {
        self.held.clear();
    }

    /// Which of `plan`'s shadow faces need no recording: those of kept images whose region holds
    /// their key (none with `force_passes`, which measures every pass).
    pub(super) fn faces(&self, plan: &FramePlan, frame: &FrameScene) -> CachedFaces {
        let mut out = CachedFaces { skipped: vec![false; plan.graph.passes.len()], rendered: Vec::new() };
        let kept = [ShadowMap::Sun, ShadowMap::Atlas].map(|map| kept_in(plan, map));
        for index in 0..plan.graph.passes.len() {
            // Faces into transient maps are neither kept nor keyed.
            let Some((view, face)) = shadow_face(plan, index).filter(|(v, _)| kept[slot(v.map)]) else {
                continue;
            };
            let held = face_key(plan, index, frame, (view, face));
            if !plan.settings.force_passes && self.held.contains(&held) {
                out.skipped[index] = true;
            } else {
                out.rendered.push(held);
            }
        }
        out
    }

    /// After `plan`'s frame is submitted: its rendered faces are what their regions hold (over
    /// whatever they overlap), and each kept image was left as the frame's last use left it
    /// (`captured`: the shadow-map viewer's copy, after every other use).
    pub(super) fn submitted(&mut self, plan: &FramePlan, faces: CachedFaces, captured: bool) {
        for face in faces.rendered {
            self.held.retain(|h| !h.overlaps(&face));
            self.held.push(face);
        }
        for (map, id) in maps(plan) {
            if let Some(access) = plan.graph.final_access(id) {
                self.access[slot(map)] = if captured { ImageAccess::TransferSrc } else { map_access(access) };
            }
        }
    }
}

/// The plan's shadow images with their maps.
fn maps(plan: &FramePlan) -> impl Iterator<Item = (ShadowMap, ResourceId)> {
    let maps = plan.shadow_maps;
    [(ShadowMap::Sun, maps.sun), (ShadowMap::Atlas, maps.atlas)]
        .into_iter()
        .filter_map(|(m, id)| Some((m, id?)))
}

/// Whether `plan` renders `map` into a kept image (the graph imports it).
fn kept_in(plan: &FramePlan, map: ShadowMap) -> bool {
    maps(plan)
        .any(|(m, id)| m == map && plan.graph.images.iter().any(|(i, _, imported)| *i == id && *imported))
}

/// The region of shadow pass `index` (rendering `face` of `view`) and the key of what it draws.
fn face_key(
    plan: &FramePlan,
    index: usize,
    frame: &FrameScene,
    (view, shadow_face): (&ShadowView, &ShadowFace),
) -> Held {
    let list = &plan.lists[index];
    let mut h = DefaultHasher::new();
    (view.extent, shadow_face.viewport, view.cull_front_faces).hash(&mut h);
    let floats = shadow_face.clip_from_world.to_cols_array();
    floats.iter().chain(&[view.constant_bias, view.slope_bias]).for_each(|x| x.to_bits().hash(&mut h));
    list.commands.hash(&mut h);
    for &draw in &list.instances {
        let world = frame.draws.get(draw as usize).map(|d| d.world.to_cols_array());
        world.map(|m| m.map(f32::to_bits)).hash(&mut h);
    }
    Held { map: view.map, rect: shadow_face.viewport, key: h.finish() }
}

impl Renderer {
    /// The kept images of `plan`'s imported shadow maps, each with its last use (made, or made
    /// again at a new size, on first use: their regions then hold nothing). A kept image the
    /// plan does not render into (shadows off, no light of that kind, the cache off) is let go,
    /// so turning shadows off gives its memory back.
    pub(super) fn shadow_images(
        &mut self,
        plan: &FramePlan,
    ) -> VkResult<Vec<(ResourceId, FrameImage, ImageAccess)>> {
        let mut out = Vec::new();
        let cache = &mut self.shadow_cache;
        for map in [ShadowMap::Sun, ShadowMap::Atlas] {
            if !kept_in(plan, map) && cache.images[slot(map)].take().is_some() {
                cache.held.retain(|h| h.map != map);
            }
        }
        for (map, id) in maps(plan) {
            let Some((_, desc, true)) = plan.graph.images.iter().find(|(i, _, _)| *i == id) else { continue };
            let (width, height) = desc.size.resolve((1, 1));
            let k = slot(map);
            let fits =
                cache.images[k].as_ref().is_some_and(|i| (i.desc.width, i.desc.height) == (width, height));
            if !fits {
                let mut image_desc = ImageDesc::depth(width, height, vk::Format::D32_SFLOAT);
                // TRANSFER_SRC: the editor's shadow-map viewer reads the maps back.
                image_desc.usage |= vk::ImageUsageFlags::TRANSFER_SRC;
                let name = format!("{} (kept)", desc.name);
                cache.images[k] = Some(Image::new(&self.device, image_desc.name(name))?);
                cache.access[k] = ImageAccess::Undefined;
                cache.held.retain(|h| h.map != map);
            }
            let Some(image) = cache.images[k].as_ref() else { continue };
            let frame_image = FrameImage {
                image: image.raw,
                view: image.view,
                extent: image.extent(),
                format: vk::Format::D32_SFLOAT,
                imported: true,
                subresource: None,
            };
            out.push((id, frame_image, cache.access[k]));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::renderer::kinds::{
        plan_frame,
        tests::{draw, scene, sun, HEADLESS},
    };
    use coal_engine::settings::RenderSettings;
    use glam::{Mat4, Vec3};

    #[test]
    fn regions_overlap_only_in_the_same_image() {
        let held = |map, rect| Held { map, rect, key: 0 };
        let a = held(ShadowMap::Atlas, [0, 0, 512, 512]);
        assert!(a.overlaps(&held(ShadowMap::Atlas, [511, 511, 1, 1])));
        assert!(!a.overlaps(&held(ShadowMap::Atlas, [512, 0, 512, 512])), "touching edges share no texel");
        assert!(!a.overlaps(&held(ShadowMap::Atlas, [0, 512, 512, 512])));
        assert!(!a.overlaps(&held(ShadowMap::Sun, [0, 0, 512, 512])));
        assert!(a.overlaps(&held(ShadowMap::Atlas, [128, 128, 64, 64])), "inside");
    }

    #[test]
    fn a_face_is_kept_until_what_it_draws_changes_and_each_map_remembers_its_last_use() {
        let mut frame =
            scene(vec![sun(true)], vec![draw(Vec3::ZERO, true), draw(Vec3::new(2.0, 0.0, 0.0), true)]);
        let plan = |frame: &FrameScene, settings: &[&str]| {
            plan_frame(frame, &RenderSettings::from_assignments(settings).unwrap(), HEADLESS).unwrap()
        };
        let mut cache = ShadowCache::default();
        let first = plan(&frame, &[]);
        let faces = cache.faces(&first, &frame);
        assert_eq!((faces.skipped_count(), faces.rendered.len()), (0, 1), "the sun's one face renders");
        cache.submitted(&first, faces, false);
        assert_eq!(cache.access[0], ImageAccess::DepthSampledFragment, "the lit pass sampled it last");
        assert_eq!(cache.faces(&plan(&frame, &[]), &frame).skipped_count(), 1, "kept");
        let forced = plan(&frame, &["force_passes=on"]);
        assert_eq!(cache.faces(&forced, &frame).skipped_count(), 0, "forced passes render");
        assert_eq!(cache.faces(&plan(&frame, &["shadow_cache=off"]), &frame).rendered.len(), 0, "transient");
        // A caster that moves within the map's bounds changes only an instance matrix.
        frame.draws[1].world = Mat4::from_translation(Vec3::new(2.0, 0.1, 0.0));
        let moved = plan(&frame, &[]);
        let faces = cache.faces(&moved, &frame);
        assert_eq!(faces.skipped_count(), 0, "the moved caster's face renders again");
        cache.submitted(&moved, faces, true);
        assert_eq!(cache.access[0], ImageAccess::TransferSrc, "the viewer's copy came last");
        assert_eq!(cache.faces(&plan(&frame, &[]), &frame).skipped_count(), 1);
        cache.forget();
        assert_eq!(cache.faces(&plan(&frame, &[]), &frame).skipped_count(), 0, "forgotten");
    }
}
