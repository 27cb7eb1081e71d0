//! Transient lifetimes and the aliasing placement.

use super::alias::{place, AliasRequest, Lifetime};
use super::kind::test_kinds as kinds;
use super::*;

fn request(id: u32, first: usize, last: usize, size: u64, align: u64) -> AliasRequest {
    AliasRequest { lifetime: Lifetime { resource: ResourceId(id), first, last }, size, align }
}

#[test]
fn resources_alive_at_different_times_share_memory() {
    let plan = place(&[request(0, 0, 1, 100, 1), request(1, 2, 3, 100, 1)]);
    assert_eq!(plan.placements.iter().map(|p| p.offset).collect::<Vec<_>>(), [0, 0]);
    assert_eq!((plan.bytes, plan.unaliased_bytes), (100, 200));
    assert_eq!(plan.groups().len(), 1);
    assert_eq!(plan.predecessors(ResourceId(1)).len(), 1);
    assert!(plan.predecessors(ResourceId(0)).is_empty());
}

#[test]
fn resources_alive_together_never_share_a_byte() {
    // A deterministic jumble of lifetimes, sizes and alignments.
    let mut seed = 0x2545_f491_u64;
    let mut next = move |n: u64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed % n
    };
    let requests: Vec<AliasRequest> = (0..60)
        .map(|i| {
            let first = next(20) as usize;
            let last = first + next(6) as usize;
            request(i, first, last, 1 + next(5000), 1 << next(9))
        })
        .collect();
    let plan = place(&requests);
    assert_eq!(plan.placements.len(), requests.len());
    for (i, a) in plan.placements.iter().enumerate() {
        assert_eq!(a.offset % a.request.align.max(1), 0, "misaligned {a:?}");
        assert!(a.offset + a.request.size <= plan.bytes);
        for b in &plan.placements[i + 1..] {
            if a.request.lifetime.overlaps(&b.request.lifetime) {
                assert!(!a.shares_memory(b), "{a:?} and {b:?} are alive together in the same memory");
            }
        }
    }
    assert!(plan.bytes < plan.unaliased_bytes);
}

#[test]
fn a_gap_between_live_resources_is_reused_when_it_fits() {
    // 0 and 2 live all frame with a 100-byte hole between them once 1 is gone; 3 fits the hole.
    let plan = place(&[
        request(0, 0, 9, 1000, 1),
        request(1, 0, 2, 100, 1),
        request(2, 0, 9, 1000, 1),
        request(3, 5, 6, 100, 1),
    ]);
    let offset =
        |id| plan.placements.iter().find(|p| p.request.lifetime.resource == ResourceId(id)).unwrap().offset;
    assert_eq!(offset(3), offset(1));
    assert_eq!(plan.bytes, 2100);
}

/// Shadow map -> forward (hdr, depth) -> bloom (reads hdr) -> tonemap, as the planner builds it.
fn small_frame() -> (CompiledGraph, [ResourceId; 4]) {
    let mut graph = RenderGraph::new();
    let mut out = graph.import_image(ImageDesc::output("swapchain", Format::Bgra8Srgb), Access::Present);
    let mut shadow = graph.create_image(ImageDesc::shadow_map("shadow", 1024));
    let mut hdr = graph.create_image(ImageDesc::hdr("hdr"));
    let mut depth = graph.create_image(ImageDesc::depth("depth"));
    let mut bloom = graph.create_image(ImageDesc::hdr("bloom").scaled(1, 2));
    graph.add_pass("shadow", kinds::shadow(0, 0)).write(&mut shadow, Access::DepthAttachment);
    graph
        .add_pass("forward", kinds::FORWARD)
        .read(&shadow, Access::DepthSampled)
        .write(&mut hdr, Access::ColorAttachment)
        .write(&mut depth, Access::DepthAttachment);
    graph
        .add_pass("bloom", kinds::BLOOM_BRIGHT)
        .read(&hdr, Access::Sampled)
        .write(&mut bloom, Access::ColorAttachment);
    graph
        .add_pass("tonemap", kinds::TONEMAP)
        .read(&hdr, Access::Sampled)
        .read(&bloom, Access::Sampled)
        .write(&mut out, Access::ColorAttachment);
    graph.add_pass("present", kinds::PRESENT).read(&out, Access::Present).side_effect();
    let ids = [shadow.id(), hdr.id(), depth.id(), bloom.id()];
    (graph.compile().unwrap(), ids)
}

#[test]
fn lifetimes_run_from_first_to_last_use_and_skip_imports() {
    let (frame, [shadow, hdr, depth, bloom]) = small_frame();
    let lifetimes = frame.transient_lifetimes(&[]);
    let of = |id| lifetimes.iter().find(|l| l.resource == id).map(|l| (l.first, l.last));
    assert_eq!(of(shadow), Some((0, 1)));
    assert_eq!(of(depth), Some((1, 1)));
    assert_eq!(of(hdr), Some((1, 3)));
    assert_eq!(of(bloom), Some((2, 3)));
    assert_eq!(lifetimes.len(), 4, "the imported swapchain image is not transient");
    // A capture after the frame keeps the shadow map alive to the end.
    let kept = frame.transient_lifetimes(&[shadow]);
    assert_eq!(kept.iter().find(|l| l.resource == shadow).map(|l| l.last), Some(4));
}

#[test]
fn the_bloom_target_takes_the_memory_of_the_dead_shadow_map_and_depth() {
    let (frame, [shadow, _, depth, bloom]) = small_frame();
    let plan = frame.estimated_aliasing((640, 360));
    let predecessors: Vec<ResourceId> =
        plan.predecessors(bloom).iter().map(|p| p.request.lifetime.resource).collect();
    assert!(predecessors.contains(&shadow) || predecessors.contains(&depth), "{predecessors:?}");
    assert!(plan.bytes < plan.unaliased_bytes);
}
