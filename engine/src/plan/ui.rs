//! The editor's UI pass and what surrounds it in the frame's graph: the upload of the UI's new
//! texels, the pass drawing the UI over the viewport image onto the window, an optional copy of
//! the window for a screenshot, and the present.

use super::{ListSpec, Planner, UiImports, UiOutput};
use crate::graph::{Access, BufferDesc, ClearValue, Format, Handle, Image, ImageDesc, PassKind};

/// What the window shows where no panel is drawn.
const WINDOW_BACKGROUND: ClearValue = ClearValue::Color([0.02, 0.02, 0.025, 1.0]);

/// Declares the UI's passes after `viewport` (the scene's output, which the UI samples). The
/// UI's textures that change this frame are imported images the upload pass writes, so the
/// graph orders the writes after earlier frames' reads and before this frame's.
pub(super) fn declare(p: &mut Planner, viewport: &Handle<Image>, ui: UiOutput) -> UiImports {
    let mut textures: Vec<Handle<Image>> = (0..ui.uploads)
        .map(|i| {
            let desc = ImageDesc::output(format!("ui texture {i}"), Format::Rgba8Srgb);
            p.graph.import_image(desc, Access::Sampled)
        })
        .collect();
    if !textures.is_empty() {
        let mut upload = p.pass("ui uploads", PassKind::UiUpload, ListSpec::None);
        for texture in &mut textures {
            upload.write(texture, Access::TransferDst);
        }
    }
    let mut window = p.graph.import_image(ImageDesc::output("window", ui.format), Access::Present);
    let mut pass = p.pass("ui", PassKind::Ui, ListSpec::None);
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
        p.pass("screenshot", PassKind::CopyToBuffer, ListSpec::None)
            .read(&window, Access::TransferSrc)
            .write(&mut shot, Access::TransferDst);
        imports.screenshot = Some(shot.id());
        p.pass("screenshot readback", PassKind::Readback, ListSpec::None)
            .read(&shot, Access::HostRead)
            .side_effect();
    }
    p.pass("present", PassKind::Present, ListSpec::None).read(&window, Access::Present).side_effect();
    imports
}
