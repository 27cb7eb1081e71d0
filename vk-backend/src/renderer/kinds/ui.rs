//! The editor's UI and what surrounds it in the frame's graph: the upload of the UI's new
//! texels (transfer, in the primary), the pass drawing the UI over the viewport image onto the
//! window (one secondary), an optional copy of the window for a screenshot, and the present.

use super::{output, transfer, FramePass, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::renderer::record::Recorder;
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{
    Access, BufferDesc, ClearValue, Format, Handle, Image, ImageDesc, PassDef, PassKind,
};
use coal_engine::plan::{ListSpec, OutputKind, Planner, UiImports, UiOutput};

/// Copies the UI's new texels into its textures.
pub static UI_UPLOAD: PassDef = PassDef::transfer("UiUpload");

/// Draws the editor's or an overlay's UI onto the window, over the viewport image.
pub static UI: PassDef = PassDef::graphics("Ui");

/// What the window shows where no panel is drawn.
const WINDOW_BACKGROUND: ClearValue = ClearValue::Color([0.02, 0.02, 0.025, 1.0]);

/// Runs [`UI_UPLOAD`] passes.
pub(super) struct UiUpload;

impl FramePass for UiUpload {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&UI_UPLOAD];
        KINDS
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, _: usize, _: &Prepared, _: &Chunk) {
        if let Some((ui, pass)) = cx.ui {
            pass.record_uploads(cmd, &ui.prepared);
        }
    }
}

/// Draws the UI's meshes over the cleared window, sampling its textures and the viewport;
/// declares every UI pass of a frame whose output is the UI's.
pub(super) struct UiDraw;

impl FramePass for UiDraw {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&UI];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        if let (OutputKind::Ui(ui), Some(viewport)) = (p.output.kind, p.res.output.take()) {
            p.res.ui = Some(declare_ui(p, &viewport, ui));
            p.res.output = Some(viewport);
        }
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, _: usize) -> VkResult<Prepared> {
        let Some(ui) = f.ui else { return Ok(Prepared::default()) };
        let sets = r.ui_sets(f.slot, ui, f.output)?;
        Ok(Prepared { pipeline: Some(ui.pipeline), sets, constants: Vec::new() })
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        if let (Some(pipeline), Some((ui, pass))) = (prepared.pipeline, cx.ui) {
            pass.record(cmd, pipeline, &ui.prepared, &prepared.sets, cx.extent(index));
        }
    }
}

/// Declares the UI's passes after `viewport` (the scene's output, which the UI samples). The
/// UI's textures that change this frame are imported images the upload pass writes, so the
/// graph orders the writes after earlier frames' reads and before this frame's.
fn declare_ui(p: &mut Planner, viewport: &Handle<Image>, ui: UiOutput) -> UiImports {
    let mut textures: Vec<Handle<Image>> = (0..ui.uploads)
        .map(|i| {
            let desc = ImageDesc::output(format!("ui texture {i}"), Format::Rgba8Srgb);
            p.graph.import_image(desc, Access::Sampled)
        })
        .collect();
    if !textures.is_empty() {
        let mut upload = p.graph.pass("ui uploads", PassKind::new(&UI_UPLOAD), ListSpec::None);
        for texture in &mut textures {
            upload.write(texture, Access::TransferDst);
        }
    }
    let mut window = p.graph.import_image(ImageDesc::output("window", ui.format), Access::Present);
    let mut pass = p.graph.pass("ui", PassKind::new(&UI), ListSpec::None);
    pass.read(viewport, Access::Sampled);
    for texture in &textures {
        pass.read(texture, Access::Sampled);
    }
    pass.write_clear(&mut window, Access::ColorAttachment, WINDOW_BACKGROUND);
    let mut imports = UiImports {
        window: window.id(),
        textures: textures.iter().map(|t| t.id()).collect(),
        screenshot: None,
    };
    if ui.screenshot {
        // The size is the backend's to know (the window's); the graph only orders the copy.
        let mut shot = p.graph.import_buffer(BufferDesc::new("screenshot", 0), Access::HostRead);
        p.graph
            .pass("screenshot", PassKind::new(&transfer::COPY_TO_BUFFER), ListSpec::None)
            .read(&window, Access::TransferSrc)
            .write(&mut shot, Access::TransferDst);
        imports.screenshot = Some(shot.id());
        p.graph
            .pass("screenshot readback", PassKind::new(&output::READBACK), ListSpec::None)
            .read(&shot, Access::HostRead)
            .side_effect();
    }
    p.graph
        .pass("present", PassKind::new(&output::PRESENT), ListSpec::None)
        .read(&window, Access::Present)
        .side_effect();
    imports
}
