use super::kind::test_kinds as kinds;
use super::*;

fn colour(name: &str) -> ImageDesc {
    ImageDesc::output(name, Format::Rgba8Unorm)
}

fn swapchain(graph: &mut RenderGraph) -> Handle<Image> {
    graph.import_image(ImageDesc::output("swapchain", Format::Bgra8Srgb), Access::Present)
}

fn present(graph: &mut RenderGraph, image: &Handle<Image>) {
    graph.add_pass("present", kinds::PRESENT).read(image, Access::Present).side_effect();
}

fn graphics(access: Access) -> PriorUse {
    PriorUse { access, pass_type: PassType::Graphics }
}

fn pass<'a>(frame: &'a CompiledGraph, name: &str) -> &'a CompiledPass {
    frame.passes.iter().find(|p| p.name == name).unwrap_or_else(|| panic!("no pass {name}"))
}

#[test]
fn pass_whose_output_nobody_reads_is_culled() {
    let mut graph = RenderGraph::new();
    let mut out = swapchain(&mut graph);
    let mut unused = graph.create_image(colour("unused"));
    graph.add_pass("grayscale", kinds::GRAYSCALE).write(&mut unused, Access::ColorAttachment);
    graph.add_pass("ui", kinds::UI).write(&mut out, Access::ColorAttachment);
    present(&mut graph, &out);
    let frame = graph.compile().unwrap();
    assert_eq!(frame.pass_names(), ["ui", "present"]);
    assert_eq!(frame.culled.len(), 1);
    assert_eq!(
        (frame.culled[0].name.as_str(), frame.culled[0].reason.as_str()),
        ("grayscale", "nothing reads its outputs")
    );
    assert!(frame.images.iter().all(|(_, d, _)| d.name != "unused"), "a culled pass's image is not created");
}

#[test]
fn culling_propagates_through_chains() {
    let mut graph = RenderGraph::new();
    let mut out = swapchain(&mut graph);
    let (mut bright, mut down, mut up) = (
        graph.create_image(colour("bright")),
        graph.create_image(colour("down")),
        graph.create_image(colour("up")),
    );
    graph.add_pass("bright", kinds::BLOOM_BRIGHT).write(&mut bright, Access::ColorAttachment);
    graph
        .add_pass("down", kinds::bloom_down(1))
        .read(&bright, Access::Sampled)
        .write(&mut down, Access::ColorAttachment);
    graph
        .add_pass("up", kinds::bloom_up(1))
        .read(&down, Access::Sampled)
        .write(&mut up, Access::ColorAttachment);
    graph.add_pass("ui", kinds::UI).write(&mut out, Access::ColorAttachment);
    present(&mut graph, &out);
    let frame = graph.compile().unwrap();
    assert_eq!(frame.pass_names(), ["ui", "present"]);
    let culled: Vec<_> = frame.culled.iter().map(|c| (c.name.as_str(), c.reason.as_str())).collect();
    assert_eq!(
        culled,
        [
            ("bright", "its outputs are read only by culled passes: down"),
            ("down", "its outputs are read only by culled passes: up"),
            ("up", "nothing reads its outputs"),
        ]
    );
}

#[test]
fn side_effect_pass_is_kept() {
    let mut graph = RenderGraph::new();
    let mut scratch = graph.create_image(colour("timestamps"));
    graph.add_pass("timestamps", kinds::READBACK).write(&mut scratch, Access::TransferDst).side_effect();
    assert_eq!(graph.compile().unwrap().pass_names(), ["timestamps"]);
}

#[test]
fn graph_without_side_effects_has_no_output() {
    let mut graph = RenderGraph::new();
    let mut image = graph.create_image(colour("hdr"));
    graph.add_pass("forward", kinds::FORWARD).write(&mut image, Access::ColorAttachment);
    assert_eq!(graph.compile(), Err(GraphError::NoOutput));
}

#[test]
fn read_of_a_resource_nobody_wrote_names_the_pass() {
    let mut graph = RenderGraph::new();
    let gbuffer = graph.create_image(colour("albedo"));
    graph.add_pass("lighting", kinds::LIGHTING).read(&gbuffer, Access::Sampled).side_effect();
    let error = graph.compile().unwrap_err();
    assert_eq!(error, GraphError::ReadBeforeWrite { pass: "lighting".into(), resource: "albedo".into() });
    let text = error.to_string();
    assert!(text.contains("lighting") && text.contains("albedo"), "{text}");
}

#[test]
fn depth_attachment_on_colour_format_is_rejected() {
    let mut graph = RenderGraph::new();
    let mut image = graph.create_image(colour("albedo"));
    graph.add_pass("shadow", kinds::shadow(0, 0)).write(&mut image, Access::DepthAttachment).side_effect();
    let error = graph.compile().unwrap_err();
    assert!(
        matches!(&error, GraphError::FormatMismatch { pass, access: Access::DepthAttachment, format: Format::Rgba8Unorm, .. } if pass == "shadow")
    );
    assert!(error.to_string().contains("albedo"));
}

#[test]
fn colour_attachment_on_depth_format_is_rejected() {
    let mut graph = RenderGraph::new();
    let mut depth = graph.create_image(ImageDesc::depth("depth"));
    graph.add_pass("forward", kinds::FORWARD).write(&mut depth, Access::ColorAttachment).side_effect();
    assert!(matches!(
        graph.compile(),
        Err(GraphError::FormatMismatch { access: Access::ColorAttachment, .. })
    ));
}

/// The shadow map rendered once, then sampled by lighting and by the transparent pass.
fn shadowed_frame() -> CompiledGraph {
    let mut graph = RenderGraph::new();
    let mut out = swapchain(&mut graph);
    let mut shadow = graph.create_image(ImageDesc::shadow_map("shadow0", 2048));
    let mut hdr = graph.create_image(ImageDesc::hdr("hdr"));
    graph.add_pass("shadow", kinds::shadow(0, 0)).write(&mut shadow, Access::DepthAttachment);
    graph
        .add_pass("lighting", kinds::LIGHTING)
        .read(&shadow, Access::DepthSampled)
        .write(&mut hdr, Access::ColorAttachment);
    graph
        .add_pass("transparent", kinds::TRANSPARENT)
        .read(&shadow, Access::DepthSampled)
        .write(&mut hdr, Access::ColorAttachment);
    graph
        .add_pass("tonemap", kinds::TONEMAP)
        .read(&hdr, Access::Sampled)
        .write(&mut out, Access::ColorAttachment);
    present(&mut graph, &out);
    graph.compile().unwrap()
}

#[test]
fn two_samplers_of_one_image_need_one_barrier() {
    let frame = shadowed_frame();
    let shadow = frame.images.iter().find(|(_, d, _)| d.name == "shadow0").unwrap().0;
    let on_shadow = |name| {
        pass(&frame, name).barriers.iter().filter(|b| b.resource == shadow).cloned().collect::<Vec<_>>()
    };
    assert_eq!(
        on_shadow("shadow"),
        [Barrier { resource: shadow, from: None, to: Access::DepthAttachment, after: vec![] }]
    );
    assert_eq!(
        on_shadow("lighting"),
        [Barrier {
            resource: shadow,
            from: Some(Access::DepthAttachment),
            to: Access::DepthSampled,
            after: vec![graphics(Access::DepthAttachment)]
        }]
    );
    assert_eq!(on_shadow("transparent"), []);
}

#[test]
fn write_after_write_gets_a_barrier_and_keeps_the_first_writer() {
    let frame = shadowed_frame();
    assert_eq!(frame.pass_names(), ["shadow", "lighting", "transparent", "tonemap", "present"]);
    let hdr = pass(&frame, "lighting").writes[0].0;
    assert_eq!(
        pass(&frame, "transparent").barriers,
        [Barrier {
            resource: hdr,
            from: Some(Access::ColorAttachment),
            to: Access::ColorAttachment,
            after: vec![graphics(Access::ColorAttachment)]
        }]
    );
}

#[test]
fn write_after_read_gets_a_barrier() {
    let mut graph = RenderGraph::new();
    let mut out = swapchain(&mut graph);
    let mut image = graph.create_image(colour("blurred"));
    graph.add_pass("blur", kinds::BLUR).write(&mut image, Access::ColorAttachment);
    graph
        .add_pass("copy", kinds::TONEMAP)
        .read(&image, Access::TransferSrc)
        .write(&mut out, Access::TransferDst);
    graph.add_pass("clear", kinds::GRAYSCALE).write(&mut image, Access::TransferDst).side_effect();
    present(&mut graph, &out);
    let frame = graph.compile().unwrap();
    let id = image.id();
    assert!(pass(&frame, "clear").barriers.contains(&Barrier {
        resource: id,
        from: Some(Access::TransferSrc),
        to: Access::TransferDst,
        // The blur's write and the copy's read both finish before the clear writes.
        after: vec![graphics(Access::ColorAttachment), graphics(Access::TransferSrc)],
    }));
    assert_eq!(frame.pass_names(), ["blur", "copy", "clear", "present"]);
}

#[test]
fn order_respects_dependencies_and_declaration_order() {
    let mut graph = RenderGraph::new();
    let mut image = graph.create_image(colour("image"));
    let (mut early, mut last) = (graph.create_image(colour("early")), graph.create_image(colour("last")));
    graph.add_pass("draw", kinds::FORWARD).write(&mut image, Access::ColorAttachment);
    let first_version = image.duplicate();
    graph.add_pass("overwrite", kinds::UI).write(&mut image, Access::ColorAttachment).side_effect();
    // Reads the version `overwrite` replaces, so it must run before `overwrite`.
    graph
        .add_pass("early_read", kinds::BLUR)
        .read(&first_version, Access::Sampled)
        .write(&mut early, Access::ColorAttachment)
        .side_effect();
    graph.add_pass("independent", kinds::GRAYSCALE).write(&mut last, Access::ColorAttachment).side_effect();
    let frame = graph.compile().unwrap();
    assert_eq!(frame.pass_names(), ["draw", "early_read", "overwrite", "independent"]);
    let on_image = |name| pass(&frame, name).barriers.iter().find(|b| b.resource == image.id()).cloned();
    assert_eq!(on_image("early_read").map(|b| b.from), Some(Some(Access::ColorAttachment)));
    assert_eq!(on_image("overwrite").map(|b| b.from), Some(Some(Access::Sampled)));
}

#[test]
fn imported_image_starts_from_its_initial_access() {
    let mut graph = RenderGraph::new();
    let mut out = swapchain(&mut graph);
    graph.add_pass("ui", kinds::UI).write(&mut out, Access::ColorAttachment);
    present(&mut graph, &out);
    let frame = graph.compile().unwrap();
    let id = out.id();
    assert_eq!(
        pass(&frame, "ui").barriers,
        [Barrier { resource: id, from: Some(Access::Present), to: Access::ColorAttachment, after: vec![] }]
    );
    assert_eq!(frame.final_access(id), Some(Access::Present));
    assert_eq!(frame.images, [(id, ImageDesc::output("swapchain", Format::Bgra8Srgb), true)]);
}

#[test]
fn imported_image_may_be_read_before_any_write() {
    let mut graph = RenderGraph::new();
    let environment = graph.import_image(ImageDesc::hdr("environment"), Access::Sampled);
    let mut readback = graph.import_buffer(BufferDesc::new("readback", 4096), Access::HostRead);
    graph
        .add_pass("readback", kinds::READBACK)
        .read(&environment, Access::Sampled)
        .write(&mut readback, Access::TransferDst)
        .side_effect();
    let frame = graph.compile().unwrap();
    // Already in the sampled layout and visible: a read after a read needs nothing.
    assert_eq!(
        pass(&frame, "readback").barriers,
        [Barrier {
            resource: readback.id(),
            from: Some(Access::HostRead),
            to: Access::TransferDst,
            after: vec![]
        }]
    );
    assert_eq!(frame.final_access(readback.id()), Some(Access::TransferDst));
    assert_eq!(frame.final_access(environment.id()), Some(Access::Sampled));
}

#[test]
fn stale_write_is_rejected() {
    let mut graph = RenderGraph::new();
    let mut image = graph.create_image(colour("hdr"));
    let mut stale = image.duplicate();
    graph.add_pass("forward", kinds::FORWARD).write(&mut image, Access::ColorAttachment).side_effect();
    graph.add_pass("skybox", kinds::SKYBOX).write(&mut stale, Access::ColorAttachment);
    assert_eq!(
        graph.compile(),
        Err(GraphError::StaleWrite { pass: "skybox".into(), resource: "hdr".into() })
    );
}

#[test]
fn cycle_is_reported_with_its_passes() {
    let mut graph = RenderGraph::new();
    let (mut x, mut y) = (graph.create_image(colour("x")), graph.create_image(colour("y")));
    graph.add_pass("a", kinds::FORWARD).write(&mut x, Access::ColorAttachment);
    let old_x = x.duplicate();
    graph
        .add_pass("b", kinds::BLUR)
        .write(&mut x, Access::ColorAttachment)
        .write(&mut y, Access::ColorAttachment);
    // Needs b's y but also the x that b overwrites.
    graph.add_pass("c", kinds::TONEMAP).read(&old_x, Access::Sampled).read(&y, Access::Sampled).side_effect();
    match graph.compile() {
        Err(GraphError::Cycle { mut passes }) => {
            passes.sort();
            assert_eq!(passes, ["b", "c"]);
        }
        other => panic!("expected a cycle, got {other:?}"),
    }
}

#[test]
fn misused_accesses_are_rejected_naming_the_pass() {
    let mut other = RenderGraph::new();
    let foreign = other.create_image(colour("elsewhere"));
    let mut graph = RenderGraph::new();
    graph.add_pass("p", kinds::UI).read(&foreign, Access::Sampled).side_effect();
    assert!(matches!(graph.compile(), Err(GraphError::ForeignHandle { pass, .. }) if pass == "p"));

    let mut graph = RenderGraph::new();
    let mut image = graph.create_image(colour("img"));
    graph.add_pass("p", kinds::UI).write(&mut image, Access::Sampled).side_effect();
    assert!(matches!(graph.compile(), Err(GraphError::InvalidAccess { access: Access::Sampled, .. })));

    let mut graph = RenderGraph::new();
    let mut buffer = graph.create_buffer(BufferDesc::new("buf", 16));
    graph.add_pass("p", kinds::UI).write(&mut buffer, Access::ColorAttachment).side_effect();
    assert!(matches!(
        graph.compile(),
        Err(GraphError::InvalidAccess { access: Access::ColorAttachment, .. })
    ));

    let mut graph = RenderGraph::new();
    let mut image = graph.create_image(colour("img"));
    graph.add_pass("draw", kinds::FORWARD).write(&mut image, Access::ColorAttachment);
    graph
        .add_pass("feedback", kinds::BLUR)
        .read(&image, Access::Sampled)
        .write(&mut image, Access::ColorAttachment)
        .side_effect();
    let error = graph.compile().unwrap_err();
    assert!(matches!(&error, GraphError::InvalidAccess { pass, .. } if pass == "feedback"), "{error}");
}

#[test]
fn blending_reads_and_writes_one_attachment_in_one_pass() {
    let mut graph = RenderGraph::new();
    let mut hdr = graph.create_image(ImageDesc::hdr("hdr"));
    graph.add_pass("forward", kinds::FORWARD).write(&mut hdr, Access::ColorAttachment);
    graph
        .add_pass("transparent", kinds::TRANSPARENT)
        .read(&hdr, Access::ColorAttachment)
        .write(&mut hdr, Access::ColorAttachment)
        .side_effect();
    let frame = graph.compile().unwrap();
    let blend = pass(&frame, "transparent");
    assert_eq!((blend.reads.len(), blend.writes.len(), blend.barriers.len()), (1, 1, 1));
}

#[test]
fn display_lists_passes_in_order_then_culled() {
    let mut graph = RenderGraph::new();
    let mut out = swapchain(&mut graph);
    let mut unused = graph.create_image(colour("bloom"));
    graph.add_pass("bloom", kinds::BLOOM_BRIGHT).write(&mut unused, Access::ColorAttachment);
    graph.add_pass("ui", kinds::UI).write(&mut out, Access::ColorAttachment);
    present(&mut graph, &out);
    let text = graph.compile().unwrap().to_string();
    assert_eq!(
        text,
        "ui [Ui] reads: - writes: swapchain(ColorAttachment) barriers: swapchain: Present->ColorAttachment \
         ops: swapchain: dont-care/store\n\
         present [Present] reads: swapchain(Present) writes: - barriers: swapchain: ColorAttachment->Present ops: -\n\
         bloom [BloomBright] culled: nothing reads its outputs\n"
    );
}

#[test]
fn json_round_trips_with_the_documented_keys() {
    let frame = shadowed_frame();
    let json: serde_json::Value = serde_json::from_str(&frame.to_json()).unwrap();
    let keys = |v: &serde_json::Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(keys(&json), ["buffers", "culled", "images", "passes"]);
    let shadow = &json["passes"][0];
    assert_eq!(keys(shadow), ["attachments", "barriers", "id", "kind", "name", "reads", "writes"]);
    assert_eq!(
        shadow["attachments"][0],
        serde_json::json!({ "resource": "shadow0", "id": 1, "access": "DepthAttachment", "load": "DontCare",
                            "store": "Store" })
    );
    assert_eq!(shadow["kind"], serde_json::json!({ "Shadow": { "light": 0, "face": 0 } }));
    assert_eq!(
        shadow["writes"][0],
        serde_json::json!({ "resource": "shadow0", "id": 1, "access": "DepthAttachment" })
    );
    assert_eq!(
        shadow["barriers"][0],
        serde_json::json!({ "resource": "shadow0", "id": 1, "from": null, "to": "DepthAttachment" })
    );
    assert_eq!(json["passes"][1]["reads"][0]["access"], "DepthSampled");
    let names: Vec<&str> =
        json["passes"].as_array().unwrap().iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(names, frame.pass_names());
    let image = &json["images"][0];
    assert_eq!(keys(image), ["final_access", "format", "id", "imported", "layers", "mips", "name", "size"]);
    assert_eq!((image["name"].as_str(), image["imported"].as_bool()), (Some("swapchain"), Some(true)));
    assert_eq!(image["final_access"], "Present");
    assert_eq!(json["images"][1]["size"], serde_json::json!({ "Fixed": { "width": 2048, "height": 2048 } }));
    assert_eq!(json["culled"], serde_json::json!([]));
}

#[test]
fn image_sizes_follow_the_output_and_are_never_zero() {
    assert_eq!(ImageSize::Output.resolve((1920, 1080)), (1920, 1080));
    assert_eq!(ImageSize::OutputScaled { num: 1, den: 2 }.resolve((1920, 1080)), (960, 540));
    assert_eq!(ImageSize::OutputScaled { num: 1, den: 64 }.resolve((40, 20)), (1, 1));
    assert_eq!(ImageSize::OutputScaled { num: 3, den: 0 }.resolve((10, 10)), (30, 30));
    assert_eq!(ImageSize::Output.resolve((0, 0)), (1, 1));
    assert_eq!(ImageSize::Fixed { width: 0, height: 512 }.resolve((1, 1)), (1, 512));
    assert_eq!(ImageDesc::shadow_map("s", 1024).with_mips(0).with_layers(6).mips, 1);
}

#[test]
fn a_read_on_another_pass_type_waits_for_the_write_again() {
    let mut graph = RenderGraph::new();
    let mut out = swapchain(&mut graph);
    let mut hdr = graph.create_image(ImageDesc::hdr("hdr"));
    let mut histogram = graph.create_buffer(BufferDesc::new("histogram", 1024));
    graph.add_pass("forward", kinds::FORWARD).write(&mut hdr, Access::ColorAttachment);
    graph
        .add_pass("histogram", kinds::BLUR)
        .on(PassType::Compute)
        .read(&hdr, Access::Sampled)
        .write(&mut histogram, Access::StorageWrite);
    graph
        .add_pass("tonemap", kinds::TONEMAP)
        .read(&hdr, Access::Sampled)
        .read(&histogram, Access::StorageRead)
        .write(&mut out, Access::ColorAttachment);
    present(&mut graph, &out);
    let frame = graph.compile().unwrap();
    let tonemap = pass(&frame, "tonemap");
    assert_eq!(tonemap.pass_type, PassType::Graphics);
    // Same layout as the compute read, but the fragment stage has not waited for the write yet,
    // nor for the layout transition the compute read's barrier made (ordered before compute
    // only).
    let on_hdr = tonemap.barriers.iter().find(|b| b.resource == hdr.id()).unwrap();
    let compute_read = PriorUse { access: Access::Sampled, pass_type: PassType::Compute };
    assert_eq!(
        (on_hdr.from, on_hdr.after.clone()),
        (Some(Access::Sampled), vec![graphics(Access::ColorAttachment), compute_read])
    );
    let on_histogram = tonemap.barriers.iter().find(|b| b.resource == histogram.id()).unwrap();
    assert_eq!(on_histogram.after, [PriorUse { access: Access::StorageWrite, pass_type: PassType::Compute }]);
}

#[test]
fn buffer_reads_of_different_kinds_share_the_write_barrier() {
    let mut graph = RenderGraph::new();
    let mut args = graph.create_buffer(BufferDesc::new("draw arguments", 64));
    let mut out = swapchain(&mut graph);
    graph.add_pass("cull", kinds::BLUR).on(PassType::Compute).write(&mut args, Access::StorageWrite);
    graph
        .add_pass("draw", kinds::FORWARD)
        .read(&args, Access::Indirect)
        .write(&mut out, Access::ColorAttachment);
    graph.add_pass("debug", kinds::UI).read(&args, Access::Uniform).write(&mut out, Access::ColorAttachment);
    present(&mut graph, &out);
    let frame = graph.compile().unwrap();
    let on_args = |name| pass(&frame, name).barriers.iter().find(|b| b.resource == args.id()).cloned();
    let write = PriorUse { access: Access::StorageWrite, pass_type: PassType::Compute };
    assert_eq!(on_args("draw").map(|b| (b.to, b.after)), Some((Access::Indirect, vec![write])));
    // A buffer has no layout: a second kind of read still waits only for the write.
    assert_eq!(on_args("debug").map(|b| (b.to, b.after)), Some((Access::Uniform, vec![write])));
}

#[test]
fn uniform_and_indirect_reads_of_an_image_are_rejected() {
    let mut graph = RenderGraph::new();
    let mut image = graph.create_image(colour("image"));
    graph.add_pass("draw", kinds::FORWARD).write(&mut image, Access::ColorAttachment);
    graph.add_pass("bad", kinds::UI).read(&image, Access::Uniform).side_effect();
    assert!(matches!(graph.compile(), Err(GraphError::InvalidAccess { .. })));
}

/// A downsampling chain in the mips of one image: each pass reads one mip and writes the next.
fn mip_chain() -> (CompiledGraph, ResourceId, Vec<ResourceId>) {
    let mut graph = RenderGraph::new();
    let mut out = swapchain(&mut graph);
    let chain = graph.create_image(ImageDesc::hdr("chain").scaled(1, 2).with_mips(3));
    let mut mips: Vec<Handle<Image>> = (0..3).map(|m| graph.subresource(&chain, m, 0)).collect();
    graph.add_pass("first", kinds::BLOOM_BRIGHT).write(&mut mips[0], Access::ColorAttachment);
    for level in 1..3 {
        let (before, rest) = mips.split_at_mut(level);
        graph
            .add_pass(format!("down {level}"), kinds::bloom_down(level as u32))
            .read(&before[level - 1], Access::Sampled)
            .write(&mut rest[0], Access::ColorAttachment);
    }
    graph
        .add_pass("tonemap", kinds::TONEMAP)
        .read(&mips[2], Access::Sampled)
        .write(&mut out, Access::ColorAttachment);
    present(&mut graph, &out);
    let ids = mips.iter().map(|m| m.id()).collect();
    (graph.compile().unwrap(), chain.id(), ids)
}

#[test]
fn each_mip_of_a_chain_has_its_own_versions_and_barriers() {
    let (frame, chain, mips) = mip_chain();
    assert_eq!(frame.pass_names(), ["first", "down 1", "down 2", "tonemap", "present"]);
    let down1 = pass(&frame, "down 1");
    // Mip 0 goes to sampled while mip 1 becomes an attachment, in the same pass.
    let on = |id| down1.barriers.iter().find(|b| b.resource == id).map(|b| (b.from, b.to));
    assert_eq!(on(mips[0]), Some((Some(Access::ColorAttachment), Access::Sampled)));
    assert_eq!(on(mips[1]), Some((None, Access::ColorAttachment)));
    assert_eq!(frame.subresources.len(), 3);
    assert!(frame.subresources.iter().all(|(_, s)| s.image == chain));
    assert_eq!(frame.subresources.iter().map(|(_, s)| s.mip).collect::<Vec<_>>(), [0, 1, 2]);
    let size = |id| frame.images.iter().find(|i| i.0 == id).unwrap().1.size.resolve((640, 360));
    assert_eq!((size(mips[0]), size(mips[2])), ((320, 180), (80, 45)));
}

#[test]
fn a_chain_lives_as_one_image_from_its_first_to_its_last_mip_use() {
    let (frame, chain, _) = mip_chain();
    let lifetimes = frame.transient_lifetimes(&[]);
    assert_eq!(lifetimes.len(), 1, "the mips get no memory of their own: {lifetimes:?}");
    assert_eq!((lifetimes[0].resource, lifetimes[0].first, lifetimes[0].last), (chain, 0, 3));
}

#[test]
fn an_image_with_subresource_handles_is_used_only_through_them() {
    let mut graph = RenderGraph::new();
    let mut image = graph.create_image(ImageDesc::hdr("chain").with_mips(2));
    let _mip = graph.subresource(&image, 0, 0);
    graph.add_pass("whole", kinds::BLUR).write(&mut image, Access::ColorAttachment).side_effect();
    assert!(
        matches!(graph.compile(), Err(GraphError::InvalidAccess { reason, .. }) if reason.contains("subresource"))
    );
    let mut graph = RenderGraph::new();
    let image = graph.create_image(ImageDesc::hdr("chain").with_mips(2));
    let mut past = graph.subresource(&image, 2, 0);
    graph.add_pass("past", kinds::BLUR).write(&mut past, Access::ColorAttachment).side_effect();
    assert!(
        matches!(graph.compile(), Err(GraphError::InvalidAccess { reason, .. }) if reason.contains("2 mips"))
    );
}

#[test]
fn a_history_write_is_kept_for_the_next_frame_and_its_previous_half_comes_from_outside() {
    let mut graph = RenderGraph::new();
    let mut out = swapchain(&mut graph);
    let mut history = graph.history_image(ImageDesc::hdr("accumulation"), Access::ColorAttachment);
    // Reads last frame's half, writes this frame's: kept though nothing this frame reads it.
    graph
        .add_pass("accumulate", kinds::bloom_up(0))
        .read(&history.previous, Access::Sampled)
        .write(&mut history.current, Access::ColorAttachment);
    graph.add_pass("ui", kinds::UI).write(&mut out, Access::ColorAttachment);
    present(&mut graph, &out);
    let frame = graph.compile().unwrap();
    assert_eq!(frame.pass_names(), ["accumulate", "ui", "present"]);
    assert_eq!(
        frame.histories,
        [HistoryPair { previous: history.previous.id(), current: history.current.id() }]
    );
    let accumulate = pass(&frame, "accumulate");
    let read = accumulate.barriers.iter().find(|b| b.resource == history.previous.id()).unwrap();
    assert_eq!((read.from, read.to), (Some(Access::ColorAttachment), Access::Sampled));
    // Last frame's contents of this half are two frames old: not loaded; stored for the next.
    let attachment = &accumulate.attachments[0];
    assert_eq!(
        (attachment.resource, attachment.load, attachment.store),
        (history.current.id(), LoadOp::DontCare, StoreOp::Store)
    );
    assert!(frame.images.iter().any(|(id, _, imported)| *id == history.current.id() && *imported));
}

#[test]
fn a_graph_whose_only_output_is_a_history_compiles() {
    let mut graph = RenderGraph::new();
    let mut history = graph.history_image(
        ImageDesc::hdr("average luminance").with_size(ImageSize::Fixed { width: 1, height: 1 }),
        Access::ColorAttachment,
    );
    graph
        .add_pass("adapt", kinds::bloom_up(0))
        .read(&history.previous, Access::Sampled)
        .write(&mut history.current, Access::ColorAttachment);
    assert_eq!(graph.compile().unwrap().pass_names(), ["adapt"]);
}
