//! Transient images placed by lifetime on a real device: images alive in a common pass never
//! share memory, an image that reuses memory waits for the last use of the one before it, and
//! the demo's transients take less memory aliased than not. The shadow maps are transients with
//! `shadow_cache` off (on, the renderer keeps them across frames instead).

mod common;

use coal::scenes::demo_scene;
use coal_engine::plan::{FramePlan, OutputDesc, OutputKind};
use coal_vk::graph::TransientImages;
use coal_vk::plan_frame;

const SIZE: (u32, u32) = (1920, 1080);

fn demo_plan() -> FramePlan {
    let loaded = demo_scene().expect("demo scene");
    let frame = loaded.frame(SIZE.0 as f32 / SIZE.1 as f32);
    let output = OutputDesc {
        width: SIZE.0,
        height: SIZE.1,
        format: coal_engine::graph::Format::Rgba8Srgb,
        kind: OutputKind::Readback,
        uploads: Default::default(),
    };
    let mut settings = coal::scenes::effective_settings(&loaded.settings, &Default::default());
    settings.shadow_cache = false;
    plan_frame(&frame, &settings, output).expect("plan")
}

#[test]
fn images_alive_together_never_share_memory_and_reusers_wait_for_the_previous_occupant() {
    let (device, log, _) = common::validated_compute_device();
    let plan = demo_plan();
    let mut transients = TransientImages::default();
    transients.prepare(&device, &plan.graph, SIZE, "slot 0", true, &[]).expect("transients");
    let placements = transients.placements();
    // Subresource handles (the bloom chain's mips) live in their image's memory.
    let is_view = |id| plan.graph.subresources.iter().any(|(v, _)| *v == id);
    let parent_of = |id| plan.graph.subresources.iter().find(|(v, _)| *v == id).map_or(id, |(_, s)| s.image);
    assert_eq!(placements.len(), plan.graph.images.iter().filter(|i| !i.2 && !is_view(i.0)).count());
    let mut reusers = 0;
    for (i, (block_a, a)) in placements.iter().enumerate() {
        for (block_b, b) in &placements[i + 1..] {
            if block_a == block_b && a.shares_memory(b) {
                assert!(!a.request.lifetime.overlaps(&b.request.lifetime), "{a:?} and {b:?} alive together");
            }
        }
        let earlier: Vec<_> = (placements.iter())
            .filter(|(block, p)| {
                block == block_a && p.shares_memory(a) && p.request.lifetime.last < a.request.lifetime.first
            })
            .collect();
        if earlier.is_empty() {
            continue;
        }
        reusers += 1;
        let waits = transients.alias_waits(&plan.graph, a.request.lifetime.resource);
        for (_, before) in earlier {
            let last = &plan.graph.passes[before.request.lifetime.last];
            let access = (last.reads.iter().chain(&last.writes))
                .find(|(r, _)| parent_of(*r) == before.request.lifetime.resource)
                .map(|(_, access)| *access)
                .unwrap();
            assert!(
                waits.iter().any(|w| w.access == access && w.pass_type == last.pass_type),
                "{:?} must wait for {access} in {}",
                a.request.lifetime.resource,
                last.name
            );
        }
    }
    assert!(reusers > 0, "the demo's bloom chain reuses the memory of a shadow map");
    let memory = transients.memory();
    assert!(memory.bytes < memory.unaliased_bytes, "{memory:?}");
    assert!(memory.groups > 0);
    drop(transients);
    device.wait_idle().expect("idle");
    drop(device);
    common::assert_clean(&log);
}

#[test]
fn without_aliasing_every_image_has_memory_of_its_own() {
    let (device, log, _) = common::validated_compute_device();
    let plan = demo_plan();
    let mut transients = TransientImages::default();
    transients.prepare(&device, &plan.graph, SIZE, "slot 0", false, &[]).expect("transients");
    let memory = transients.memory();
    assert_eq!((memory.bytes, memory.groups), (memory.unaliased_bytes, 0));
    assert!(transients.placements().is_empty());
    // A capture keeps the shadow maps alive to the end of the frame: nothing reuses them.
    let maps: Vec<_> = plan.shadow_maps.sun.into_iter().chain(plan.shadow_maps.atlas).collect();
    assert_eq!(maps.len(), 2, "the demo has a sun's map and an atlas");
    transients.prepare(&device, &plan.graph, SIZE, "slot 0", true, &maps).expect("transients");
    for map in &maps {
        assert!(transients.alias_waits(&plan.graph, *map).is_empty());
        let later = transients.placements().into_iter().filter(|(_, p)| p.request.lifetime.resource != *map);
        let mine =
            transients.placements().into_iter().find(|(_, p)| p.request.lifetime.resource == *map).unwrap();
        for (block, p) in later {
            assert!(block != mine.0 || !p.shares_memory(&mine.1), "{p:?} reuses a captured shadow map");
        }
    }
    drop(transients);
    device.wait_idle().expect("idle");
    drop(device);
    common::assert_clean(&log);
}

/// The demo's shadow maps as the editor's viewer captures them, from the second of two frames
/// at 256x144 (with `shadows` off: none), transient (`kept` false) or kept across frames.
fn captured_maps(alias: bool, shadows: bool, kept: bool) -> Vec<Vec<f32>> {
    use coal_vk::renderer::Renderer;
    use coal_vk::targets::HeadlessTarget;
    let (device, log, shaders) = common::validated_compute_device();
    let loaded = demo_scene().expect("demo scene");
    let mut maps = {
        let cache = coal_vk::pipelines::PipelineCache::new(&device, None).expect("pipeline cache");
        let mut renderer = Renderer::new(&device, shaders, cache).expect("renderer");
        renderer.alias_transients = alias;
        renderer.settings = coal::scenes::effective_settings(&loaded.settings, &Default::default());
        renderer.settings.shadows = shadows;
        renderer.settings.shadow_cache = kept;
        renderer.upload(&loaded.scene.assets).expect("upload");
        let target =
            HeadlessTarget::new(&device, 256, 144, coal_vk::vk::Format::R8G8B8A8_SRGB).expect("target");
        let frame = loaded.frame(256.0 / 144.0);
        for i in 0..2 {
            if i == 1 {
                renderer.capture_shadow_maps();
            }
            renderer.begin_frame().expect("frame slot");
            renderer.render(&frame, &target.frame_target()).expect("render");
        }
        renderer.finish().expect("finish");
        renderer.take_shadow_maps().expect("a capture")
    };
    device.wait_idle().expect("idle");
    drop(device);
    common::assert_clean(&log);
    maps.sort_by(|a, b| a.name.cmp(&b.name));
    maps.into_iter().map(|m| m.depth).collect()
}

#[test]
fn captured_shadow_maps_are_read_before_their_memory_is_reused() {
    // The capture runs right after the maps' last use; the bloom chain takes a map's memory
    // after that. With aliasing the copies must still equal those of a frame without it.
    let aliased = captured_maps(true, true, false);
    let alone = captured_maps(false, true, false);
    assert_eq!(aliased.len(), 2, "the sun's map and the atlas");
    for (k, (a, b)) in aliased.iter().zip(&alone).enumerate() {
        assert!(a.iter().any(|d| *d < 1.0), "map {k} has no caster in it");
        assert!(a == b, "map {k} differs with aliasing on");
    }
    // Kept maps, whose second frame renders no face, hold what the transient ones do.
    assert!(captured_maps(true, true, true) == alone, "kept maps differ from transient ones");
}

#[test]
fn a_capture_of_a_frame_without_shadow_maps_is_empty_not_missing() {
    // The editor's viewer shows the latest capture: with shadows off it must be told there
    // are no maps, or it keeps showing the last ones.
    assert!(captured_maps(true, false, false).is_empty());
    assert!(captured_maps(true, false, true).is_empty());
}
