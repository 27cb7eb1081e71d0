//! Building a frame's graph: resources are created or imported, passes declare what they touch.
//!
//! Misuse found while declaring (a read of nothing, a stale handle, an attachment of the wrong
//! format) is recorded, not panicked on, and returned by [`RenderGraph::compile`], because the
//! builder methods chain and return `&mut Self`.

use super::error::GraphError;
use super::kind::PassKind;
use super::resources::{
    Access, BufferDesc, ClearValue, Handle, ImageDesc, PassType, ResourceId, Subresource,
};
use serde::Serialize;
use std::sync::atomic::{AtomicU32, Ordering};

/// Index of a pass in declaration order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct PassId(pub u32);

/// An image or a buffer, as the graph stores it.
#[derive(Clone, Debug)]
pub(super) enum ResourceDesc {
    Image(ImageDesc),
    Buffer(BufferDesc),
}

impl ResourceDesc {
    pub(super) fn name(&self) -> &str {
        match self {
            ResourceDesc::Image(d) => &d.name,
            ResourceDesc::Buffer(d) => &d.name,
        }
    }
}

/// A resource and its version history.
#[derive(Debug)]
pub(super) struct ResourceEntry {
    pub(super) desc: ResourceDesc,
    /// `Some(initial access)` for imported resources, whose version 0 comes from outside.
    pub(super) imported: Option<Access>,
    /// `producers[v - 1]` is the pass that produced version `v`.
    pub(super) producers: Vec<usize>,
    /// For a subresource handle: which mip and layer of which image it is.
    pub(super) view_of: Option<Subresource>,
    /// For an image: whether subresource handles of it exist (then only those may be used).
    pub(super) has_views: bool,
    /// For the current half of a history image: its previous half (see
    /// [`RenderGraph::history_image`]).
    pub(super) history_of: Option<ResourceId>,
}

/// One pass's use of one resource; a read and a write with the same access merge into one use
/// (a blend or a depth test reads and writes the same attachment).
#[derive(Clone, Debug)]
pub(super) struct Use {
    pub(super) resource: ResourceId,
    pub(super) access: Access,
    /// The version read, if the pass reads.
    pub(super) read: Option<u32>,
    /// The version first written over and the version produced, if the pass writes.
    pub(super) write: Option<(u32, u32)>,
    /// The clear the pass asked for, applied only if it is the first writer (or clears its
    /// render area only: [`PassBuilder::render_area`]).
    pub(super) clear: Option<ClearValue>,
}

/// A declared pass.
#[derive(Debug)]
pub(super) struct PassDecl {
    pub(super) name: String,
    pub(super) kind: PassKind,
    pub(super) pass_type: PassType,
    pub(super) side_effect: bool,
    pub(super) uses: Vec<Use>,
    /// See [`PassBuilder::render_area`].
    pub(super) render_area: Option<[u32; 4]>,
}

/// The two halves of a history image ([`RenderGraph::history_image`]).
#[derive(Debug)]
pub struct History {
    /// Last frame's contents: read it.
    pub previous: Handle<super::Image>,
    /// This frame's contents, for the next frame: write it.
    pub current: Handle<super::Image>,
}

/// Gives each graph an identity so a handle from another graph is caught, not aliased.
static NEXT_GRAPH_ID: AtomicU32 = AtomicU32::new(0);

/// One frame's passes and resources, built declaratively and then [compiled](Self::compile).
///
/// # Panics
/// Declaring more than `u32::MAX` resources or passes panics: that is a runaway loop in the
/// caller, not a frame.
#[derive(Debug)]
pub struct RenderGraph {
    pub(super) id: u32,
    pub(super) resources: Vec<ResourceEntry>,
    pub(super) passes: Vec<PassDecl>,
    /// Misuse found while declaring, in declaration order; `compile` reports the first.
    pub(super) errors: Vec<GraphError>,
    /// Passes the planner decided against, with its reason (see [`RenderGraph::omit`]).
    pub(super) omitted: Vec<super::CulledPass>,
}

impl Default for RenderGraph {
    fn default() -> Self {
        Self::new()
    }
}

impl RenderGraph {
    /// An empty graph.
    pub fn new() -> Self {
        Self {
            id: NEXT_GRAPH_ID.fetch_add(1, Ordering::Relaxed),
            resources: Vec::new(),
            passes: Vec::new(),
            errors: Vec::new(),
            omitted: Vec::new(),
        }
    }

    fn add_resource<T>(&mut self, desc: ResourceDesc, imported: Option<Access>) -> Handle<T> {
        let id = ResourceId(u32::try_from(self.resources.len()).unwrap_or_else(|_| too_many("resources")));
        self.resources.push(ResourceEntry {
            desc,
            imported,
            producers: Vec::new(),
            view_of: None,
            has_views: false,
            history_of: None,
        });
        Handle::new(id, self.id)
    }

    /// A transient image: the graph owns it for this frame and its contents are undefined until a
    /// pass writes it.
    pub fn create_image(&mut self, desc: ImageDesc) -> Handle<super::Image> {
        self.add_resource(ResourceDesc::Image(normalized(desc)), None)
    }

    /// An image that lives across frames, as two halves: `previous`, what the last frame wrote
    /// (read it), and `current`, what this frame writes for the next one. Both are imported: the
    /// executor keeps two images and swaps them every frame, so a temporal effect reads one while
    /// writing the other. A pass that writes `current` is never culled (the next frame reads it).
    /// `written_as` is how `current` is written, so the first read of `previous` waits for that
    /// write (made last frame).
    pub fn history_image(&mut self, desc: ImageDesc, written_as: Access) -> History {
        let name = desc.name.clone();
        let half = |suffix: &str| ImageDesc { name: format!("{name} ({suffix})"), ..desc.clone() };
        let previous = self.import_image(half("previous"), written_as);
        let current = self.import_image(half("current"), Access::Sampled);
        self.resources[current.id().0 as usize].history_of = Some(previous.id());
        History { previous, current }
    }

    /// An external image (swapchain image, readback target) whose contents and layout come in
    /// from outside, last used as `initial`; reading it before any write is allowed.
    pub fn import_image(&mut self, desc: ImageDesc, initial: Access) -> Handle<super::Image> {
        self.add_resource(ResourceDesc::Image(normalized(desc)), Some(initial))
    }

    /// A handle to mip `mip`, layer `layer` of `image`, with its own versions: passes read and
    /// write single mips (a downsampling chain in one image) and each gets its own barriers.
    /// Once an image has subresource handles, only they may be used. A level or layer past the
    /// image's, or an imported image, is an error reported by `compile`.
    pub fn subresource(
        &mut self,
        image: &Handle<super::Image>,
        mip: u32,
        layer: u32,
    ) -> Handle<super::Image> {
        let Some(parent) = self.resources.get(image.id.0 as usize).filter(|_| image.graph == self.id) else {
            self.errors.push(GraphError::ForeignHandle { pass: "(subresource)".into(), resource: image.id });
            return Handle::new(image.id, self.id);
        };
        let ResourceDesc::Image(desc) = &parent.desc else {
            let reason = "buffers have no mips or layers".into();
            let resource = parent.desc.name().to_owned();
            self.errors.push(GraphError::InvalidAccess {
                pass: "(subresource)".into(),
                resource,
                access: Access::Sampled,
                reason,
            });
            return Handle::new(image.id, self.id);
        };
        let out_of_range = mip >= desc.mips || layer >= desc.layers;
        if out_of_range || parent.imported.is_some() {
            let reason = if out_of_range {
                format!(
                    "mip {mip}, layer {layer} of an image with {} mips and {} layers",
                    desc.mips, desc.layers
                )
            } else {
                "only transient images have subresource handles".into()
            };
            let resource = desc.name.clone();
            self.errors.push(GraphError::InvalidAccess {
                pass: "(subresource)".into(),
                resource,
                access: Access::Sampled,
                reason,
            });
        }
        let view = ImageDesc {
            name: format!("{} mip {mip}", desc.name),
            size: desc.size.mip(mip),
            mips: 1,
            layers: 1,
            ..desc.clone()
        };
        self.resources[image.id.0 as usize].has_views = true;
        let handle = self.add_resource(ResourceDesc::Image(view), None);
        self.resources[handle.id.0 as usize].view_of = Some(Subresource { image: image.id, mip, layer });
        handle
    }

    /// A transient buffer, undefined until written.
    pub fn create_buffer(&mut self, desc: BufferDesc) -> Handle<super::Buffer> {
        self.add_resource(ResourceDesc::Buffer(desc), None)
    }

    /// An external buffer (e.g. a host-visible readback buffer) last used as `initial`.
    pub fn import_buffer(&mut self, desc: BufferDesc, initial: Access) -> Handle<super::Buffer> {
        self.add_resource(ResourceDesc::Buffer(desc), Some(initial))
    }

    /// Records a pass the planner leaves out of this frame, and why (the reason depends on the
    /// scene, unlike the kind's `omitted`): the compiled graph lists it with the culled passes.
    pub fn omit(&mut self, name: impl Into<String>, kind: PassKind, reason: impl Into<String>) {
        self.omitted.push(super::CulledPass { name: name.into(), kind, reason: reason.into() });
    }

    /// Declares a pass; its reads and writes are given through the returned builder.
    pub fn add_pass(&mut self, name: impl Into<String>, kind: PassKind) -> PassBuilder<'_> {
        let pass = self.passes.len();
        if u32::try_from(pass).is_err() {
            too_many("passes");
        }
        let pass_type = kind.default_type();
        self.passes.push(PassDecl {
            name: name.into(),
            kind,
            pass_type,
            side_effect: false,
            uses: Vec::new(),
            render_area: None,
        });
        PassBuilder { graph: self, pass }
    }
}

/// More than `u32::MAX` resources or passes in one frame is a bug in the caller, not a state.
#[cold]
#[inline(never)]
fn too_many(what: &str) -> ! {
    panic!("render graph: more than u32::MAX {what} in one frame")
}

/// Layers and mips of 0 would be rejected by Vulkan; one is what such a description means.
fn normalized(desc: ImageDesc) -> ImageDesc {
    ImageDesc { layers: desc.layers.max(1), mips: desc.mips.max(1), ..desc }
}

/// Declares one pass's resource uses; obtained from [`RenderGraph::add_pass`].
#[derive(Debug)]
pub struct PassBuilder<'a> {
    graph: &'a mut RenderGraph,
    pass: usize,
}

impl PassBuilder<'_> {
    /// This pass's id (its declaration index).
    pub fn id(&self) -> PassId {
        // add_pass checked that the index fits.
        PassId(self.pass as u32)
    }

    /// Reads the version `handle` currently names with `access`. The pass will run after the
    /// pass that produced that version, and keeps it alive through culling.
    pub fn read<T>(&mut self, handle: &Handle<T>, access: Access) -> &mut Self {
        let Some(found) = self.check(handle, access) else { return self };
        if handle.version == 0 && !found.imported {
            self.fail(|pass| GraphError::ReadBeforeWrite { pass, resource: found.name });
            return self;
        }
        self.merge(handle, access, |u| {
            u.read = Some(u.read.map_or(handle.version, |v| v.min(handle.version)))
        });
        self
    }

    /// Writes `handle`'s resource with `access` and bumps the handle's version, so later reads
    /// through it see this pass's output. The write keeps the previous contents (load, blend), so
    /// the pass that produced them is kept and ordered before this one.
    pub fn write<T>(&mut self, handle: &mut Handle<T>, access: Access) -> &mut Self {
        let Some(found) = self.check(handle, access) else { return self };
        if !access.is_write() {
            let reason =
                "write() needs a write access (ColorAttachment, DepthAttachment, TransferDst, StorageWrite)"
                    .into();
            self.fail(|pass| GraphError::InvalidAccess { pass, resource: found.name, access, reason });
            return self;
        }
        if handle.version != found.current {
            self.fail(|pass| GraphError::StaleWrite { pass, resource: found.name });
            return self;
        }
        let produced = found.current + 1;
        if !self.merge(handle, access, |u| u.write = Some((u.write.map_or(found.current, |w| w.0), produced)))
        {
            return self;
        }
        self.graph.resources[handle.id.0 as usize].producers.push(self.pass);
        handle.version = produced;
        self
    }

    /// [`write`](Self::write) an attachment, asking for it to be cleared to `value` first. The
    /// graph clears it only if this pass is its first writer this frame; after an earlier
    /// writer the pass loads what that pass left (see [`LoadOp`](super::LoadOp)), unless it
    /// has a [render area](Self::render_area), which it clears.
    pub fn write_clear<T>(&mut self, handle: &mut Handle<T>, access: Access, value: ClearValue) -> &mut Self {
        let before = handle.version;
        self.write(handle, access);
        if handle.version != before {
            let uses = &mut self.graph.passes[self.pass].uses;
            if let Some(u) = uses.iter_mut().find(|u| u.resource == handle.id) {
                u.clear = Some(value);
            }
        }
        self
    }

    /// Confines this pass's rendering to `x, y, width, height` texels of its attachments. Its
    /// clears then clear only that area, so it clears what it asked to even after an earlier
    /// writer (regions of a shadow atlas, each pass its own): the rest of the image keeps what
    /// the earlier passes wrote, and a pass never pays for texels it does not touch.
    pub fn render_area(&mut self, area: [u32; 4]) -> &mut Self {
        self.graph.passes[self.pass].render_area = Some(area);
        self
    }

    /// Runs this pass as `pass_type` (a compute dispatch, a transfer) instead of its kind's
    /// default, so its barriers wait in and signal from that part of the device.
    pub fn on(&mut self, pass_type: PassType) -> &mut Self {
        self.graph.passes[self.pass].pass_type = pass_type;
        self
    }

    /// Keeps this pass even if nothing reads its outputs (present, readback, timestamps): culling
    /// walks back from these passes, as Granite walks back from the final output.
    pub fn side_effect(&mut self) -> &mut Self {
        self.graph.passes[self.pass].side_effect = true;
        self
    }

    fn pass_name(&self) -> String {
        self.graph.passes[self.pass].name.clone()
    }

    fn fail(&mut self, error: impl FnOnce(String) -> GraphError) {
        let error = error(self.pass_name());
        self.graph.errors.push(error);
    }

    /// The handle's resource if it is this graph's and `access` fits it; records the error if not.
    fn check<T>(&mut self, handle: &Handle<T>, access: Access) -> Option<Found> {
        let Some(entry) =
            self.graph.resources.get(handle.id.0 as usize).filter(|_| handle.graph == self.graph.id)
        else {
            let resource = handle.id;
            self.fail(|pass| GraphError::ForeignHandle { pass, resource });
            return None;
        };
        if entry.has_views {
            let reason = "the image is used through its subresource handles".into();
            let resource = entry.desc.name().to_owned();
            self.fail(|pass| GraphError::InvalidAccess { pass, resource, access, reason });
            return None;
        }
        let found = Found {
            name: entry.desc.name().to_owned(),
            imported: entry.imported.is_some(),
            current: entry.producers.len() as u32,
        };
        if access.is_buffer_only() && matches!(entry.desc, ResourceDesc::Image(_)) {
            let reason = "only buffers are read as uniforms or indirect arguments".into();
            self.fail(|pass| GraphError::InvalidAccess { pass, resource: found.name, access, reason });
            return None;
        }
        let mismatch = match &entry.desc {
            ResourceDesc::Buffer(_) => access.is_image_only().then_some(None),
            ResourceDesc::Image(desc) => {
                let wants_depth = matches!(access, Access::DepthAttachment | Access::DepthSampled);
                let wants_colour = access == Access::ColorAttachment;
                ((wants_depth && !desc.format.is_depth()) || (wants_colour && desc.format.is_depth()))
                    .then_some(Some(desc.format))
            }
        };
        match mismatch {
            None => Some(found),
            Some(Some(format)) => {
                self.fail(|pass| GraphError::FormatMismatch { pass, resource: found.name, access, format });
                None
            }
            Some(None) => {
                let reason = "buffers have no attachments or layouts".into();
                self.fail(|pass| GraphError::InvalidAccess { pass, resource: found.name, access, reason });
                None
            }
        }
    }

    /// Adds to this pass's use of the handle's resource; false (and an error) if the pass already
    /// uses it with another access, since one image cannot be in two layouts within one pass.
    fn merge<T>(&mut self, handle: &Handle<T>, access: Access, update: impl FnOnce(&mut Use)) -> bool {
        let uses = &mut self.graph.passes[self.pass].uses;
        match uses.iter().position(|u| u.resource == handle.id) {
            Some(i) if uses[i].access != access => {
                let reason = format!("this pass already uses it as {}", uses[i].access);
                let resource = self.graph.resources[handle.id.0 as usize].desc.name().to_owned();
                self.fail(|pass| GraphError::InvalidAccess { pass, resource, access, reason });
                return false;
            }
            Some(i) => update(&mut uses[i]),
            None => {
                let mut u = Use { resource: handle.id, access, read: None, write: None, clear: None };
                update(&mut u);
                uses.push(u);
            }
        }
        true
    }
}

/// What the builder needs to know of a checked handle's resource.
struct Found {
    name: String,
    imported: bool,
    /// Writes so far: the version a fresh handle names.
    current: u32,
}
