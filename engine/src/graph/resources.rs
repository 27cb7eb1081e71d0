//! What a pass can touch: typed resource handles, image and buffer descriptions, and accesses.

use serde::Serialize;
use std::fmt;
use std::marker::PhantomData;

/// Marker type: a [`Handle<Image>`] names an image (texture, attachment, swapchain image).
#[derive(Debug)]
pub struct Image;

/// Marker type: a [`Handle<Buffer>`] names a buffer (readback target, histogram, ...).
#[derive(Debug)]
pub struct Buffer;

/// Index of a resource in its [`RenderGraph`](super::RenderGraph); images and buffers share one
/// index space, so an id alone is unambiguous within a graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct ResourceId(pub u32);

/// A typed reference to one version of a graph resource.
///
/// Not `Clone` or `Copy` (as in kajiya-rg): [`PassBuilder::write`](super::PassBuilder::write) takes
/// `&mut Handle` and bumps its version, so the borrow checker sees the dataflow and a later reader
/// through the same handle always sees the latest write.
pub struct Handle<T> {
    pub(super) id: ResourceId,
    pub(super) version: u32,
    /// Which graph made it, so a handle from another graph is an error and not a silent alias.
    pub(super) graph: u32,
    _marker: PhantomData<fn() -> T>,
}

impl<T> Handle<T> {
    pub(super) fn new(id: ResourceId, graph: u32) -> Self {
        Self { id, version: 0, graph, _marker: PhantomData }
    }

    /// The resource this handle names.
    pub fn id(&self) -> ResourceId {
        self.id
    }

    /// How many writes this handle has seen: 0 is the contents the resource was created or
    /// imported with.
    pub fn version(&self) -> u32 {
        self.version
    }

    /// A second handle to the same version. Test-only: it is the one way to hold a stale
    /// handle, which the public API cannot produce but `compile` still guards against.
    #[cfg(test)]
    pub(super) fn duplicate(&self) -> Self {
        Self { id: self.id, version: self.version, graph: self.graph, _marker: PhantomData }
    }
}

impl<T> fmt::Debug for Handle<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Handle({}v{})", self.id.0, self.version)
    }
}

/// Texel format of an image; only the formats the renderer's passes use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Format {
    /// 8-bit RGBA, sRGB-encoded (albedo, the final LDR image).
    Rgba8Srgb,
    /// 8-bit RGBA, linear (normals packed, UI).
    Rgba8Unorm,
    /// 8-bit BGRA, sRGB-encoded (the usual swapchain format).
    Bgra8Srgb,
    /// 16-bit float RGBA (HDR colour, bloom chain).
    Rgba16Float,
    /// 32-bit float RGBA (reference renders, readback for comparison).
    Rgba32Float,
    /// One 32-bit float channel.
    R32Float,
    /// Two 16-bit float channels (packed normals, motion).
    Rg16Float,
    /// 32-bit float depth (reversed-Z depth buffers and shadow maps).
    Depth32Float,
}

impl Format {
    /// Whether this is a depth format (used as a depth attachment, not a colour attachment).
    pub fn is_depth(self) -> bool {
        matches!(self, Format::Depth32Float)
    }
}

/// Size of an image, declared relative to the frame's output (Granite's "relative to the
/// swapchain") so the same graph serves any window or headless target size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum ImageSize {
    /// Exactly the output size.
    Output,
    /// The output size times `num / den` (e.g. 1/2 for the first bloom level).
    OutputScaled {
        /// Numerator of the scale.
        num: u32,
        /// Denominator of the scale; 0 is read as 1.
        den: u32,
    },
    /// A size that does not follow the output (shadow maps, lookup tables).
    Fixed {
        /// Width in texels.
        width: u32,
        /// Height in texels.
        height: u32,
    },
}

impl ImageSize {
    /// The size in texels for an output of `output` (width, height). Never 0 in either axis: a
    /// minimised window or a deep bloom level still gets a 1x1 image, because Vulkan rejects 0.
    pub fn resolve(&self, output: (u32, u32)) -> (u32, u32) {
        let scale = |v: u32, num: u32, den: u32| {
            let scaled = u64::from(v) * u64::from(num) / u64::from(den.max(1));
            u32::try_from(scaled).unwrap_or(u32::MAX)
        };
        let (w, h) = match *self {
            ImageSize::Output => output,
            ImageSize::OutputScaled { num, den } => (scale(output.0, num, den), scale(output.1, num, den)),
            ImageSize::Fixed { width, height } => (width, height),
        };
        (w.max(1), h.max(1))
    }
}

/// Description of a graph image; hashable so an executor can key its transient-image cache on it.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct ImageDesc {
    /// Debug name: shown in the printed graph, its JSON, and the Vulkan object name.
    pub name: String,
    /// Size, relative to the output or fixed.
    pub size: ImageSize,
    /// Texel format.
    pub format: Format,
    /// Array layers (6 for a cube map); the graph raises 0 to 1.
    pub layers: u32,
    /// Mip levels; the graph raises 0 to 1.
    pub mips: u32,
}

impl ImageDesc {
    /// A single-layer, single-mip image.
    pub fn new(name: impl Into<String>, size: ImageSize, format: Format) -> Self {
        Self { name: name.into(), size, format, layers: 1, mips: 1 }
    }

    /// An output-sized image.
    pub fn output(name: impl Into<String>, format: Format) -> Self {
        Self::new(name, ImageSize::Output, format)
    }

    /// A fixed-size image.
    pub fn fixed(name: impl Into<String>, width: u32, height: u32, format: Format) -> Self {
        Self::new(name, ImageSize::Fixed { width, height }, format)
    }

    /// Preset: an output-sized HDR colour target (lighting, forward, bloom input).
    pub fn hdr(name: impl Into<String>) -> Self {
        Self::output(name, Format::Rgba16Float)
    }

    /// Preset: an output-sized depth buffer.
    pub fn depth(name: impl Into<String>) -> Self {
        Self::output(name, Format::Depth32Float)
    }

    /// Preset: a square depth-only shadow map of `resolution` texels a side.
    pub fn shadow_map(name: impl Into<String>, resolution: u32) -> Self {
        Self::fixed(name, resolution, resolution, Format::Depth32Float)
    }

    /// The same description with another size.
    pub fn with_size(mut self, size: ImageSize) -> Self {
        self.size = size;
        self
    }

    /// The same description scaled from the output by `num / den`.
    pub fn scaled(self, num: u32, den: u32) -> Self {
        self.with_size(ImageSize::OutputScaled { num, den })
    }

    /// The same description with another format.
    pub fn with_format(mut self, format: Format) -> Self {
        self.format = format;
        self
    }

    /// The same description with `layers` array layers (at least 1).
    pub fn with_layers(mut self, layers: u32) -> Self {
        self.layers = layers.max(1);
        self
    }

    /// The same description with `mips` mip levels (at least 1).
    pub fn with_mips(mut self, mips: u32) -> Self {
        self.mips = mips.max(1);
        self
    }
}

/// One mip level and array layer of a graph image, used through its own handle (the bloom chain
/// renders each level into a mip of one image).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct Subresource {
    /// The image it belongs to.
    pub image: ResourceId,
    /// Mip level.
    pub mip: u32,
    /// Array layer.
    pub layer: u32,
}

impl ImageSize {
    /// The size of mip `level` of an image of this size (halved per level, rounding down, as
    /// Vulkan sizes mips; [`ImageSize::resolve`] keeps it at least 1).
    pub fn mip(self, level: u32) -> ImageSize {
        let shift = level.min(31);
        match self {
            ImageSize::Output => ImageSize::OutputScaled { num: 1, den: 1 << shift },
            ImageSize::OutputScaled { num, den } => {
                ImageSize::OutputScaled { num, den: den.max(1).saturating_mul(1 << shift) }
            }
            ImageSize::Fixed { width, height } => {
                ImageSize::Fixed { width: width >> shift, height: height >> shift }
            }
        }
    }
}

/// Description of a graph buffer.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct BufferDesc {
    /// Debug name, as for images.
    pub name: String,
    /// Size in bytes.
    pub size: u64,
}

impl BufferDesc {
    /// A buffer of `size` bytes.
    pub fn new(name: impl Into<String>, size: u64) -> Self {
        Self { name: name.into(), size }
    }
}

/// The value a pass clears an attachment to when it is the attachment's first writer.
///
/// Compared by bits, so a NaN clear equals itself and the type can be `Eq`.
#[derive(Clone, Copy, Debug, Serialize)]
pub enum ClearValue {
    /// Linear RGBA for a colour attachment.
    Color([f32; 4]),
    /// Depth for a depth attachment.
    Depth(f32),
}

impl PartialEq for ClearValue {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (ClearValue::Color(a), ClearValue::Color(b)) => a.map(f32::to_bits) == b.map(f32::to_bits),
            (ClearValue::Depth(a), ClearValue::Depth(b)) => a.to_bits() == b.to_bits(),
            _ => false,
        }
    }
}

impl Eq for ClearValue {}

impl fmt::Display for ClearValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClearValue::Color([r, g, b, a]) => write!(f, "clear({r}, {g}, {b}, {a})"),
            ClearValue::Depth(d) => write!(f, "clear({d})"),
        }
    }
}

/// What an attachment holds when its pass begins, derived by the graph: cleared (the pass
/// declared a clear and is the first writer), loaded (an earlier pass wrote it, or it was
/// imported with contents), or undefined (nothing before matters: the pass covers it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum LoadOp {
    /// Cleared to the value.
    Clear(ClearValue),
    /// The previous contents are kept.
    Load,
    /// The previous contents are undefined.
    DontCare,
}

/// Whether an attachment's contents survive its pass: only if a later pass, or the outside
/// (an imported resource: swapchain, readback, history), reads them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum StoreOp {
    /// Written back to memory.
    Store,
    /// May be discarded.
    DontCare,
}

impl fmt::Display for LoadOp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadOp::Clear(value) => value.fmt(f),
            LoadOp::Load => f.write_str("load"),
            LoadOp::DontCare => f.write_str("dont-care"),
        }
    }
}

impl fmt::Display for StoreOp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            StoreOp::Store => "store",
            StoreOp::DontCare => "dont-care",
        })
    }
}

/// Which part of the device a pass runs on: what its reads wait in and its writes come from,
/// so a barrier names the narrowest pipeline stages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum PassType {
    /// Draws: vertex, fragment and attachment stages.
    Graphics,
    /// Dispatches: the compute shader stage.
    Compute,
    /// Copies, blits and clears.
    Transfer,
}

impl fmt::Display for PassType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// How a pass uses a resource; the executor maps each to a layout, stages and access masks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Access {
    /// Rendered to as a colour attachment.
    ColorAttachment,
    /// Rendered to as a depth attachment (depth test and write).
    DepthAttachment,
    /// A depth image read in a shader with a compare sampler (shadow maps).
    DepthSampled,
    /// Read in a shader through a sampler (or, for buffers, any shader read).
    Sampled,
    /// Source of a copy or blit.
    TransferSrc,
    /// Destination of a copy, blit or clear.
    TransferDst,
    /// Handed to the presentation engine.
    Present,
    /// Read by the CPU after the frame (readback).
    HostRead,
    /// Read in a shader as a storage image or storage buffer.
    StorageRead,
    /// Written (and possibly read) in a shader as a storage image or storage buffer.
    StorageWrite,
    /// A buffer read as a uniform buffer.
    Uniform,
    /// A buffer read as indirect draw or dispatch arguments.
    Indirect,
    /// A buffer read as vertex attributes or indices by the draws of every later pass (a mesh
    /// just uploaded).
    VertexInput,
}

impl Access {
    /// Whether this access changes the contents of the resource.
    pub fn is_write(self) -> bool {
        matches!(
            self,
            Access::ColorAttachment | Access::DepthAttachment | Access::TransferDst | Access::StorageWrite
        )
    }

    /// Whether the access only makes sense on a buffer.
    pub(super) fn is_buffer_only(self) -> bool {
        matches!(self, Access::Uniform | Access::Indirect | Access::VertexInput)
    }

    /// Whether the access only makes sense on an image (buffers have no layout or attachments).
    pub(super) fn is_image_only(self) -> bool {
        matches!(
            self,
            Access::ColorAttachment | Access::DepthAttachment | Access::DepthSampled | Access::Present
        )
    }
}

impl fmt::Display for Access {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}
