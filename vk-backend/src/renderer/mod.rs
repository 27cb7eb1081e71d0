//! The frame loop on the device: a frame is planned by coal-engine (render graph + display
//! lists), then executed here. Display lists are cut into chunks recorded into secondary command
//! buffers on a pool of worker threads (one command pool per worker and frame slot); the primary
//! command buffer records the graph's barriers, begins and ends each pass's rendering, executes
//! the secondaries, and is submitted with a timeline semaphore.

mod capture;
mod clock;
mod execute;
mod history;
pub mod kinds;
mod lights;
mod primary;
mod record;
mod reload;
mod set_cache;
mod sets;
mod shadow_cache;
mod slots;
mod ui;
mod uniforms;

pub use crate::gpu_scene::{GpuMesh, GpuScene};
pub use crate::targets::FrameTarget;
pub use capture::{ShadowMapReadback, ShadowRegion};
pub use reload::ShaderReload;

use crate::context::Device;
use crate::dfg::DfgLut;
use crate::error::{VkError, VkResult};
use crate::graph::{map_format, unmap_format};
use crate::passes::{DeferredLighting, ForwardPass, PostPass, PostShader, ShadowPass};
use crate::pipelines::PipelineCache;
use crate::resources::{Image, ImageDesc, Sampler, SamplerDesc};
use crate::shaders::ShaderLibrary;
use crate::sync::{image_barrier, ImageAccess};
use ash::vk;
use capture::PendingCapture;
use clock::GpuClock;
use coal_engine::frame::{FrameScene, SceneAssets};
use coal_engine::plan::{FramePlan, OutputDesc, OutputKind, Uploads};
use coal_engine::profile::Profiler;
use coal_engine::settings::RenderSettings;
use slots::{FrameSlot, WorkerPools};
use std::sync::Arc;

/// Frames that may be in flight at once: the CPU records frame N+1 while the device runs N.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// What the last frame did, for tests, `coal graph` and benchmarks.
#[derive(Clone, Debug, Default)]
pub struct FrameStats {
    /// Executed passes in order.
    pub passes: Vec<String>,
    /// Secondary command buffers recorded, per pass.
    pub secondaries: Vec<usize>,
    /// The frame's draws each pass drew (an instanced draw counts each instance).
    pub draws: Vec<usize>,
    /// Draw calls recorded, per pass (an instanced draw is one).
    pub draw_calls: Vec<usize>,
    /// Worker threads that recorded at least one secondary.
    pub workers_used: usize,
    /// Wall time of the recording phase: every pass's secondaries recorded on the workers
    /// (from the first chunk started to the last one ended; not the primary or submission).
    pub record_time: std::time::Duration,
    /// Wall time of writing the frame's instance data (every draw's transforms, every pass's
    /// instances) on the main thread and the workers, before recording.
    pub instance_time: std::time::Duration,
    /// Scene meshes and textures the frame's upload pass filled.
    pub uploads: Uploads,
    /// Scene meshes and textures still waiting for an upload after this frame.
    pub pending: Uploads,
    /// Shadow faces not recorded: their regions of the kept shadow maps already held them
    /// (`shadow_cache`).
    pub shadow_faces_cached: usize,
}

/// Renders [`FrameScene`]s of one uploaded [`SceneAssets`] into colour targets.
pub struct Renderer {
    device: Arc<Device>,
    /// The shader library the passes were built from.
    pub shaders: ShaderLibrary,
    /// The pipeline cache (saved to disk when dropped).
    pub pipeline_cache: PipelineCache,
    /// The knobs of every frame.
    pub settings: RenderSettings,
    forward: ForwardPass,
    shadow: ShadowPass,
    post: PostPass,
    deferred: DeferredLighting,
    /// The finite check's pipeline, made on the first frame that checks.
    finite: Option<crate::passes::FiniteCheck>,
    /// The light-culling pipeline, made on the first frame that culls.
    light_cull: Option<crate::passes::LightCull>,
    /// Whether the warning that lights were dropped over the cap has been given (once, until a
    /// frame again shades all it has).
    warned_light_cap: bool,
    scene: Option<GpuScene>,
    slots: Vec<FrameSlot>,
    workers: rayon::ThreadPool,
    worker_pools: Vec<Vec<std::sync::Mutex<WorkerPools>>>,
    linear_clamp: Sampler,
    linear_repeat: Sampler,
    nearest_clamp: Sampler,
    shadow_sampler: Sampler,
    /// Compares one nearest texel (`shadow_filter=off`).
    shadow_nearest_sampler: Sampler,
    dummy_depth: Image,
    dummy_color: Image,
    frame: u64,
    stats: FrameStats,
    /// The last frame's finite checks: (last writer of the image, counter), and its slot.
    last_finite: Option<(Vec<(String, usize)>, usize)>,
    /// Where CPU spans of planning, recording and submission and the GPU time of every pass
    /// go; idle (and nearly free) until started.
    pub profiler: Profiler,
    clock: GpuClock,
    dfg: DfgLut,
    /// GPU milliseconds per pass of the latest retired frame.
    gpu_times: Vec<(String, f64)>,
    /// Whether transient images with disjoint lifetimes share memory (on by default; off gives
    /// every image memory of its own, for comparing the two).
    pub alias_transients: bool,
    /// Whether the frame slots share one set of transient images (on by default: half the
    /// memory with two frames in flight). The cost: each frame's first use of a transient waits
    /// for all of the previous frame's work on the device, so consecutive frames' passes never
    /// overlap there. Off: each slot has its own set, and frames overlap freely.
    pub share_transients: bool,
    /// The transient sets: `transients[0]` is the shared one; with `share_transients` off,
    /// `transients[slot]` is each slot's.
    transients: Vec<crate::graph::TransientImages>,
    /// Set by [`Renderer::capture_shadow_maps`]: the next frame copies its shadow maps out.
    capture_requested: bool,
    /// Copies in flight, per frame slot (`Some` for a frame that captured, with no copies when
    /// it had no shadow map): read when the slot's frame has retired.
    captures_in_flight: Vec<Option<Vec<PendingCapture>>>,
    /// Copies whose frame has finished, until taken.
    captured: Option<Vec<ShadowMapReadback>>,
    /// The UI pass and what it draws next.
    ui: ui::UiState,
    /// The images the graph's histories keep across frames.
    histories: history::Histories,
    /// The shadow maps kept across frames and what their regions hold.
    shadow_cache: shadow_cache::ShadowCache,
    /// The staging of the frames' scene uploads.
    stream: crate::streaming::UploadStream,
    /// Bytes of meshes and texels (first levels) a frame uploads at most, always at least one
    /// mesh or texture; `None`, the default, uploads everything waiting in the next frame (what
    /// a single headless frame needs). An interactive host sets a budget so that loading a
    /// large model spreads over frames instead of stalling one.
    pub upload_budget: Option<u64>,
}

impl Renderer {
    /// Compiles the passes (through the shader and pipeline caches) and creates the per-slot
    /// resources and the recording workers (one per core).
    pub fn new(
        device: &Arc<Device>,
        shaders: ShaderLibrary,
        pipeline_cache: PipelineCache,
    ) -> VkResult<Renderer> {
        let threads = std::thread::available_parallelism().map_or(2, |n| n.get()).clamp(1, 16);
        Renderer::with_workers(device, shaders, pipeline_cache, threads)
    }

    /// [`Renderer::new`] with the built-in shaders and the pipeline cache at its default path:
    /// what the command-line programs use.
    pub fn with_default_caches(device: &Arc<Device>) -> VkResult<Renderer> {
        Renderer::new(
            device,
            ShaderLibrary::builtin(),
            PipelineCache::new(device, PipelineCache::default_path())?,
        )
    }

    /// As [`Renderer::new`] with `workers` recording threads.
    pub fn with_workers(
        device: &Arc<Device>,
        shaders: ShaderLibrary,
        pipeline_cache: PipelineCache,
        workers: usize,
    ) -> VkResult<Renderer> {
        let forward = ForwardPass::new(device, &shaders)?;
        let layouts = (forward.instance_layout.raw, forward.material_layout.raw);
        let shadow = ShadowPass::new(device, &shaders, &pipeline_cache, layouts)?;
        let post = PostPass::new(device, &shaders)?;
        let deferred = DeferredLighting::new(device, &shaders, forward.frame_layout.raw)?;
        let workers = workers.max(1);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(workers)
            .thread_name(|i| format!("record worker {i}"))
            .build()
            .map_err(|e| VkError::NoDevice(format!("cannot start recording threads: {e}")))?;
        let mut slots = Vec::with_capacity(FRAMES_IN_FLIGHT);
        let mut worker_pools = Vec::with_capacity(FRAMES_IN_FLIGHT);
        for i in 0..FRAMES_IN_FLIGHT {
            slots.push(FrameSlot::new(device, i)?);
            let mut per_worker = Vec::with_capacity(workers);
            for w in 0..workers {
                per_worker.push(std::sync::Mutex::new(WorkerPools::new(device, i, w)?));
            }
            worker_pools.push(per_worker);
        }
        let (dummy_depth, dummy_color) = dummy_images(device)?;
        let shadow_desc =
            SamplerDesc { compare: Some(vk::CompareOp::LESS_OR_EQUAL), ..SamplerDesc::LINEAR_CLAMP };
        let dfg = DfgLut::generate(device, &shaders)?;
        Ok(Renderer {
            device: device.clone(),
            shaders,
            settings: RenderSettings::default(),
            forward,
            shadow,
            post,
            deferred,
            finite: None,
            light_cull: None,
            warned_light_cap: false,
            scene: None,
            slots,
            workers: pool,
            worker_pools,
            linear_clamp: Sampler::new(device, SamplerDesc::LINEAR_CLAMP, "post sampler")?,
            linear_repeat: Sampler::new(
                device,
                SamplerDesc { address: [vk::SamplerAddressMode::REPEAT; 2], ..SamplerDesc::LINEAR_CLAMP },
                "skybox sampler",
            )?,
            nearest_clamp: Sampler::new(device, SamplerDesc::NEAREST_CLAMP, "gbuffer sampler")?,
            shadow_sampler: Sampler::new(device, shadow_desc, "shadow compare sampler")?,
            shadow_nearest_sampler: Sampler::new(
                device,
                SamplerDesc { compare: Some(vk::CompareOp::LESS_OR_EQUAL), ..SamplerDesc::NEAREST_CLAMP },
                "shadow nearest compare sampler",
            )?,
            dummy_depth,
            dummy_color,
            pipeline_cache,
            frame: 0,
            stats: FrameStats::default(),
            last_finite: None,
            profiler: Profiler::new(),
            clock: GpuClock::measure(device)?,
            dfg,
            gpu_times: Vec::new(),
            alias_transients: true,
            share_transients: true,
            transients: (0..FRAMES_IN_FLIGHT).map(|_| Default::default()).collect(),
            capture_requested: false,
            captures_in_flight: (0..FRAMES_IN_FLIGHT).map(|_| None).collect(),
            captured: None,
            ui: ui::UiState::default(),
            histories: history::Histories::default(),
            shadow_cache: shadow_cache::ShadowCache::default(),
            stream: Default::default(),
            upload_budget: None,
        })
    }

    /// The device.
    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    /// What the last frame recorded.
    pub fn stats(&self) -> &FrameStats {
        &self.stats
    }

    /// The finite checks of the last frame, in execution order: the image's last writer before
    /// the check and the NaN and infinite texels counted in it. Waits for the device; empty
    /// unless the frame was planned with `check_finite`.
    pub fn finite_counts(&mut self) -> VkResult<Vec<(String, u32)>> {
        self.device.wait_idle()?;
        let Some((plan, slot)) = self.last_finite.take() else { return Ok(Vec::new()) };
        let Some(buffer) = self.slots[slot].finite_counts.as_ref() else { return Ok(Vec::new()) };
        let counts: Vec<u32> =
            buffer.mapped().chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
        Ok(plan.into_iter().map(|(pass, index)| (pass, counts.get(index).copied().unwrap_or(0))).collect())
    }

    /// GPU milliseconds of each pass of the latest frame that has finished (for profiler panels;
    /// the Chrome trace gets the same timings while the profiler records).
    pub fn gpu_times(&self) -> &[(String, f64)] {
        &self.gpu_times
    }

    /// Asks the next frame to copy its shadow maps into host memory, at the end of its own
    /// command buffer (no stall); [`Renderer::take_shadow_maps`] returns them once that frame
    /// has finished. For an editor's shadow-map viewer.
    pub fn capture_shadow_maps(&mut self) {
        self.capture_requested = true;
    }

    /// The shadow maps of the latest finished capture, once.
    pub fn take_shadow_maps(&mut self) -> Option<Vec<ShadowMapReadback>> {
        self.captured.take()
    }

    /// The DFG lookup table the lit passes sample (for tests: the furnace test reads it).
    pub fn dfg_lut(&self) -> &DfgLut {
        &self.dfg
    }

    /// Recording threads.
    pub fn worker_count(&self) -> usize {
        self.workers.current_num_threads()
    }

    /// The memory each set of transient images takes, with and without aliasing: one set shared
    /// by the frame slots, or one per slot (see [`Renderer::share_transients`]).
    pub fn transient_memory(&self) -> Vec<crate::graph::TransientMemory> {
        let sets = if self.share_transients { 1 } else { FRAMES_IN_FLIGHT };
        self.transients[..sets].iter().map(|t| t.memory()).collect()
    }

    /// Which transient set frame slot `slot` uses, and the set's name.
    fn transient_set(&self, slot: usize) -> (usize, String) {
        if self.share_transients {
            (0, "shared".into())
        } else {
            (slot, format!("slot {slot}"))
        }
    }

    /// Uploads the materials frames will refer to, replacing any previous scene (retired once
    /// the frames using it are done). Meshes and textures the previous scene held keep their
    /// buffers and images; new ones are filled by the next frames' upload passes (see
    /// [`Renderer::upload_budget`]): a mesh is drawn, a texture sampled, from then on.
    pub fn upload(&mut self, assets: &SceneAssets) -> VkResult<()> {
        let _span = self.profiler.span("upload scene");
        let layout = self.forward.material_layout.raw;
        // Mesh and material indices now name the new scene's: no kept shadow face is valid.
        self.shadow_cache.forget();
        self.scene = Some(GpuScene::upload_after(&self.device, assets, layout, self.scene.as_ref())?);
        Ok(())
    }

    /// Scene meshes and textures waiting for a frame to upload them.
    pub fn pending_uploads(&self) -> Uploads {
        self.scene.as_ref().map_or_else(Uploads::default, GpuScene::pending)
    }

    /// Creates the pipelines for an output format ahead of the first frame (start-up timing).
    pub fn prepare(&mut self, format: vk::Format) -> VkResult<()> {
        let hdr = map_format(coal_engine::graph::Format::Rgba16Float);
        self.forward.pipeline(
            &self.shaders,
            &self.pipeline_cache,
            hdr,
            crate::passes::forward::ALL_SHADOW_FILTERS,
        )?;
        for shader in [PostShader::BloomBright, PostShader::BloomDown, PostShader::BloomUp] {
            self.post.pipeline(&self.pipeline_cache, shader, hdr)?;
        }
        self.post.pipeline(&self.pipeline_cache, PostShader::Tonemap, format)?;
        Ok(())
    }

    /// Waits until the next frame slot's previous frame has retired and returns the slot index
    /// (used to pick the swapchain's acquire semaphore).
    pub fn begin_frame(&mut self) -> VkResult<usize> {
        let slot = (self.frame % FRAMES_IN_FLIGHT as u64) as usize;
        {
            let _wait = self.profiler.span("wait for frame slot");
            self.device.wait_for(self.slots[slot].submitted)?;
        }
        self.stream.retire(self.device.completed()?);
        // The slot's last frame has finished: its pass timings and shadow-map copies are ready.
        // A capture of a frame without shadow maps is an empty one: the maps are gone, not stale.
        if let Some(copies) = self.captures_in_flight[slot].take() {
            self.captured = Some(
                copies
                    .into_iter()
                    .filter_map(|c| {
                        let mut info = c.info;
                        let buffer = self.slots[slot].shadow_captures.get(c.index)?;
                        let bytes = &buffer.mapped()[..info.width as usize * info.height as usize * 4];
                        info.depth = bytes
                            .chunks_exact(4)
                            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                            .collect();
                        info.clear_outside_regions();
                        Some(info)
                    })
                    .collect(),
            );
        }
        let timings = self.slots[slot].read_timestamps(&self.device);
        if !timings.is_empty() {
            let period = f64::from(self.device.properties.limits.timestamp_period);
            self.gpu_times = timings
                .iter()
                .map(|(pass, _, b, e)| (pass.clone(), e.saturating_sub(*b) as f64 * period / 1e6))
                .collect();
        }
        if self.clock.valid && self.profiler.is_recording() {
            for (pass, frame, begin, end) in timings {
                let (b, e) = (
                    self.clock.profiler_ns(&self.profiler, begin),
                    self.clock.profiler_ns(&self.profiler, end),
                );
                self.profiler.gpu_span(&pass, frame, b, e);
            }
        }
        Ok(slot)
    }

    /// Waits for every frame in flight and hands their GPU pass timings to the profiler.
    pub fn finish(&mut self) -> VkResult<()> {
        for _ in 0..FRAMES_IN_FLIGHT {
            self.begin_frame()?;
            self.frame += 1;
        }
        Ok(())
    }

    /// Plans `frame` for `target` (the graph and display lists of the passes this scene needs).
    pub fn plan(&self, frame: &FrameScene, target: &FrameTarget) -> VkResult<FramePlan> {
        let output = OutputDesc {
            width: target.color.extent.width,
            height: target.color.extent.height,
            format: unmap_format(target.color.format),
            kind: match (target.window, target.after) {
                (Some(window), _) => OutputKind::Ui(self.ui_output(window.format)),
                (None, ImageAccess::Present) => OutputKind::Present,
                (None, _) => OutputKind::Readback,
            },
            uploads: self
                .scene
                .as_ref()
                .map_or_else(Uploads::default, |s| s.upload_batch(self.upload_budget)),
        };
        kinds::plan_frame_profiled(frame, &self.settings, output, &self.profiler)
            .map_err(|e| VkError::Graph(e.to_string()))
    }

    /// Plans, records and submits one frame of `scene` into `target`; returns the submission's
    /// timeline value. Call [`Renderer::begin_frame`] first.
    pub fn render(&mut self, scene: &FrameScene, target: &FrameTarget) -> VkResult<u64> {
        let plan = {
            let _span = self.profiler.span("plan");
            self.plan(scene, target)?
        };
        self.execute(scene, &plan, target)
    }
}

/// A shadow map that is "far" everywhere (1.0 = lit) and a black texture: what unbound slots
/// of the passes' sets point at.
fn dummy_images(device: &Arc<Device>) -> VkResult<(Image, Image)> {
    let mut depth_desc = ImageDesc::depth(1, 1, vk::Format::D32_SFLOAT).name("no shadow map");
    depth_desc.usage |= vk::ImageUsageFlags::TRANSFER_DST;
    let dummy_depth = Image::new(device, depth_desc)?;
    let mut color_desc = ImageDesc::color_target(1, 1, vk::Format::R16G16B16A16_SFLOAT).name("black");
    color_desc.usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
    let dummy_color = Image::new(device, color_desc)?;
    // Dummies: a shadow map that is "far" everywhere (1.0 = lit) and a black texture.
    device.one_shot("dummy images", |cmd| {
        image_barrier(device, cmd, &dummy_depth, ImageAccess::Undefined, ImageAccess::TransferDst);
        image_barrier(device, cmd, &dummy_color, ImageAccess::Undefined, ImageAccess::TransferDst);
        let depth_range = crate::resources::full_range(&dummy_depth.desc);
        let color_range = crate::resources::full_range(&dummy_color.desc);
        // SAFETY: both images are in TRANSFER_DST_OPTIMAL.
        unsafe {
            device.raw.cmd_clear_depth_stencil_image(
                cmd,
                dummy_depth.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &vk::ClearDepthStencilValue { depth: 1.0, stencil: 0 },
                &[depth_range],
            );
            device.raw.cmd_clear_color_image(
                cmd,
                dummy_color.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &vk::ClearColorValue { float32: [0.0; 4] },
                &[color_range],
            );
        }
        image_barrier(device, cmd, &dummy_depth, ImageAccess::TransferDst, ImageAccess::DepthSampledFragment);
        image_barrier(device, cmd, &dummy_color, ImageAccess::TransferDst, ImageAccess::SampledFragment);
    })?;
    Ok((dummy_depth, dummy_color))
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
    }
}
