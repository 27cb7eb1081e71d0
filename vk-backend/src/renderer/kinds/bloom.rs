//! Bloom: a bright pass at half size, a down chain, then an up chain that adds each level back,
//! on the post-processing shaders. The down chain is the mips of one half-size image, the up
//! chain the mips of another: a pass reads one mip and writes the next, each mip with its own
//! handle and barriers.

use super::post::{prepare_post, record_post};
use super::{FramePass, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::passes::PostShader;
use crate::renderer::record::Recorder;
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::{Chunk, PipelineKey};
use coal_engine::graph::{Access, Handle, Image, ImageDesc, ImageSize, PassDef, PassKind};
use coal_engine::plan::{ListSpec, Planner};

/// Why a frame has no bloom passes.
const BLOOM_OFF: &str = "bloom is off";

/// Extracts the bright texels at half size.
pub static BLOOM_BRIGHT: PassDef = PassDef::graphics("BloomBright").omitted_when(BLOOM_OFF);

/// One downsampling step: writes mip `level` of the down chain.
pub static BLOOM_DOWN: PassDef =
    PassDef::graphics("BloomDown").with_params(&["level"]).omitted_when(BLOOM_OFF);

/// One upsampling step: writes mip `level` of the up chain.
pub static BLOOM_UP: PassDef = PassDef::graphics("BloomUp").with_params(&["level"]).omitted_when(BLOOM_OFF);

/// The bloom chain, when it has a visible effect (or passes are forced); leaves its last up
/// level in `p.res.bloom` for tonemapping.
pub(super) struct Bloom;

impl FramePass for Bloom {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&BLOOM_BRIGHT, &BLOOM_DOWN, &BLOOM_UP];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        let settings = p.settings;
        // Forced, zero-strength bloom still runs the chain (what `coal bench frame` compares).
        let forced = settings.force_passes && settings.bloom && settings.bloom_levels > 0;
        if settings.bloom_active() || forced {
            p.res.bloom = declare_chain(p);
        }
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        let kind = f.plan.graph.passes[index].kind;
        let (shader, params) = if kind.is(&BLOOM_BRIGHT) {
            (PostShader::BloomBright, Some([f.plan.settings.bloom_threshold, 0.0, 0.0, 0.0]))
        } else if kind.is(&BLOOM_DOWN) {
            (PostShader::BloomDown, None)
        } else {
            (PostShader::BloomUp, None)
        };
        prepare_post(r, f, index, shader, params)
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        record_post(cx, cmd, index, prepared);
    }
}

/// The bright pass and the down and up chains from `p.res.hdr`; the last up level.
fn declare_chain(p: &mut Planner) -> Option<Handle<Image>> {
    let fullscreen = || ListSpec::Fullscreen(PipelineKey::Forward);
    // At most the half-size image's full mip chain: past 1x1 a level has nothing to add.
    let (w, h) = ImageSize::Output.mip(1).resolve(p.output_size());
    let levels = p.settings.bloom_levels.min(32 - w.max(h).leading_zeros());
    let chain = |p: &mut Planner, name: &str, mips: u32| {
        let image = p.graph.create_image(ImageDesc::hdr(name).scaled(1, 2).with_mips(mips));
        (0..mips).map(|mip| p.graph.subresource(&image, mip, 0)).collect::<Vec<_>>()
    };
    let mut down = chain(p, "bloom", levels);
    let mut up_chain = chain(p, "bloom up", levels.saturating_sub(1));
    p.graph
        .pass("bloom bright", PassKind::new(&BLOOM_BRIGHT), fullscreen())
        .read(&p.res.hdr, Access::Sampled)
        .write(&mut down[0], Access::ColorAttachment);
    p.graph.check_finite(&down[0]);
    for level in 1..levels as usize {
        let (before, rest) = down.split_at_mut(level);
        let kind = PassKind::with(&BLOOM_DOWN, [level as u32, 0]);
        p.graph
            .pass(format!("bloom down {level}"), kind, fullscreen())
            .read(&before[level - 1], Access::Sampled)
            .write(&mut rest[0], Access::ColorAttachment);
        p.graph.check_finite(&rest[0]);
    }
    let mut up = down.pop()?;
    for level in (0..levels.saturating_sub(1)).rev() {
        // Mip `level` of the up chain: popped from the end, as the levels count down.
        let Some(mut sum) = up_chain.pop() else { break };
        p.graph
            .pass(format!("bloom up {level}"), PassKind::with(&BLOOM_UP, [level, 0]), fullscreen())
            .read(&up, Access::Sampled)
            .read(&down[level as usize], Access::Sampled)
            .write(&mut sum, Access::ColorAttachment);
        p.graph.check_finite(&sum);
        up = sum;
    }
    Some(up)
}
