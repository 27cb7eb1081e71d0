//! The scene's texture uploads, first in the frame: a transfer pass copying the batch of
//! textures the frame takes into their images (mips blitted in the same pass), then a pass of
//! barriers only that hands them to the shaders. The passes exist only in frames that upload.

use super::{FramePass, Prepared};
use crate::renderer::record::Recorder;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{Access, Format, Handle, Image, ImageDesc, PassDef, PassKind};
use coal_engine::plan::{ListSpec, Planner};

/// Copies texels from the staging ring into the frame's new textures and blits their mips.
pub static TEXTURE_UPLOAD: PassDef = PassDef::transfer("TextureUpload");

/// Leaves the uploaded textures readable by every later pass's shaders (barriers only).
pub static TEXTURES_RESIDENT: PassDef = PassDef::graphics("TexturesResident");

/// Declares and records [`TEXTURE_UPLOAD`] and [`TEXTURES_RESIDENT`].
pub(super) struct TextureUploads;

impl FramePass for TextureUploads {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&TEXTURE_UPLOAD, &TEXTURES_RESIDENT];
        KINDS
    }

    /// The textures are imported images (they outlive the frame). The passes that draw with
    /// them bind them through material sets, outside the graph: so the second pass, declared
    /// right after the upload and before every drawing pass, reads them all as sampled, and
    /// the graph's barrier there makes the copies visible to every shader after it.
    fn declare(&self, p: &mut Planner) {
        if p.output.texture_uploads == 0 {
            return;
        }
        let mut textures: Vec<Handle<Image>> = (0..p.output.texture_uploads)
            .map(|i| {
                let desc = ImageDesc::output(format!("scene texture {i}"), Format::Rgba8Srgb);
                p.graph.import_image(desc, Access::Sampled)
            })
            .collect();
        let mut upload = p.graph.pass("texture uploads", PassKind::new(&TEXTURE_UPLOAD), ListSpec::None);
        for texture in &mut textures {
            upload.write(texture, Access::TransferDst);
        }
        let mut resident =
            p.graph.pass("textures resident", PassKind::new(&TEXTURES_RESIDENT), ListSpec::None);
        for texture in &textures {
            resident.read(texture, Access::Sampled);
        }
        resident.side_effect();
        p.res.texture_uploads = textures.iter().map(|t| t.id()).collect();
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, _: &Prepared, _: &Chunk) {
        if cx.plan.graph.passes[index].kind.is(&TEXTURE_UPLOAD) {
            crate::streaming::record(cx.device, cmd, cx.uploads);
        }
    }
}
