//! The shadow cache (`shadow_cache`, on by default): the shadow maps are kept across frames and
//! a face is rendered again only when its view or what it draws changed. Checked against the
//! same frames with the cache off: every frame's image is byte-identical, while a still scene's
//! faces are skipped, a moved caster re-renders the faces that see it (old or new place) and a
//! moved light its own. Two frames are in flight throughout, under the validation layer with
//! its synchronization checks across submissions: a kept map is written by one frame while
//! the frame before may still be sampling it.

mod common;

use coal::scenes::{demo_scene, LoadedScene};
use coal_engine::glam::Vec3;
use coal_engine::scene::{Name, Transform};
use coal_vk::renderer::Renderer;
use coal_vk::targets::HeadlessTarget;
use coal_vk::vk;

const SIZE: (u32, u32) = (192, 108);

/// Moves the entity named `name` by `by` (its local transform; the scene's update carries it
/// to its children and the world).
fn nudge(scene: &mut LoadedScene, name: &str, by: Vec3) {
    let world = &mut scene.scene.world;
    let mut found = false;
    for (_, (n, t)) in world.query_mut::<(&Name, &mut Transform)>() {
        if n.0 == name {
            t.translation += by;
            found = true;
        }
    }
    assert!(found, "the demo has no {name}");
    scene.update(0.0);
}

/// What one frame showed and how many shadow faces it skipped, of how many.
struct Shown {
    pixels: Vec<u8>,
    cached: usize,
    faces: usize,
}

/// The demo's frames: still, still, the pillar (and the box on it) moved, still, the warm lamp
/// moved, a smaller atlas, still, shadows off, on again; rendered with `shadow_cache` as given,
/// all in flight before any is read back.
fn frames(device: &std::sync::Arc<coal_vk::Device>, cache: bool) -> Vec<Shown> {
    let shaders = coal_vk::ShaderLibrary::builtin().with_cache_dir(None);
    let mut scene = demo_scene().expect("demo scene");
    let pipelines = coal_vk::pipelines::PipelineCache::new(device, None).expect("pipeline cache");
    let mut renderer = Renderer::new(device, shaders, pipelines).expect("renderer");
    renderer.settings = coal::scenes::effective_settings(&scene.settings, &Default::default());
    renderer.settings.shadow_cache = cache;
    renderer.upload(&scene.scene.assets).expect("upload");
    let mut rendered = Vec::new();
    for step in 0..9 {
        match step {
            2 => nudge(&mut scene, "Pillar", Vec3::new(0.4, 0.0, -0.3)),
            4 => nudge(&mut scene, "Warm lamp", Vec3::new(0.0, 0.3, 0.2)),
            5 => renderer.settings.shadow_atlas_size = 2048,
            7 => renderer.settings.shadows = false,
            8 => renderer.settings.shadows = true,
            _ => {}
        }
        let target = HeadlessTarget::new(device, SIZE.0, SIZE.1, vk::Format::R8G8B8A8_SRGB).expect("target");
        renderer.begin_frame().expect("frame slot");
        renderer.render(&scene.frame(SIZE.0 as f32 / SIZE.1 as f32), &target.frame_target()).expect("render");
        let stats = renderer.stats();
        let faces = stats.passes.iter().filter(|p| p.starts_with("shadow ")).count();
        rendered.push((target, stats.shadow_faces_cached, faces));
    }
    renderer.finish().expect("finish");
    (rendered.into_iter())
        .map(|(mut target, cached, faces)| {
            target.rendered();
            let pixels = target.read(device).expect("readback").to_rgba8();
            Shown { pixels, cached, faces }
        })
        .collect()
}

#[test]
fn kept_shadow_faces_give_the_images_of_faces_rendered_every_frame() {
    // The only test of this binary: nothing else reads the environment meanwhile.
    common::check_sync_across_submissions();
    let (device, log, _) = common::validated_compute_device();
    let kept = frames(&device, true);
    let every = frames(&device, false);
    for (i, (k, e)) in kept.iter().zip(&every).enumerate() {
        assert!(k.pixels == e.pixels, "frame {i} differs with the shadow cache on");
        assert_eq!(e.cached, 0, "frame {i}: nothing is kept with the cache off");
        assert_eq!(k.faces, e.faces, "frame {i}: the same shadow passes");
    }
    let faces = kept[0].faces;
    assert!(faces >= 4, "the demo's sun, spot and point lights have shadow faces: {faces}");
    let cached: Vec<usize> = kept.iter().map(|k| k.cached).collect();
    assert_eq!(cached[0], 0, "the first frame renders every face");
    assert_eq!(cached[1], faces, "a still frame renders none");
    assert!(cached[2] < faces, "the moved pillar's faces render again: {cached:?} of {faces}");
    assert_eq!(cached[3], faces, "still again: {cached:?}");
    assert!(cached[4] > 0 && cached[4] < faces, "only the moved lamp's faces render: {cached:?} of {faces}");
    // A new atlas holds nothing: only the sun's map, an image of its own, is kept.
    assert_eq!(cached[5], 1, "{cached:?}");
    assert_eq!(cached[6], faces, "{cached:?}");
    // Shadows off let the kept maps go: back on, every face renders into new ones.
    assert_eq!((kept[7].faces, kept[8].faces, cached[8]), (0, faces, 0), "{cached:?}");
    // The images themselves moved (the test would prove nothing on a scene it did not change).
    assert!(kept[1].pixels == kept[0].pixels, "still frames are identical");
    assert!(kept[2].pixels != kept[1].pixels && kept[4].pixels != kept[3].pixels);
    device.wait_idle().expect("idle");
    drop(device);
    common::assert_clean(&log);
}
