//! History images on a real device: a pass that adds a constant to last frame's contents of a
//! history image accumulates across frames, and a resize starts the history again from zero.

mod common;

use coal_engine::graph::{Access, ClearValue, Format, ImageDesc, PassKind, RenderGraph};
use coal_engine::plan::FramePlan;
use coal_engine::settings::{RenderSettings, Tonemapper};
use coal_vk::renderer::{kinds, Renderer};
use coal_vk::targets::HeadlessTarget;
use coal_vk::vk;

const SEED: [f32; 3] = [0.1, 0.05, 0.02];

/// Each frame: `accumulation (current) = accumulation (previous) + SEED` (the bloom chain's up
/// step adds its two inputs), shown untonemapped in the output.
fn accumulating_plan(settings: &RenderSettings) -> FramePlan {
    let mut graph = RenderGraph::new();
    let mut out = graph.import_image(ImageDesc::output("output", Format::Rgba32Float), Access::HostRead);
    let mut seed = graph.create_image(ImageDesc::hdr("seed"));
    let mut history = graph.history_image(ImageDesc::hdr("accumulation"), Access::ColorAttachment);
    // No draws: the pass only clears its attachment to the seed.
    graph.add_pass("seed", PassKind::new(&kinds::FORWARD)).write_clear(
        &mut seed,
        Access::ColorAttachment,
        ClearValue::Color([SEED[0], SEED[1], SEED[2], 1.0]),
    );
    graph
        .add_pass("accumulate", PassKind::new(&kinds::BLOOM_UP))
        .read(&history.previous, Access::Sampled)
        .read(&seed, Access::Sampled)
        .write(&mut history.current, Access::ColorAttachment);
    graph
        .add_pass("tonemap", PassKind::new(&kinds::TONEMAP))
        .read(&history.current, Access::Sampled)
        .write(&mut out, Access::ColorAttachment);
    graph.add_pass("readback", PassKind::new(&kinds::READBACK)).read(&out, Access::TransferSrc).side_effect();
    let graph = graph.compile().expect("compiles");
    common::graphs::plan_of(graph, settings, None)
}

/// The output's centre texel after each of `frames` frames at `size`.
fn render(renderer: &mut Renderer, size: u32, frames: usize) -> Vec<[f32; 4]> {
    let device = renderer.device().clone();
    let mut target =
        HeadlessTarget::new(&device, size, size, vk::Format::R32G32B32A32_SFLOAT).expect("target");
    let plan = accumulating_plan(&renderer.settings);
    let scene = common::graphs::empty_scene();
    let mut centres = Vec::new();
    for _ in 0..frames {
        renderer.begin_frame().expect("frame slot");
        renderer.execute(&scene, &plan, &target.frame_target()).expect("execute");
        target.rendered();
        let texels = target.read(&device).expect("readback").to_f32();
        centres.push(texels[(size * size / 2 + size / 2) as usize]);
    }
    centres
}

#[test]
fn a_history_accumulates_across_frames_and_restarts_from_zero_when_resized() {
    let (device, log, shaders) = common::validated_compute_device();
    {
        let cache = coal_vk::pipelines::PipelineCache::new(&device, None).expect("pipeline cache");
        let mut renderer = Renderer::new(&device, shaders, cache).expect("renderer");
        renderer.settings.tonemapper = Tonemapper::None;
        renderer.settings.exposure = 1.0;
        let check = |centres: &[[f32; 4]], from: usize| {
            for (n, texel) in centres.iter().enumerate() {
                let frames = (n + from) as f32;
                for c in 0..3 {
                    let want = SEED[c] * frames;
                    assert!(
                        (texel[c] - want).abs() < 1e-3 * frames,
                        "frame {n}: {texel:?}, want {want} in channel {c}"
                    );
                }
            }
        };
        check(&render(&mut renderer, 16, 4), 1);
        // Another size: new images, zeroed, so the sum starts again.
        check(&render(&mut renderer, 8, 3), 1);
        renderer.finish().expect("finish");
    }
    device.wait_idle().expect("idle");
    drop(device);
    common::assert_clean(&log);
}
