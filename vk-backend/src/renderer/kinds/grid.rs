//! The editor's ground grid: one full-screen pass over the HDR image, before tonemapping, that
//! draws the y = 0 plane's lines behind whatever the depth buffer holds in front of them. Only
//! when the `grid` setting is on (the editor's view option; never kept with a scene).

use super::post::{prepare_post, record_post};
use super::{FramePass, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::passes::post::PostConstants;
use crate::passes::PostShader;
use crate::renderer::record::Recorder;
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{Access, ImageDesc, PassDef, PassKind};
use coal_engine::plan::{ListSpec, Planner};

/// The ground grid.
pub static GRID: PassDef = PassDef::graphics("Grid").omitted_when("the grid is off");

/// How far from the camera the grid has faded out, in multiples of the camera's height above
/// the plane (never under this many metres).
const FADE_HEIGHTS: f32 = 40.0;
const FADE_MIN: f32 = 20.0;

/// The grid, when asked for: its image replaces `p.res.hdr`.
pub(super) struct Grid;

impl FramePass for Grid {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&GRID];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        if !p.settings.grid {
            return;
        }
        let eye = p.frame.camera.eye;
        let fade = (eye.y.abs() * FADE_HEIGHTS).max(FADE_MIN);
        let mut grid = p.graph.create_image(ImageDesc::hdr("grid"));
        p.graph
            .pass("grid", PassKind::new(&GRID), ListSpec::Post([eye.x, eye.y, eye.z, fade]))
            .read(&p.res.hdr, Access::Sampled)
            .read(&p.res.depth, Access::Sampled)
            .write(&mut grid, Access::ColorAttachment);
        p.graph.check_finite(&grid);
        p.res.hdr = grid;
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        let mut prepared = prepare_post(r, f, index, PostShader::Grid, None)?;
        if prepared.constants.is_empty() {
            return Ok(prepared);
        }
        let mut constants: PostConstants = bytemuck::pod_read_unaligned(&prepared.constants);
        let inverse = f.plan.camera.0.inverse();
        // A camera whose matrix does not invert draws no grid rather than NaN lines.
        let inverse = if inverse.is_finite() { inverse } else { glam::Mat4::ZERO };
        constants.matrix = inverse.to_cols_array_2d();
        prepared.constants = bytemuck::bytes_of(&constants).to_vec();
        Ok(prepared)
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        record_post(cx, cmd, index, prepared);
    }
}
