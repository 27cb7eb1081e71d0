//! The scene's uploads, first in the frame: a transfer pass copying the batch of meshes and
//! textures the frame takes into their buffers and images (mips blitted in the same pass), then
//! a pass of barriers only that hands them to the draws. The passes exist only in frames that
//! upload.

use super::{FramePass, Prepared};
use crate::renderer::record::Recorder;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{Access, BufferDesc, Format, ImageDesc, PassDef, PassKind};
use coal_engine::plan::{ListSpec, Planner, UploadResources};

/// Copies vertices, indices and texels from the staging ring into the frame's new meshes and
/// textures, and blits the textures' mips.
pub static SCENE_UPLOAD: PassDef = PassDef::transfer("SceneUpload");

/// Leaves the uploaded meshes and textures readable by every later pass (barriers only).
pub static SCENE_RESIDENT: PassDef = PassDef::graphics("SceneResident");

/// Declares and records [`SCENE_UPLOAD`] and [`SCENE_RESIDENT`].
pub(super) struct SceneUploads;

impl FramePass for SceneUploads {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&SCENE_UPLOAD, &SCENE_RESIDENT];
        KINDS
    }

    /// The buffers and images are imported (they outlive the frame). The passes that draw with
    /// them bind them outside the graph (mesh binds, material sets): so the second pass,
    /// declared right after the upload and before every drawing pass, reads them all (vertex
    /// input, sampled), and the graph's barriers there make the copies visible to every draw
    /// after it.
    fn declare(&self, p: &mut Planner) {
        let uploads = p.output.uploads;
        if uploads.is_empty() {
            return;
        }
        let mut meshes: Vec<_> = (0..uploads.meshes)
            .map(|i| {
                ["vertices", "indices"].map(|what| {
                    let desc = BufferDesc::new(format!("scene mesh {i} {what}"), 0);
                    p.graph.import_buffer(desc, Access::VertexInput)
                })
            })
            .collect();
        let mut textures: Vec<_> = (0..uploads.textures)
            .map(|i| {
                let desc = ImageDesc::output(format!("scene texture {i}"), Format::Rgba8Srgb);
                p.graph.import_image(desc, Access::Sampled)
            })
            .collect();
        let mut upload = p.graph.pass("scene uploads", PassKind::new(&SCENE_UPLOAD), ListSpec::None);
        for buffer in meshes.iter_mut().flatten() {
            upload.write(buffer, Access::TransferDst);
        }
        for texture in &mut textures {
            upload.write(texture, Access::TransferDst);
        }
        let mut resident = p.graph.pass("scene resident", PassKind::new(&SCENE_RESIDENT), ListSpec::None);
        for buffer in meshes.iter().flatten() {
            resident.read(buffer, Access::VertexInput);
        }
        for texture in &textures {
            resident.read(texture, Access::Sampled);
        }
        resident.side_effect();
        p.res.uploads = UploadResources {
            meshes: meshes.iter().map(|[v, i]| [v.id(), i.id()]).collect(),
            textures: textures.iter().map(|t| t.id()).collect(),
        };
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, _: &Prepared, _: &Chunk) {
        if cx.plan.graph.passes[index].kind.is(&SCENE_UPLOAD) {
            crate::streaming::record(cx.device, cmd, cx.uploads);
        }
    }
}
