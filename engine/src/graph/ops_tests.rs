//! The load and store operations the compiled graph derives for each attachment, one rule a test.

use super::kind::test_kinds as kinds;
use super::*;

const FAR: ClearValue = ClearValue::Depth(0.0);
const BLACK: ClearValue = ClearValue::Color([0.0, 0.0, 0.0, 1.0]);

fn attachment(frame: &CompiledGraph, pass: &str, resource: ResourceId) -> Attachment {
    let pass = frame.passes.iter().find(|p| p.name == pass).unwrap_or_else(|| panic!("no pass {pass}"));
    (pass.attachments.iter().find(|a| a.resource == resource).cloned())
        .unwrap_or_else(|| panic!("{} has no attachment {resource:?}", pass.name))
}

/// Forward (clears colour and depth), optionally a sky that samples the depth, then a
/// transparent pass that tests that depth, tonemapped into the swapchain and presented.
fn forward_frame(sky: bool) -> (CompiledGraph, ResourceId, ResourceId, ResourceId) {
    let mut graph = RenderGraph::new();
    let mut out = graph.import_image(ImageDesc::output("swapchain", Format::Bgra8Srgb), Access::Present);
    let mut hdr = graph.create_image(ImageDesc::hdr("hdr"));
    let mut depth = graph.create_image(ImageDesc::depth("depth"));
    graph
        .add_pass("forward", kinds::FORWARD)
        .write_clear(&mut hdr, Access::ColorAttachment, BLACK)
        .write_clear(&mut depth, Access::DepthAttachment, FAR);
    if sky {
        graph
            .add_pass("sky", kinds::SKYBOX)
            .read(&depth, Access::Sampled)
            .write(&mut hdr, Access::ColorAttachment);
    }
    graph.add_pass("transparent", kinds::TRANSPARENT).write(&mut hdr, Access::ColorAttachment).write_clear(
        &mut depth,
        Access::DepthAttachment,
        FAR,
    );
    graph
        .add_pass("tonemap", kinds::TONEMAP)
        .read(&hdr, Access::Sampled)
        .write(&mut out, Access::ColorAttachment);
    graph.add_pass("present", kinds::PRESENT).read(&out, Access::Present).side_effect();
    let (h, d, o) = (hdr.id(), depth.id(), out.id());
    (graph.compile().unwrap(), h, d, o)
}

#[test]
fn first_writer_that_declares_a_clear_clears() {
    let (frame, hdr, depth, _) = forward_frame(false);
    assert_eq!(attachment(&frame, "forward", hdr).load, LoadOp::Clear(BLACK));
    assert_eq!(attachment(&frame, "forward", depth).load, LoadOp::Clear(FAR));
}

#[test]
fn a_later_writer_loads_even_if_it_declares_a_clear() {
    let (frame, hdr, depth, _) = forward_frame(false);
    assert_eq!(attachment(&frame, "transparent", hdr).load, LoadOp::Load);
    assert_eq!(attachment(&frame, "transparent", depth).load, LoadOp::Load);
}

#[test]
fn opaque_depth_reaches_the_transparent_pass_after_a_pass_that_only_sampled_it() {
    // The defect this rule fixes: the sky's read of the depth made the transparent pass clear it.
    let (frame, _, depth, _) = forward_frame(true);
    assert_eq!(frame.pass_names(), ["forward", "sky", "transparent", "tonemap", "present"]);
    assert_eq!(attachment(&frame, "transparent", depth).load, LoadOp::Load);
    assert_eq!(attachment(&frame, "forward", depth).store, StoreOp::Store);
}

#[test]
fn first_writer_without_a_clear_does_not_care() {
    let (frame, _, _, out) = forward_frame(false);
    assert_eq!(attachment(&frame, "tonemap", out).load, LoadOp::DontCare);
}

#[test]
fn contents_nothing_reads_later_are_not_stored() {
    let (frame, _, depth, _) = forward_frame(false);
    assert_eq!(attachment(&frame, "transparent", depth).store, StoreOp::DontCare);
}

#[test]
fn contents_a_later_pass_reads_or_loads_are_stored() {
    let (frame, hdr, depth, _) = forward_frame(false);
    // The transparent pass loads both; the tonemap pass samples the colour.
    assert_eq!(attachment(&frame, "forward", hdr).store, StoreOp::Store);
    assert_eq!(attachment(&frame, "forward", depth).store, StoreOp::Store);
    assert_eq!(attachment(&frame, "transparent", hdr).store, StoreOp::Store);
}

#[test]
fn imported_images_are_stored_for_the_outside() {
    let (frame, _, _, out) = forward_frame(false);
    assert_eq!(attachment(&frame, "tonemap", out).store, StoreOp::Store);
}

#[test]
fn a_pass_that_reads_its_own_attachment_loads_it() {
    let mut graph = RenderGraph::new();
    let mut out = graph.import_image(ImageDesc::output("target", Format::Rgba8Unorm), Access::HostRead);
    graph.add_pass("overlay", kinds::UI).read(&out, Access::ColorAttachment).write_clear(
        &mut out,
        Access::ColorAttachment,
        BLACK,
    );
    graph.add_pass("readback", kinds::READBACK).read(&out, Access::TransferSrc).side_effect();
    let id = out.id();
    let frame = graph.compile().unwrap();
    assert_eq!(attachment(&frame, "overlay", id).load, LoadOp::Load);
}

#[test]
fn only_colour_and_depth_attachments_get_operations() {
    let (frame, _, _, _) = forward_frame(true);
    let sky = frame.passes.iter().find(|p| p.name == "sky").unwrap();
    assert_eq!(sky.attachments.len(), 1, "the sampled depth is not an attachment of the sky pass");
    assert!(frame.passes.iter().find(|p| p.name == "present").unwrap().attachments.is_empty());
}

/// Two shadow faces in regions of one atlas (the second with or without a render area), then
/// a pass that samples it.
fn atlas_frame(second_area: bool) -> (CompiledGraph, ResourceId) {
    let mut graph = RenderGraph::new();
    let mut out = graph.import_image(ImageDesc::output("swapchain", Format::Bgra8Srgb), Access::Present);
    let mut atlas = graph.create_image(ImageDesc::fixed("atlas", 64, 64, Format::Depth32Float));
    let lit = ClearValue::Depth(1.0);
    (graph.add_pass("face 0", kinds::shadow(0, 0))).render_area([0, 0, 32, 32]).write_clear(
        &mut atlas,
        Access::DepthAttachment,
        lit,
    );
    let mut second = graph.add_pass("face 1", kinds::shadow(0, 1));
    if second_area {
        second.render_area([32, 0, 32, 32]);
    }
    second.write_clear(&mut atlas, Access::DepthAttachment, lit);
    graph
        .add_pass("forward", kinds::FORWARD)
        .read(&atlas, Access::DepthSampled)
        .write(&mut out, Access::ColorAttachment);
    graph.add_pass("present", kinds::PRESENT).read(&out, Access::Present).side_effect();
    let id = atlas.id();
    (graph.compile().unwrap(), id)
}

#[test]
fn a_later_writer_with_a_render_area_clears_only_that_area() {
    let (frame, atlas) = atlas_frame(true);
    for face in ["face 0", "face 1"] {
        assert_eq!(attachment(&frame, face, atlas).load, LoadOp::Clear(ClearValue::Depth(1.0)), "{face}");
        assert_eq!(attachment(&frame, face, atlas).store, StoreOp::Store, "{face}");
    }
    let second = frame.passes.iter().find(|p| p.name == "face 1").unwrap();
    assert_eq!(second.render_area, Some([32, 0, 32, 32]));
    // The first face's texels survive the second's clear: its barrier keeps the layout.
    let barrier = second.barriers.iter().find(|b| b.resource == atlas).unwrap();
    assert_eq!(barrier.from, Some(Access::DepthAttachment));
    assert!(frame.to_string().contains("ops: atlas: clear(1)/store in 32,0 32x32"), "{frame}");
    // Without an area the second face would clear the first's region: it loads instead.
    let (frame, atlas) = atlas_frame(false);
    assert_eq!(attachment(&frame, "face 1", atlas).load, LoadOp::Load);
}
