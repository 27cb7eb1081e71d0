//! The passes after the shadow maps, each declared only when the scene and settings call for
//! it: the opaque scene, the sky, transparent draws, bloom, blur and grayscale, tonemapping and
//! the output's consumer.

use super::{ListSpec, OutputDesc, OutputKind, Planner, FAR_DEPTH};
use crate::display_list::PipelineKey;
use crate::frustum::Frustum;
use crate::graph::{Access, Format, Handle, Image, ImageDesc, ImageSize, PassKind};
use crate::settings::RenderPath;

/// The opaque scene into `hdr` and `depth`: one forward pass, or the G-buffer then the
/// deferred lighting pass (which samples the G-buffer and the depth).
pub(super) fn opaque(
    p: &mut Planner,
    shadow_maps: &[Handle<Image>],
    hdr: &mut Handle<Image>,
    depth: &mut Handle<Image>,
) {
    let background = p.background();
    match p.settings.path {
        RenderPath::Forward => {
            let spec = p.camera_geometry(true);
            let mut pass = p.pass("forward", PassKind::Forward, spec);
            for map in shadow_maps {
                pass.read(map, Access::DepthSampled);
            }
            pass.write_clear(hdr, Access::ColorAttachment, background).write_clear(
                depth,
                Access::DepthAttachment,
                FAR_DEPTH,
            );
        }
        RenderPath::Deferred => {
            let mut albedo = p.graph.create_image(ImageDesc::output("gbuffer albedo", Format::Rgba8Srgb));
            let mut normal = p.graph.create_image(ImageDesc::output("gbuffer normal", Format::Rgba16Float));
            let spec = p.camera_geometry(true);
            p.pass("gbuffer", PassKind::GBuffer, spec)
                .write_clear(&mut albedo, Access::ColorAttachment, background)
                .write_clear(&mut normal, Access::ColorAttachment, background)
                .write_clear(depth, Access::DepthAttachment, FAR_DEPTH);
            p.check_finite(&albedo);
            p.check_finite(&normal);
            let mut pass = p.pass("lighting", PassKind::Lighting, ListSpec::Fullscreen(PipelineKey::Forward));
            pass.read(&albedo, Access::Sampled).read(&normal, Access::Sampled).read(depth, Access::Sampled);
            for map in shadow_maps {
                pass.read(map, Access::DepthSampled);
            }
            // Full screen: every texel is written (the background where nothing was drawn).
            pass.write(hdr, Access::ColorAttachment);
        }
    }
}

/// The sky fills what no surface covered (depth still at the far plane), over the lit image.
pub(super) fn sky(p: &mut Planner, depth: &Handle<Image>, hdr: &mut Handle<Image>) {
    if p.settings.sky_pass(p.frame.skybox) {
        p.pass("sky", PassKind::Skybox, ListSpec::Fullscreen(PipelineKey::Forward))
            .read(depth, Access::Sampled)
            .write(hdr, Access::ColorAttachment);
    }
}

/// Transparent draws blend over the opaque image and the sky, back to front, lit like the
/// forward pass; they test the opaque depth (loaded: an earlier pass wrote it) but do not
/// write it.
pub(super) fn transparent(
    p: &mut Planner,
    shadow_maps: &[Handle<Image>],
    hdr: &mut Handle<Image>,
    depth: &mut Handle<Image>,
) {
    let frustum = Frustum::from_clip(&p.camera_clip);
    if p.frame.draws.iter().any(|d| d.transparent && frustum.intersects(&d.world_aabb)) {
        let spec = ListSpec::Transparent { clip: p.camera_clip };
        let mut pass = p.pass("transparent", PassKind::Transparent, spec);
        for map in shadow_maps {
            pass.read(map, Access::DepthSampled);
        }
        pass.write(hdr, Access::ColorAttachment).write(depth, Access::DepthAttachment);
    }
    // The lit image is complete: forward or lighting, the sky and transparent draws wrote it.
    p.check_finite(hdr);
}

/// Bloom: a bright pass at half size, a down chain, then an up chain that adds each level
/// back; the last up level, or `None` without bloom.
pub(super) fn bloom(p: &mut Planner, hdr: &Handle<Image>) -> Option<Handle<Image>> {
    let settings = p.settings;
    // Forced, zero-strength bloom still runs the chain (what `coal bench frame` compares).
    let forced = settings.force_passes && settings.bloom && settings.bloom_levels > 0;
    if !(settings.bloom_active() || forced) {
        return None;
    }
    let fullscreen = || ListSpec::Fullscreen(PipelineKey::Forward);
    // At most the half-size image's full mip chain: past 1x1 a level has nothing to add.
    let (w, h) = ImageSize::Output.mip(1).resolve(p.output);
    let levels = settings.bloom_levels.min(32 - w.max(h).leading_zeros());
    // The down chain is the mips of one half-size image, the up chain the mips of another: a
    // pass reads one mip and writes the next, each mip with its own handle and barriers.
    let chain = |p: &mut Planner, name: &str, mips: u32| {
        let image = p.graph.create_image(ImageDesc::hdr(name).scaled(1, 2).with_mips(mips));
        (0..mips).map(|mip| p.graph.subresource(&image, mip, 0)).collect::<Vec<_>>()
    };
    let mut down = chain(p, "bloom", levels);
    let mut up_chain = chain(p, "bloom up", levels.saturating_sub(1));
    p.pass("bloom bright", PassKind::BloomBright, fullscreen())
        .read(hdr, Access::Sampled)
        .write(&mut down[0], Access::ColorAttachment);
    p.check_finite(&down[0]);
    for level in 1..levels as usize {
        let (before, rest) = down.split_at_mut(level);
        p.pass(format!("bloom down {level}"), PassKind::BloomDown { level: level as u32 }, fullscreen())
            .read(&before[level - 1], Access::Sampled)
            .write(&mut rest[0], Access::ColorAttachment);
        p.check_finite(&rest[0]);
    }
    let mut up = down.pop()?;
    for level in (0..levels.saturating_sub(1)).rev() {
        // Mip `level` of the up chain: popped from the end, as the levels count down.
        let Some(mut sum) = up_chain.pop() else { break };
        p.pass(format!("bloom up {level}"), PassKind::BloomUp { level }, fullscreen())
            .read(&up, Access::Sampled)
            .read(&down[level as usize], Access::Sampled)
            .write(&mut sum, Access::ColorAttachment);
        p.check_finite(&sum);
        up = sum;
    }
    Some(up)
}

/// Blur (two separable passes) and grayscale, on the HDR image before tonemapping; the image
/// the tonemapper reads.
pub(super) fn effects(p: &mut Planner, mut hdr: Handle<Image>) -> Handle<Image> {
    let blur = p.settings.blur;
    if blur > 0.0 {
        for (name, dir) in [("blur horizontal", [1.0, 0.0]), ("blur vertical", [0.0, 1.0])] {
            let mut blurred = p.graph.create_image(ImageDesc::hdr(name));
            p.pass(name, PassKind::Blur, ListSpec::Post([dir[0], dir[1], blur, 0.0]))
                .read(&hdr, Access::Sampled)
                .write(&mut blurred, Access::ColorAttachment);
            p.check_finite(&blurred);
            hdr = blurred;
        }
    }
    if p.settings.grayscale {
        let mut grey = p.graph.create_image(ImageDesc::hdr("grayscale"));
        p.pass("grayscale", PassKind::Grayscale, ListSpec::Post([0.0; 4]))
            .read(&hdr, Access::Sampled)
            .write(&mut grey, Access::ColorAttachment);
        p.check_finite(&grey);
        hdr = grey;
    }
    hdr
}

/// Tonemapping into the imported output, and the output's consumer: a readback, a present, or
/// the editor's UI pass that samples it (`super::ui`).
pub(super) fn output(
    p: &mut Planner,
    hdr: &Handle<Image>,
    bloom: Option<&Handle<Image>>,
    output: OutputDesc,
) -> Option<super::UiImports> {
    let (name, initial) = match output.kind {
        OutputKind::Readback => ("output", Access::HostRead),
        OutputKind::Present => ("output", Access::Present),
        OutputKind::Ui(_) => ("viewport", Access::Sampled),
    };
    let mut out = p.graph.import_image(ImageDesc::output(name, output.format), initial);
    let mut tonemap = p.pass("tonemap", PassKind::Tonemap, ListSpec::Fullscreen(PipelineKey::Forward));
    tonemap.read(hdr, Access::Sampled);
    if let Some(bloom) = bloom {
        tonemap.read(bloom, Access::Sampled);
    }
    tonemap.write(&mut out, Access::ColorAttachment);
    match output.kind {
        OutputKind::Readback => {
            p.pass("readback", PassKind::Readback, ListSpec::None)
                .read(&out, Access::TransferSrc)
                .side_effect();
            None
        }
        OutputKind::Present => {
            p.pass("present", PassKind::Present, ListSpec::None).read(&out, Access::Present).side_effect();
            None
        }
        OutputKind::Ui(ui) => Some(super::ui::declare(p, &out, ui)),
    }
}
