//! The render graph: a frame's passes and the resources they read and write, as data.
//!
//! A frame is built (resources created or imported, passes declaring accesses), then compiled:
//! validated, culled by walking back from the passes with side effects (Granite bakes its graph
//! from the final output the same way), ordered, and given the barriers each pass needs. A Vulkan
//! executor in `coal-vk` records the result; nothing here names a graphics API.
//!
//! Handles are typed and a write takes `&mut Handle` (as in kajiya-rg), so the dataflow is
//! visible to the borrow checker and each read sees the latest write through its handle.
//!
//! ```
//! use coal_engine::graph::{Access, Format, ImageDesc, PassDef, PassKind, RenderGraph};
//!
//! // Kinds are statics in the files that run them; these stand in for the frame's own.
//! static FORWARD: PassDef = PassDef::graphics("Forward");
//! static BLOOM: PassDef = PassDef::graphics("BloomBright");
//! static TONEMAP: PassDef = PassDef::graphics("Tonemap");
//! static PRESENT: PassDef = PassDef::graphics("Present");
//!
//! let mut graph = RenderGraph::new();
//! let mut hdr = graph.create_image(ImageDesc::hdr("hdr"));
//! let mut bloom = graph.create_image(ImageDesc::hdr("bloom").scaled(1, 2));
//! let mut swapchain = graph.import_image(ImageDesc::output("swapchain", Format::Bgra8Srgb), Access::Present);
//! graph.add_pass("forward", PassKind::new(&FORWARD)).write(&mut hdr, Access::ColorAttachment);
//! // Nothing reads the bloom image, so this pass is culled.
//! graph.add_pass("bloom", PassKind::new(&BLOOM)).read(&hdr, Access::Sampled).write(&mut bloom, Access::ColorAttachment);
//! graph.add_pass("tonemap", PassKind::new(&TONEMAP)).read(&hdr, Access::Sampled).write(&mut swapchain, Access::ColorAttachment);
//! graph.add_pass("present", PassKind::new(&PRESENT)).read(&swapchain, Access::Present).side_effect();
//!
//! let frame = graph.compile().unwrap();
//! assert_eq!(frame.pass_names(), ["forward", "tonemap", "present"]);
//! assert_eq!(frame.culled[0].reason, "nothing reads its outputs");
//! ```

pub mod alias;
#[cfg(test)]
mod alias_tests;
mod builder;
mod compile;
mod error;
mod kind;
#[cfg(test)]
mod ops_tests;
mod print;
mod resources;
#[cfg(test)]
mod tests;

pub use builder::{History, PassBuilder, PassId, RenderGraph};
pub use compile::{Attachment, Barrier, CompiledGraph, CompiledPass, CulledPass, HistoryPair, PriorUse};
pub use error::GraphError;
pub use kind::{PassDef, PassKind};
pub use resources::{
    Access, Buffer, BufferDesc, ClearValue, Format, Handle, Image, ImageDesc, ImageSize, LoadOp, PassType,
    ResourceId, StoreOp,
};
