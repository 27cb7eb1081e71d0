//! Frame planning: from a [`FrameScene`] and the [`RenderSettings`], the render graph of the
//! passes this scene calls for, and one display list per pass, built in parallel.
//!
//! The passes themselves are declared by whoever runs them (`coal-vk` lists the frame's passes,
//! each in its own file): [`plan_frame`] hands each declaration a [`Planner`], which holds the
//! graph being built, the frame's named resources ([`FrameResources`]) and what each pass's
//! display list is to hold ([`ListSpec`]). Nothing here touches a GPU, so a frame's graph can be
//! planned and inspected without a device.

pub mod atlas;
mod lights;
mod shadow;

pub use lights::{
    light_sphere, shaded_range, ClusterGrid, LightLoop, LightSelection, MAX_LIGHTS, MAX_LIGHT_RANGE,
    MIN_CULLED_LIGHTS,
};
pub use shadow::{
    cube_face_axes, filter_code, requested_faces, screen_coverage, shadow_view, shadow_view_alone,
    ShadowFace, ShadowMap, ShadowView, CUBE_FACES, CUBE_GUARD_TEXELS,
};

use crate::display_list::{DisplayList, PipelineKey};
use crate::frame::FrameScene;
use crate::frustum::Frustum;
use crate::graph::{
    Access, Buffer, BufferDesc, ClearValue, CompiledGraph, CompiledPass, Format, GraphError, Handle, Image,
    ImageDesc, PassBuilder, PassDef, PassId, PassKind, RenderGraph, ResourceId,
};
use crate::profile::Profiler;
use crate::settings::RenderSettings;
use glam::Mat4;
use rayon::prelude::*;
use std::ops::{Deref, DerefMut};

/// Shadow views a frame has at most (the lit shaders' buffer of views holds this many): one
/// directional light's, and spot and point lights' in the atlas.
pub const MAX_SHADOW_VIEWS: usize = 64;

/// The images a frame's shadow views render into.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShadowImages {
    /// The directional light's map.
    pub sun: Option<ResourceId>,
    /// The atlas of the spot and point lights' faces.
    pub atlas: Option<ResourceId>,
}

impl ShadowImages {
    /// Whether `id` is one of them.
    pub fn contains(&self, id: &ResourceId) -> bool {
        self.sun.as_ref() == Some(id) || self.atlas.as_ref() == Some(id)
    }

    /// The image view `view` renders into.
    pub fn of(&self, view: &ShadowView) -> Option<ResourceId> {
        match view.map {
            ShadowMap::Sun => self.sun,
            ShadowMap::Atlas => self.atlas,
        }
    }
}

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
    /// What of the scene the frame's upload pass makes resident before any pass draws (none:
    /// no upload pass).
    pub uploads: Uploads,
}

/// How many of the scene's meshes and textures a frame uploads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Uploads {
    /// Meshes: each a vertex and an index buffer, imported, that the upload pass writes.
    pub meshes: u32,
    /// Textures: each an imported image that the upload pass writes.
    pub textures: u32,
}

impl Uploads {
    /// Whether there is nothing to upload.
    pub fn is_empty(&self) -> bool {
        self.meshes == 0 && self.textures == 0
    }
}

/// The graph resources of a frame's uploads, in upload order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct UploadResources {
    /// Each mesh's vertex and index buffer.
    pub meshes: Vec<[ResourceId; 2]>,
    /// Each texture's image.
    pub textures: Vec<ResourceId>,
}

/// The main depth buffer's far plane: reversed Z puts it at 0.
pub const FAR_DEPTH: ClearValue = ClearValue::Depth(0.0);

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
    /// The graph images the shadow views render into.
    pub shadow_maps: ShadowImages,
    /// The settings the plan was made with.
    pub settings: RenderSettings,
    /// With `check_finite`: the buffer of NaN/infinity counters and, per counter, the image
    /// it counts (checked after its last writer).
    pub finite_checks: Option<(ResourceId, Vec<ResourceId>)>,
    /// With a UI output: the images and buffer the UI's passes import.
    pub ui: Option<UiImports>,
    /// The scene meshes and textures this frame's upload pass writes.
    pub uploads: UploadResources,
    /// The camera's clip-from-world at the output's aspect, and its position: what a
    /// full-screen pass needs to turn a pixel into a ray (the ground grid).
    pub camera: (Mat4, glam::Vec3),
    /// The lights the frame shades, and how the shaders loop over them.
    pub lights: LightSelection,
    /// With a light-culling pass: its grid buffer and index list (see [`ClusterBuffers`]).
    pub clusters: Option<[ResourceId; 2]>,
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
#[derive(Clone, Debug)]
pub enum ListSpec {
    /// The draws a view sees.
    Geometry {
        /// The pipeline the draws are sorted for.
        pipeline: PipelineKey,
        /// The view's clip-from-world (its frustum culls the draws).
        clip: Mat4,
        /// Whether the draws bind their materials.
        materials: bool,
        /// Only draws that cast shadows.
        casters_only: bool,
        /// Leave transparent draws to the transparent pass.
        opaque_only: bool,
    },
    /// The transparent draws, back to front from the camera.
    Transparent {
        /// The camera's clip-from-world.
        clip: Mat4,
    },
    /// One full-screen triangle.
    Fullscreen(PipelineKey),
    /// A post step with its parameters.
    Post([f32; 4]),
    /// No draws (transfer, compute, present).
    None,
}

/// The resources the frame's passes hand on to later ones, by role; a pass declared later
/// reads what an earlier one left here.
pub struct FrameResources {
    /// The lit HDR image (forward or lighting writes it, the sky and transparent draws add to
    /// it, post effects replace it with their result).
    pub hdr: Handle<Image>,
    /// The camera's depth (reversed Z).
    pub depth: Handle<Image>,
    /// The G-buffer's colour images (deferred path): albedo, then normal.
    pub gbuffer: Vec<Handle<Image>>,
    /// The directional light's shadow map, once declared.
    pub sun_map: Option<Handle<Image>>,
    /// The spot and point lights' shadow atlas, once declared.
    pub shadow_atlas: Option<Handle<Image>>,
    /// Shadow views, `shadow_views[k]` is shadow map k of the forward shader.
    pub shadow_views: Vec<ShadowView>,
    /// The last level of the bloom chain, when bloom runs.
    pub bloom: Option<Handle<Image>>,
    /// The imported output image, once tonemapping has written it.
    pub output: Option<Handle<Image>>,
    /// With a UI output: what the UI's passes imported.
    pub ui: Option<UiImports>,
    /// The scene meshes and textures the upload pass writes this frame (`OutputDesc::uploads`).
    pub uploads: UploadResources,
    /// The culled lights' lists, once the light-culling pass has written them: every pass that
    /// shades reads them.
    pub clusters: Option<ClusterBuffers>,
}

/// What the light-culling pass writes for the lit passes.
pub struct ClusterBuffers {
    /// A counter, then per cluster the offset and count of its lights in `indices`.
    pub grid: Handle<Buffer>,
    /// The clusters' light indices, back to back.
    pub indices: Handle<Buffer>,
}

impl FrameResources {
    /// Declares `pass` as shading: it reads every shadow map and, when the frame culls its
    /// lights, their lists.
    pub fn read_lighting(&self, pass: &mut PassBuilder<'_>) {
        for map in self.sun_map.iter().chain(&self.shadow_atlas) {
            pass.read(map, Access::DepthSampled);
        }
        if let Some(clusters) = &self.clusters {
            // Texel buffers, read through texelFetch.
            pass.read(&clusters.grid, Access::Sampled).read(&clusters.indices, Access::Sampled);
        }
    }
}

/// The NaN and infinity counters of a frame with `check_finite`.
struct FiniteChecks {
    counts: Handle<Buffer>,
    /// The kind of a check pass.
    check: &'static PassDef,
    /// The image each counter counts.
    images: Vec<ResourceId>,
}

/// The graph being declared for one frame, with the display list each pass will get; derefs
/// to the [`RenderGraph`] for creating and importing resources.
pub struct PlanGraph {
    graph: RenderGraph,
    specs: Vec<(PassId, ListSpec)>,
    finite: Option<FiniteChecks>,
}

impl Deref for PlanGraph {
    type Target = RenderGraph;
    fn deref(&self) -> &RenderGraph {
        &self.graph
    }
}

impl DerefMut for PlanGraph {
    fn deref_mut(&mut self) -> &mut RenderGraph {
        &mut self.graph
    }
}

impl PlanGraph {
    /// Declares a pass whose display list `spec` describes (kept by pass id, not name).
    pub fn pass(&mut self, name: impl Into<String>, kind: PassKind, spec: ListSpec) -> PassBuilder<'_> {
        let builder = self.graph.add_pass(name, kind);
        self.specs.push((builder.id(), spec));
        builder
    }

    /// Starts the frame's finite checks: imports the counters' buffer and declares `clear`, the
    /// pass zeroing it; [`Self::check_finite`] then adds passes of kind `check`.
    pub fn start_finite_checks(&mut self, clear: PassKind, check: &'static PassDef) {
        let size = 4 * MAX_FINITE_CHECKS as u64;
        let mut counts = self.graph.import_buffer(BufferDesc::new("finite counts", size), Access::HostRead);
        self.pass("clear finite counts", clear, ListSpec::None).write(&mut counts, Access::TransferDst);
        self.finite = Some(FiniteChecks { counts, check, images: Vec::new() });
    }

    /// With finite checks started, a pass counting `image`'s NaN and infinite texels: call it
    /// once the image's last writer is declared.
    pub fn check_finite(&mut self, image: &Handle<Image>) {
        let Some(finite) = self.finite.as_mut() else { return };
        if finite.images.len() == MAX_FINITE_CHECKS {
            return;
        }
        let index = finite.images.len() as u32;
        finite.images.push(image.id());
        let kind = PassKind::with(finite.check, [index, 0]);
        let mut pass = self.graph.add_pass(format!("finite check {index}"), kind);
        self.specs.push((pass.id(), ListSpec::None));
        pass.read(image, Access::Sampled).write(&mut finite.counts, Access::StorageWrite);
    }

    /// With finite checks started, a pass of kind `readback` reading the counters back.
    pub fn read_back_finite_checks(&mut self, readback: PassKind) {
        let Some(finite) = self.finite.as_ref() else { return };
        let mut pass = self.graph.add_pass("finite readback", readback);
        self.specs.push((pass.id(), ListSpec::None));
        pass.read(&finite.counts, Access::HostRead).side_effect();
    }
}

/// What a pass's declaration sees: the scene, the settings, the output, the graph so far and
/// the resources earlier passes left.
pub struct Planner<'a> {
    /// The scene being drawn.
    pub frame: &'a FrameScene,
    /// The settings the frame is drawn with.
    pub settings: &'a RenderSettings,
    /// Output width over height.
    pub aspect: f32,
    /// The frame's output image and where it goes.
    pub output: OutputDesc,
    /// The camera's clip-from-world at that aspect.
    pub camera_clip: Mat4,
    /// The lights the frame shades.
    pub lights: LightSelection,
    /// The graph being declared.
    pub graph: PlanGraph,
    /// What earlier passes left for later ones.
    pub res: FrameResources,
}

impl<'a> Planner<'a> {
    fn new(frame: &'a FrameScene, settings: &'a RenderSettings, output: OutputDesc) -> Self {
        let aspect = output.width as f32 / output.height.max(1) as f32;
        let camera_clip = frame.camera.view_projection(aspect);
        let mut graph = RenderGraph::new();
        let res = FrameResources {
            hdr: graph.create_image(ImageDesc::hdr("hdr colour")),
            depth: graph.create_image(ImageDesc::depth("depth")),
            gbuffer: Vec::new(),
            sun_map: None,
            shadow_atlas: None,
            shadow_views: Vec::new(),
            bloom: None,
            output: None,
            ui: None,
            uploads: UploadResources::default(),
            clusters: None,
        };
        let graph = PlanGraph { graph, specs: Vec::new(), finite: None };
        let lights = LightSelection::new(frame, settings, aspect);
        Self { frame, settings, aspect, output, camera_clip, lights, graph, res }
    }

    /// The output's size in pixels.
    pub fn output_size(&self) -> (u32, u32) {
        (self.output.width, self.output.height)
    }

    /// The frame's background as a colour clear.
    pub fn background(&self) -> ClearValue {
        ClearValue::Color(self.frame.background.extend(1.0).to_array())
    }

    /// A geometry list of the camera's view.
    pub fn camera_geometry(&self, opaque_only: bool) -> ListSpec {
        ListSpec::Geometry {
            pipeline: PipelineKey::Forward,
            clip: self.camera_clip,
            materials: true,
            casters_only: false,
            opaque_only,
        }
    }
}

/// Plans `frame`: runs `declare` to declare the passes the scene calls for (in the order they
/// run), compiles (culling what nothing needs), and builds the kept passes' display lists in
/// parallel, with a span for building the graph and one per display list in `profiler`.
pub fn plan_frame(
    frame: &FrameScene,
    settings: &RenderSettings,
    output: OutputDesc,
    profiler: &Profiler,
    declare: impl FnOnce(&mut Planner),
) -> Result<FramePlan, GraphError> {
    let graph_span = profiler.span("plan graph");
    let mut p = Planner::new(frame, settings, output);
    declare(&mut p);
    let Planner { graph: PlanGraph { graph, specs, finite }, res, camera_clip, lights, .. } = p;
    let compiled = graph.compile()?;
    drop(graph_span);
    // Display lists of the kept passes, built in parallel (the shadow and camera lists are the
    // ones with real work: culling and sorting every draw).
    let lists = (compiled.passes.par_iter())
        .map(|pass| {
            let _span = profiler.span_with("display-list build", &[("pass", &pass.name)]);
            let spec = specs.iter().find(|(id, _)| *id == pass.id).map(|(_, s)| s);
            display_list(frame, pass, spec, settings.instancing)
        })
        .collect();
    Ok(FramePlan {
        graph: compiled,
        lists,
        shadow_maps: ShadowImages {
            sun: res.sun_map.map(|m| m.id()),
            atlas: res.shadow_atlas.map(|m| m.id()),
        },
        shadow_views: res.shadow_views,
        settings: settings.clone(),
        finite_checks: finite.map(|f| (f.counts.id(), f.images)),
        ui: res.ui,
        uploads: res.uploads,
        camera: (camera_clip, frame.camera.eye),
        lights,
        clusters: res.clusters.map(|c| [c.grid.id(), c.indices.id()]),
    })
}

/// The display list of a kept pass from its spec, its draws grouped into instanced draws when
/// `instancing`.
fn display_list(
    frame: &FrameScene,
    pass: &CompiledPass,
    spec: Option<&ListSpec>,
    instancing: bool,
) -> DisplayList {
    let name = pass.name.clone();
    match spec {
        Some(&ListSpec::Geometry { pipeline, clip, materials, casters_only, opaque_only }) => {
            let frustum = Frustum::from_clip(&clip);
            DisplayList::geometry(name, pipeline, frame, &frustum, materials, instancing, |d| {
                (!casters_only || d.casts_shadows) && (!opaque_only || !d.transparent)
            })
        }
        Some(&ListSpec::Transparent { clip }) => DisplayList::back_to_front(
            name,
            PipelineKey::Forward,
            frame,
            &Frustum::from_clip(&clip),
            frame.camera.eye,
            instancing,
            |d| d.transparent,
        ),
        Some(&ListSpec::Fullscreen(pipeline)) => DisplayList::fullscreen(name, pipeline),
        Some(&ListSpec::Post(params)) => {
            DisplayList { params, ..DisplayList::fullscreen(name, PipelineKey::Forward) }
        }
        Some(ListSpec::None) | None => DisplayList { pass: name, ..DisplayList::default() },
    }
}
