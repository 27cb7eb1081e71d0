//! Grayscale: one full-screen pass that replaces the HDR image with its luminance, when the
//! settings ask for it. The smallest complete pass: a kind, what it declares, and how it
//! records (on the post-processing shaders).

use super::post::{prepare_post, record_post};
use super::{FramePass, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::passes::PostShader;
use crate::renderer::record::Recorder;
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{Access, ImageDesc, PassDef, PassKind};
use coal_engine::plan::{ListSpec, Planner};

/// The grayscale effect.
pub static GRAYSCALE: PassDef = PassDef::graphics("Grayscale").omitted_when("grayscale is off");

/// Grayscale, when asked for: its image replaces `p.res.hdr`.
pub(super) struct Grayscale;

impl FramePass for Grayscale {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&GRAYSCALE];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        if !p.settings.grayscale {
            return;
        }
        let mut grey = p.graph.create_image(ImageDesc::hdr("grayscale"));
        p.graph
            .pass("grayscale", PassKind::new(&GRAYSCALE), ListSpec::Post([0.0; 4]))
            .read(&p.res.hdr, Access::Sampled)
            .write(&mut grey, Access::ColorAttachment);
        p.graph.check_finite(&grey);
        p.res.hdr = grey;
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        prepare_post(r, f, index, PostShader::Grayscale, None)
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        record_post(cx, cmd, index, prepared);
    }
}
