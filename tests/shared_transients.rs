//! The frame slots share one set of transient images. With two frames in flight, each frame's
//! first use of a transient must wait for the previous frame's last uses of that memory; the
//! validation layer checks it here with its queue-submit synchronization checks on (off by
//! default in the layer: they compare command buffers of different submissions), and the
//! slow-GPU hook, so that a frame counts as finished only once waited for.

mod common;

use coal_engine::graph::{Access, BufferDesc, ClearValue, Format, ImageDesc, PassKind, RenderGraph};
use coal_engine::plan::{FramePlan, MAX_FINITE_CHECKS};
use coal_engine::settings::{RenderSettings, Tonemapper};
use coal_vk::renderer::{kinds, Renderer};
use coal_vk::targets::HeadlessTarget;
use coal_vk::vk;

/// A frame that clears a transient and samples it into the output: the next frame's clear of
/// the same (shared) image comes after this frame's read of it.
fn clear_and_sample(settings: &RenderSettings, shade: f32) -> FramePlan {
    let mut graph = RenderGraph::new();
    let mut out = graph.import_image(ImageDesc::output("output", Format::Rgba32Float), Access::HostRead);
    let mut colour = graph.create_image(ImageDesc::hdr("colour"));
    // No draws: the pass only clears its attachment.
    graph.add_pass("clear", PassKind::new(&kinds::FORWARD)).write_clear(
        &mut colour,
        Access::ColorAttachment,
        ClearValue::Color([shade, shade, shade, 1.0]),
    );
    graph
        .add_pass("tonemap", PassKind::new(&kinds::TONEMAP))
        .read(&colour, Access::Sampled)
        .write(&mut out, Access::ColorAttachment);
    graph.add_pass("readback", PassKind::new(&kinds::READBACK)).read(&out, Access::TransferSrc).side_effect();
    // A finite check reads the transient too, in the primary (the layer's checks across
    // submissions see only primaries' commands, not secondaries').
    let size = 4 * MAX_FINITE_CHECKS as u64;
    let mut counts = graph.import_buffer(BufferDesc::new("finite counts", size), Access::HostRead);
    graph
        .add_pass("clear finite counts", PassKind::new(&kinds::CLEAR_BUFFER))
        .write(&mut counts, Access::TransferDst);
    graph
        .add_pass("finite check 0", PassKind::new(&kinds::FINITE_CHECK))
        .read(&colour, Access::Sampled)
        .write(&mut counts, Access::StorageWrite);
    graph
        .add_pass("finite readback", PassKind::new(&kinds::READBACK))
        .read(&counts, Access::HostRead)
        .side_effect();
    let finite_checks = Some((counts.id(), vec![colour.id()]));
    let graph = graph.compile().expect("compiles");
    common::graphs::plan_of(graph, settings, finite_checks)
}

#[test]
fn frames_in_flight_on_one_shared_transient_set_are_synchronized_and_each_renders_its_own() {
    // The only test of this binary: nothing else reads the environment meanwhile.
    common::check_sync_across_submissions();
    let (device, log, shaders) = common::validated_compute_device();
    {
        let cache = coal_vk::pipelines::PipelineCache::new(&device, None).expect("pipeline cache");
        let mut renderer = Renderer::new(&device, shaders, cache).expect("renderer");
        renderer.settings.tonemapper = Tonemapper::None;
        renderer.settings.exposure = 1.0;
        assert!(renderer.share_transients, "shared by default");
        let scene = common::graphs::empty_scene();
        // No readback until the end: the frames are in flight together, as in a window.
        let mut targets = Vec::new();
        for i in 0..4 {
            let target =
                HeadlessTarget::new(&device, 16, 16, vk::Format::R32G32B32A32_SFLOAT).expect("target");
            let plan = clear_and_sample(&renderer.settings, 0.1 * (i + 1) as f32);
            renderer.begin_frame().expect("frame slot");
            renderer.execute(&scene, &plan, &target.frame_target()).expect("execute");
            targets.push(target);
        }
        renderer.finish().expect("finish");
        assert_eq!(renderer.transient_memory().len(), 1, "one set for both slots");
        let counts = renderer.finite_counts().expect("counts");
        assert_eq!(counts, [("clear".to_string(), 0)], "no NaN in the last frame");
        for (i, target) in targets.iter_mut().enumerate() {
            target.rendered();
            let texel = target.read(&device).expect("readback").to_f32()[0];
            let want = 0.1 * (i + 1) as f32;
            assert!((texel[0] - want).abs() < 1e-3, "frame {i}: {texel:?}, want {want}");
        }
    }
    device.wait_idle().expect("idle");
    drop(device);
    common::assert_clean(&log);
}
