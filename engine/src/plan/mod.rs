//! Frame planning: from a [`FrameScene`] and the [`RenderSettings`], the render graph of the
//! passes this scene calls for, and one display list per pass, built in parallel.
//!
//! Passes exist only when needed: a light gets a shadow pass only if it casts shadows, shadows
//! are on, and some caster lies inside its frustum; bloom only when it has a visible effect;
//! the output pass is a readback for headless frames and a present for windows.

mod passes;
mod shadow;
#[cfg(test)]
mod tests;
mod ui;

pub use shadow::{shadow_view, ShadowFace, ShadowView, CUBE_FACES, CUBE_GUARD_TEXELS};

use crate::display_list::{DisplayList, PipelineKey};
use crate::frame::FrameScene;
use crate::frustum::Frustum;
use crate::graph::{
    Access, Buffer, BufferDesc, ClearValue, CompiledGraph, CompiledPass, Format, GraphError, Handle, Image,
    ImageDesc, PassBuilder, PassId, PassKind, RenderGraph, ResourceId,
};
use crate::profile::Profiler;
use crate::settings::RenderSettings;
use glam::Mat4;
use rayon::prelude::*;

/// Shadow maps a frame can have: the forward shader binds this many (lavapipe cannot index
/// sampler arrays dynamically, so each is its own binding).
pub const MAX_SHADOW_MAPS: usize = 4;

/// Where the frame's final image goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// Copied back to the CPU (headless rendering).
    Readback,
    /// Presented to a window.
    Present,
    /// Sampled by the editor's UI pass (the viewport panel's image), which the frame draws
    /// onto a window and presents.
    Ui(UiOutput),
}

/// The window the editor's UI pass draws onto, and what the pass does besides drawing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UiOutput {
    /// The window image's format.
    pub format: Format,
    /// Textures the UI updates this frame (each imported as an image the upload pass writes).
    pub uploads: u32,
    /// Whether the finished window image is copied into a buffer (a screenshot).
    pub screenshot: bool,
}

/// The frame's output image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutputDesc {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Its format.
    pub format: Format,
    /// Readback or present.
    pub kind: OutputKind,
}

/// The main depth buffer's far plane: reversed Z puts it at 0.
const FAR_DEPTH: ClearValue = ClearValue::Depth(0.0);

impl FramePlan {
    /// The shadow filters the frame's maps use, bit n for filter code n (`COAL_SHADOW_FILTERS`
    /// in shaders-glsl/shadow.glsl); 0 when the frame has no shadow map.
    pub fn shadow_filters(&self) -> u32 {
        self.shadow_views.iter().fold(0, |mask, v| mask | 1 << shadow::filter_code(v.filter))
    }
}

/// A frame ready to record: the compiled graph, a display list per kept pass (same order), and
/// the shadow views the shadow passes render.
#[derive(Clone, Debug)]
pub struct FramePlan {
    /// Kept passes in order, their resources and barriers.
    pub graph: CompiledGraph,
    /// `lists[i]` belongs to `graph.passes[i]`.
    pub lists: Vec<DisplayList>,
    /// Shadow views, `shadow_views[k]` is shadow map k of the forward shader.
    pub shadow_views: Vec<ShadowView>,
    /// The graph image of each shadow map, like `shadow_views`.
    pub shadow_maps: Vec<crate::graph::ResourceId>,
    /// The settings the plan was made with.
    pub settings: RenderSettings,
    /// With `check_finite`: the buffer of NaN/infinity counters and, per counter, the image
    /// it counts (checked after its last writer).
    pub finite_checks: Option<(ResourceId, Vec<ResourceId>)>,
    /// With a UI output: the images and buffer the UI's passes import.
    pub ui: Option<UiImports>,
}

/// What the UI's passes import besides the viewport (the graph's output).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UiImports {
    /// The window image the UI pass draws onto and the present hands over.
    pub window: ResourceId,
    /// The textures the upload pass writes, one per updated texture in first-update order.
    pub textures: Vec<ResourceId>,
    /// The buffer a screenshot copies the window into.
    pub screenshot: Option<ResourceId>,
}

/// Counters a frame's finite checks can fill (one per colour image).
pub const MAX_FINITE_CHECKS: usize = 64;

/// What a pass's display list holds; built after compiling, in parallel, for kept passes only.
enum ListSpec {
    Geometry {
        pipeline: PipelineKey,
        clip: Mat4,
        materials: bool,
        casters_only: bool,
        /// Leave transparent draws to the transparent pass.
        opaque_only: bool,
    },
    /// The transparent draws, back to front from the camera.
    Transparent {
        clip: Mat4,
    },
    Fullscreen(PipelineKey),
    /// A post step with its parameters.
    Post([f32; 4]),
    None,
}

/// The graph being declared for one frame, with the display list each pass will get.
struct Planner<'a> {
    frame: &'a FrameScene,
    settings: &'a RenderSettings,
    /// Output width over height.
    aspect: f32,
    /// The output's size in pixels.
    output: (u32, u32),
    /// The camera's clip-from-world at that aspect.
    camera_clip: Mat4,
    graph: RenderGraph,
    specs: Vec<(PassId, ListSpec)>,
    /// The counters' buffer and the images checked so far, with `check_finite`.
    finite: Option<(Handle<Buffer>, Vec<ResourceId>)>,
}

impl<'a> Planner<'a> {
    fn new(frame: &'a FrameScene, settings: &'a RenderSettings, output: (u32, u32)) -> Self {
        let aspect = output.0 as f32 / output.1.max(1) as f32;
        let camera_clip = frame.camera.view_projection(aspect);
        let mut graph = RenderGraph::new();
        let finite = settings.check_finite.then(|| {
            let size = 4 * MAX_FINITE_CHECKS as u64;
            let mut counts = graph.import_buffer(BufferDesc::new("finite counts", size), Access::HostRead);
            graph
                .add_pass("clear finite counts", PassKind::ClearBuffer)
                .write(&mut counts, Access::TransferDst);
            (counts, Vec::new())
        });
        Self { frame, settings, aspect, output, camera_clip, graph, specs: Vec::new(), finite }
    }

    /// With `check_finite`, a compute pass counting `image`'s NaN and infinite texels: call it
    /// once the image's last writer is declared.
    fn check_finite(&mut self, image: &Handle<Image>) {
        let Some((counts, images)) = self.finite.as_mut() else { return };
        if images.len() == MAX_FINITE_CHECKS {
            return;
        }
        let index = images.len() as u32;
        images.push(image.id());
        let mut pass = self.graph.add_pass(format!("finite check {index}"), PassKind::FiniteCheck { index });
        self.specs.push((pass.id(), ListSpec::None));
        pass.read(image, Access::Sampled).write(counts, Access::StorageWrite);
    }

    /// Declares a pass whose display list `spec` describes (kept by pass id, not name).
    fn pass(&mut self, name: impl Into<String>, kind: PassKind, spec: ListSpec) -> PassBuilder<'_> {
        let builder = self.graph.add_pass(name, kind);
        self.specs.push((builder.id(), spec));
        builder
    }

    /// The frame's background as a colour clear.
    fn background(&self) -> ClearValue {
        ClearValue::Color(self.frame.background.extend(1.0).to_array())
    }

    /// A geometry list of the camera's view.
    fn camera_geometry(&self, opaque_only: bool) -> ListSpec {
        ListSpec::Geometry {
            pipeline: PipelineKey::Forward,
            clip: self.camera_clip,
            materials: true,
            casters_only: false,
            opaque_only,
        }
    }
}

/// Plans `frame`: declares the passes the scene calls for, compiles (culling what nothing needs),
/// and builds the kept passes' display lists in parallel.
pub fn plan_frame(
    frame: &FrameScene,
    settings: &RenderSettings,
    output: OutputDesc,
) -> Result<FramePlan, GraphError> {
    plan_frame_profiled(frame, settings, output, &Profiler::new())
}

/// [`plan_frame`], with a span for building the graph and one per display list in `profiler`.
///
/// The passes, in the order they are declared: shadow maps, the opaque scene (forward, or the
/// G-buffer and lighting), the sky, transparent draws, bloom, blur and grayscale, tonemapping
/// into the output, and the output's consumer (readback, present, or the editor's UI).
pub fn plan_frame_profiled(
    frame: &FrameScene,
    settings: &RenderSettings,
    output: OutputDesc,
    profiler: &Profiler,
) -> Result<FramePlan, GraphError> {
    let graph_span = profiler.span("plan graph");
    let mut p = Planner::new(frame, settings, (output.width, output.height));
    let (shadow_views, shadow_maps) = shadow::declare(&mut p);
    let mut hdr = p.graph.create_image(ImageDesc::hdr("hdr colour"));
    let mut depth = p.graph.create_image(ImageDesc::depth("depth"));
    passes::opaque(&mut p, &shadow_maps, &mut hdr, &mut depth);
    passes::sky(&mut p, &depth, &mut hdr);
    passes::transparent(&mut p, &shadow_maps, &mut hdr, &mut depth);
    let bloom = passes::bloom(&mut p, &hdr);
    let hdr = passes::effects(&mut p, hdr);
    let ui = passes::output(&mut p, &hdr, bloom.as_ref(), output);
    let shadow_maps = shadow_maps.iter().map(|m| m.id()).collect();
    let finite_checks = p.finite.take().map(|(counts, images)| {
        let id = counts.id();
        p.pass("finite readback", PassKind::Readback, ListSpec::None)
            .read(&counts, Access::HostRead)
            .side_effect();
        (id, images)
    });
    let Planner { graph, specs, .. } = p;
    let compiled = graph.compile()?;
    drop(graph_span);
    // Display lists of the kept passes, built in parallel (the shadow and camera lists are the
    // ones with real work: culling and sorting every draw).
    let lists = (compiled.passes.par_iter())
        .map(|pass| {
            let _span = profiler.span_with("display-list build", &[("pass", &pass.name)]);
            let spec = specs.iter().find(|(id, _)| *id == pass.id).map(|(_, s)| s);
            display_list(frame, pass, spec)
        })
        .collect();
    Ok(FramePlan {
        graph: compiled,
        lists,
        shadow_views,
        shadow_maps,
        settings: settings.clone(),
        finite_checks,
        ui,
    })
}

/// The display list of a kept pass from its spec.
fn display_list(frame: &FrameScene, pass: &CompiledPass, spec: Option<&ListSpec>) -> DisplayList {
    let name = pass.name.clone();
    match spec {
        Some(&ListSpec::Geometry { pipeline, clip, materials, casters_only, opaque_only }) => {
            DisplayList::geometry(name, pipeline, frame, &Frustum::from_clip(&clip), materials, |d| {
                (!casters_only || d.casts_shadows) && (!opaque_only || !d.transparent)
            })
        }
        Some(&ListSpec::Transparent { clip }) => DisplayList::back_to_front(
            name,
            PipelineKey::Forward,
            frame,
            &Frustum::from_clip(&clip),
            frame.camera.eye,
            |d| d.transparent,
        ),
        Some(&ListSpec::Fullscreen(pipeline)) => DisplayList::fullscreen(name, pipeline),
        Some(&ListSpec::Post(params)) => {
            DisplayList { params, ..DisplayList::fullscreen(name, PipelineKey::Forward) }
        }
        Some(ListSpec::None) | None => DisplayList { pass: name, ..DisplayList::default() },
    }
}
