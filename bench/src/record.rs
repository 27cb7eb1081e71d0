//! `coal bench record`: what recording draws into secondary command buffers costs, against a
//! floor of raw ash calls, across worker threads and chunk sizes, on wgpu's `renderpass`
//! workload, in memory, and with instanced draws against a call per draw. Prints what it
//! measured; asserts no timing.
//!
//! Every figure of a table comes from the same run (ratios are never taken across runs), and
//! each is the median of the rounds, after one warm-up round that pays the driver's first-use
//! costs (lavapipe JIT-compiles pipelines at first use).

mod command_memory;
mod instanced;
mod renderpass;

use coal_engine::bench_stats::{ratio, Spread};
use coal_engine::display_list::{DisplayList, PipelineKey};
use coal_engine::frame::{DrawItem, FrameLight, FrameScene, MaterialAsset, MaterialId, MeshId, SceneAssets};
use coal_engine::frustum::Frustum;
use coal_engine::glam::{Mat4, Vec3};
use coal_engine::{Aabb, Camera, MeshData};
use coal_runtime::CliError;
use coal_vk::context::{Device, DeviceDesc, Instance, InstanceDesc, Validation};
use coal_vk::instances::{FrameInstances, InstanceBinding};
use coal_vk::passes::frame_set::{
    write_frame_set, FrameSetContents, FrameUniforms, GpuLight, SHADOW_VIEWS_BYTES,
};
use coal_vk::passes::ForwardPass;
use coal_vk::pipelines::{DescriptorPool, PipelineCache};
use coal_vk::renderer::{GpuScene, Renderer};
use coal_vk::resources::{Buffer, BufferDesc, Image, ImageDesc, Sampler, SamplerDesc, TexelBuffer};
use coal_vk::targets::{HeadlessTarget, DEPTH_FORMAT};
use coal_vk::{vk, ShaderLibrary, VkError};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The forward pass's colour format (the graph's HDR target).
const HDR: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// Viewport of the standalone recordings (tables 1 and 3): its value costs nothing to record.
const EXTENT: vk::Extent2D = vk::Extent2D { width: 256, height: 256 };
/// Draw counts of the floor table.
const FLOOR_DRAWS: [usize; 3] = [1_000, 10_000, 100_000];
/// Draws of the thread-scaling table.
const SCALING_DRAWS: usize = 20_000;
/// Draws of the granularity table, and the secondaries they are split into.
const GRANULARITY_DRAWS: usize = 10_000;
const GRANULARITY_SPLITS: [usize; 5] = [1, 2, 8, 64, 512];
/// Draws of the command-memory measurement.
const MEMORY_DRAWS: usize = 100_000;

/// Maps a failed Vulkan call to the CLI's device error.
fn call(name: &'static str) -> impl FnOnce(vk::Result) -> CliError {
    move |result| CliError::Gpu(VkError::Call { call: name, result })
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, CliError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("bench record worker {i}"))
        .build()
        .map_err(|e| CliError::Input(format!("cannot start {threads} threads: {e}")))
}

/// `n` unit cubes, scaled down, on a square grid in the plane z = 0 that the camera at z = 10
/// sees whole: every draw passes the frustum, so a list of this frame holds all `n`.
pub fn grid_frame(n: usize) -> FrameScene {
    let side = (n as f64).sqrt().ceil().max(1.0) as usize;
    // The grid spans [-4, 4]; the camera's half field of view (0.45 rad) covers 4.8 at z = 0.
    let spacing = 8.0 / side as f32;
    let half = spacing * 0.3;
    let draws = (0..n)
        .map(|i| {
            let at = Vec3::new(
                -4.0 + ((i % side) as f32 + 0.5) * spacing,
                -4.0 + ((i / side) as f32 + 0.5) * spacing,
                0.0,
            );
            DrawItem {
                mesh: MeshId(0),
                material: MaterialId(0),
                world: Mat4::from_translation(at) * Mat4::from_scale(Vec3::splat(half)),
                world_aabb: Aabb::new(at - Vec3::splat(half), at + Vec3::splat(half)),
                casts_shadows: false,
                receives_shadows: true,
                transparent: false,
                emission_target: false,
                alpha_masked: false,
                entity: None,
            }
        })
        .collect();
    FrameScene {
        camera: Camera {
            eye: Vec3::new(0.0, 0.0, 10.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 0.9,
            near: 0.1,
            orthographic: false,
        },
        lights: vec![FrameLight::directional(Vec3::new(0.3, -1.0, -0.4), Vec3::ONE, 3.0)],
        sky_ambient: Vec3::splat(0.05),
        ground_ambient: Vec3::splat(0.05),
        background: Vec3::ZERO,
        skybox: false,
        draws,
    }
}

/// The assets every grid frame refers to: one cube, one default material.
fn grid_assets() -> SceneAssets {
    SceneAssets {
        meshes: vec![MeshData::cuboid(Vec3::ONE).into()],
        materials: vec![MaterialAsset::default()],
        ..SceneAssets::default()
    }
}

/// The forward display list of `frame` as the planner builds it (camera frustum, materials),
/// with or without instancing. Tables 1, 3 and 5 measure recording per draw call, so they
/// build it without: every draw its own call.
fn forward_list(frame: &FrameScene, instancing: bool) -> DisplayList {
    let frustum = Frustum::from_clip(&frame.camera.view_projection(1.0));
    DisplayList::geometry("forward", PipelineKey::Forward, frame, &frustum, true, instancing, |_| true)
}

/// One thread's command pool and the command buffers it handed out, reused every round as the
/// renderer's worker pools are.
struct CommandPool {
    raw: vk::CommandPool,
    buffers: Vec<vk::CommandBuffer>,
    used: usize,
    device: Arc<Device>,
}

impl CommandPool {
    fn new(device: &Arc<Device>) -> Result<CommandPool, CliError> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: plain object creation; the pool is used by one thread at a time (its Mutex).
        let raw =
            unsafe { device.raw.create_command_pool(&info, None) }.map_err(call("vkCreateCommandPool"))?;
        Ok(CommandPool { raw, buffers: Vec::new(), used: 0, device: device.clone() })
    }

    /// Resets the pool: nothing recorded from it is pending (every round waits for its
    /// submission, or never submits).
    fn reset(&mut self) -> Result<(), CliError> {
        // SAFETY: no command buffer of this pool is pending execution.
        unsafe { self.device.raw.reset_command_pool(self.raw, vk::CommandPoolResetFlags::empty()) }
            .map_err(call("vkResetCommandPool"))?;
        self.used = 0;
        Ok(())
    }

    /// The next free command buffer of `level`, allocated on first need (a pool hands out
    /// one level in this benchmark, so the two never mix).
    fn next(&mut self, level: vk::CommandBufferLevel) -> Result<vk::CommandBuffer, CliError> {
        if self.used == self.buffers.len() {
            let info = vk::CommandBufferAllocateInfo::default()
                .command_pool(self.raw)
                .level(level)
                .command_buffer_count(1);
            // SAFETY: the pool is only touched by the thread holding it.
            let cmd = unsafe { self.device.raw.allocate_command_buffers(&info) }
                .map_err(call("vkAllocateCommandBuffers"))?[0];
            self.buffers.push(cmd);
        }
        self.used += 1;
        Ok(self.buffers[self.used - 1])
    }
}

impl Drop for CommandPool {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
        // SAFETY: the device is idle; the command buffers are freed with their pool.
        unsafe { self.device.raw.destroy_command_pool(self.raw, None) };
    }
}

/// Begins `cmd` as a secondary that continues a dynamic-rendering scope with these formats.
fn begin_secondary(
    device: &Device,
    cmd: vk::CommandBuffer,
    colors: &[vk::Format],
    depth: vk::Format,
) -> Result<(), CliError> {
    let mut rendering = vk::CommandBufferInheritanceRenderingInfo::default()
        .color_attachment_formats(colors)
        .depth_attachment_format(depth)
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let inheritance = vk::CommandBufferInheritanceInfo::default().push_next(&mut rendering);
    let begin = vk::CommandBufferBeginInfo::default()
        .flags(
            vk::CommandBufferUsageFlags::RENDER_PASS_CONTINUE | vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT,
        )
        .inheritance_info(&inheritance);
    // SAFETY: `cmd` is a secondary from a pool reset for this round.
    unsafe { device.raw.begin_command_buffer(cmd, &begin) }.map_err(call("vkBeginCommandBuffer"))
}

fn end(device: &Device, cmd: vk::CommandBuffer) -> Result<(), CliError> {
    // SAFETY: `cmd` is recording and every scope it opened is closed.
    unsafe { device.raw.end_command_buffer(cmd) }.map_err(call("vkEndCommandBuffer"))
}

/// The forward pass outside the renderer: its pipeline for the HDR target, the grid's assets
/// on the device and a frame set, so chunks can be recorded standalone.
struct ForwardRig {
    device: Arc<Device>,
    forward: ForwardPass,
    pipeline: vk::Pipeline,
    gpu: GpuScene,
    frame_set: vk::DescriptorSet,
    /// The instances of the list being recorded, written by [`ForwardRig::write_instances`].
    instances: Mutex<FrameInstances>,
    instance_set: vk::DescriptorSet,
    // Kept alive for the frame set; never read on the CPU.
    _frame_pool: DescriptorPool,
    _uniforms: Buffer,
    _lights: ([TexelBuffer; 3], Buffer),
    _shadow_map: Image,
    _shadow_sampler: Sampler,
    _raw_depth_sampler: Sampler,
    _dfg: coal_vk::dfg::DfgLut,
    _cache: PipelineCache,
}

impl ForwardRig {
    fn new(device: &Arc<Device>) -> Result<ForwardRig, CliError> {
        let cache = PipelineCache::new(device, None)?;
        let shaders = ShaderLibrary::builtin();
        let mut forward = ForwardPass::new(device, &shaders)?;
        let pipeline =
            forward.pipeline(&shaders, &cache, HDR, coal_vk::passes::forward::ALL_SHADOW_FILTERS)?;
        let gpu = GpuScene::upload(device, &grid_assets(), forward.material_layout.raw)?;
        let uniforms = Buffer::new(
            device,
            BufferDesc::upload(
                std::mem::size_of::<FrameUniforms>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
            )
            .name("bench frame uniforms"),
        )?;
        let shadow_map = Image::new(device, ImageDesc::depth(1, 1, DEPTH_FORMAT).name("bench shadow map"))?;
        let shadow_sampler = Sampler::new(
            device,
            SamplerDesc { compare: Some(vk::CompareOp::LESS_OR_EQUAL), ..SamplerDesc::LINEAR_CLAMP },
            "bench shadow sampler",
        )?;
        let frame_pool = DescriptorPool::new(
            device,
            2,
            &[
                vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: 2 },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 2 },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_TEXEL_BUFFER, descriptor_count: 3 },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    descriptor_count: 7,
                },
            ],
            "bench frame set pool",
        )?;
        let frame_set = frame_pool.allocate(forward.frame_layout.raw, "bench frame set")?;
        let instance_set = frame_pool.allocate(forward.instance_layout.raw, "bench instance set")?;
        let instances = FrameInstances::new(device, "bench")?;
        instances.write_set(instance_set);
        let raw_depth_sampler = Sampler::new(device, SamplerDesc::NEAREST_CLAMP, "bench raw depth sampler")?;
        let dfg = coal_vk::dfg::DfgLut::generate(device, &shaders)?;
        // Bound, never read: the rig records and never submits.
        let texels = |name: &str, format: vk::Format, bytes: u64| {
            let size = (std::mem::size_of::<GpuLight>() as u64).max(bytes);
            TexelBuffer::new(
                device,
                BufferDesc::gpu(size, vk::BufferUsageFlags::empty()).name(name),
                format,
                bytes,
            )
        };
        let lights = [
            texels("bench lights", vk::Format::R32G32B32A32_SFLOAT, 16)?,
            texels("bench light grid", vk::Format::R32G32B32A32_UINT, 16)?,
            texels("bench light indices", vk::Format::R32_UINT, 4)?,
        ];
        let shadow_views = Buffer::new(
            device,
            BufferDesc::upload(SHADOW_VIEWS_BYTES, vk::BufferUsageFlags::UNIFORM_BUFFER)
                .name("bench shadow views"),
        )?;
        let contents = FrameSetContents {
            uniforms: uniforms.raw,
            lights: lights[0].view,
            clusters: [lights[1].view, lights[2].view],
            shadow_views: shadow_views.raw,
            shadow_maps: [None, None],
            fallback: shadow_map.view,
            samplers: [shadow_sampler.raw, raw_depth_sampler.raw, shadow_sampler.raw],
            dfg: (dfg.image.view, dfg.sampler.raw),
        };
        write_frame_set(device, frame_set, &contents);
        Ok(ForwardRig {
            device: device.clone(),
            forward,
            pipeline,
            gpu,
            frame_set,
            instances: Mutex::new(instances),
            instance_set,
            _frame_pool: frame_pool,
            _uniforms: uniforms,
            _lights: (lights, shadow_views),
            _shadow_map: shadow_map,
            _shadow_sampler: shadow_sampler,
            _raw_depth_sampler: raw_depth_sampler,
            _dfg: dfg,
            _cache: cache,
        })
    }

    /// Writes `frame`'s instance records and `list`'s instances, as the renderer does before
    /// recording a frame: call before recording `list`, and not while a recording of another
    /// list is to be used (the set is rewritten).
    fn write_instances(&self, frame: &FrameScene, list: &DisplayList) -> Result<(), CliError> {
        let mut instances = self.instances.lock().unwrap_or_else(|e| e.into_inner());
        instances.write(frame, std::slice::from_ref(list), None)?;
        instances.write_set(self.instance_set);
        Ok(())
    }

    /// Records `list` whole into `cmd` through the forward pass, as a renderer worker does
    /// (its instances written by [`ForwardRig::write_instances`]).
    fn record_list(
        &self,
        cmd: vk::CommandBuffer,
        list: &DisplayList,
        chunk: &coal_engine::display_list::Chunk,
    ) -> Result<(), CliError> {
        begin_secondary(&self.device, cmd, &[HDR], DEPTH_FORMAT)?;
        let instances = InstanceBinding { set: self.instance_set, first: 0 };
        self.forward.record_chunk(
            cmd,
            self.pipeline,
            self.frame_set,
            instances,
            &self.gpu,
            list,
            chunk,
            EXTENT,
        );
        end(&self.device, cmd)
    }

    /// The floor: the same binds and dynamic state once, then per draw only the indexed draw of
    /// its instance (`first_instance`: the draw's entry in the instance buffers).
    fn record_floor(&self, cmd: vk::CommandBuffer, draws: usize) -> Result<(), CliError> {
        let d = &self.device.raw;
        let layout = self.forward.layout();
        let mesh = self.gpu.mesh(coal_engine::frame::MeshId(0)).expect("the grid has a mesh");
        begin_secondary(&self.device, cmd, &[HDR], DEPTH_FORMAT)?;
        // SAFETY: `cmd` is recording inside the forward pass's formats; every handle is the
        // rig's, and the push-constant range matches the forward layout.
        unsafe {
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
            d.cmd_set_cull_mode(cmd, vk::CullModeFlags::BACK);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layout,
                0,
                &[self.frame_set],
                &[],
            );
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layout,
                2,
                &[self.instance_set],
                &[],
            );
            d.cmd_set_viewport(
                cmd,
                0,
                &[vk::Viewport {
                    x: 0.0,
                    y: 0.0,
                    width: EXTENT.width as f32,
                    height: EXTENT.height as f32,
                    min_depth: 0.0,
                    max_depth: 1.0,
                }],
            );
            d.cmd_set_scissor(cmd, 0, &[vk::Rect2D { offset: vk::Offset2D::default(), extent: EXTENT }]);
            d.cmd_set_front_face(cmd, vk::FrontFace::COUNTER_CLOCKWISE);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layout,
                1,
                &[self.gpu.material_set(coal_engine::frame::MaterialId(0)).expect("the grid has a material")],
                &[],
            );
            d.cmd_bind_vertex_buffers(cmd, 0, &[mesh.vertices.raw], &[0]);
            d.cmd_bind_index_buffer(cmd, mesh.indices.raw, 0, vk::IndexType::UINT32);
            for i in 0..draws as u32 {
                d.cmd_draw_indexed(cmd, mesh.index_count, 1, 0, 0, i);
            }
        }
        end(&self.device, cmd)
    }
}

/// Table 1's figures at one draw count: spreads over the rounds, in ms.
struct FloorRow {
    draws: usize,
    culled: usize,
    build: Spread,
    floor: Spread,
    list: Spread,
}

/// `n` draws divided by `scale` (at least one): `--scale` shrinks every table for smoke runs.
fn scaled(n: usize, scale: usize) -> usize {
    (n / scale.max(1)).max(1)
}

fn floor_table(rig: &ForwardRig, rounds: usize, scale: usize) -> Result<(String, f64), CliError> {
    let mut pool = CommandPool::new(&rig.device)?;
    let mut rows = Vec::new();
    for n in FLOOR_DRAWS.map(|n| scaled(n, scale)) {
        let frame = grid_frame(n);
        let (mut build, mut floor, mut list_times) = (Vec::new(), Vec::new(), Vec::new());
        let mut culled = 0;
        // Both paths draw the same instances: the list's, written once.
        rig.write_instances(&frame, &forward_list(&frame, false))?;
        // Round 0 is the warm-up; the two paths alternate so drift hits both alike.
        for round in 0..=rounds {
            let t = Instant::now();
            let list = forward_list(&frame, false);
            let built = t.elapsed();
            culled = list.culled;
            let chunk = list.chunks(1).remove(0);

            pool.reset()?;
            let cmd = pool.next(vk::CommandBufferLevel::SECONDARY)?;
            let t = Instant::now();
            rig.record_floor(cmd, n)?;
            let floor_time = t.elapsed();

            pool.reset()?;
            let cmd = pool.next(vk::CommandBufferLevel::SECONDARY)?;
            let t = Instant::now();
            rig.record_list(cmd, &list, &chunk)?;
            let list_time = t.elapsed();
            if round > 0 {
                build.push(built);
                floor.push(floor_time);
                list_times.push(list_time);
            }
        }
        rows.push(FloorRow {
            draws: n,
            culled,
            build: Spread::of_ms(&build),
            floor: Spread::of_ms(&floor),
            list: Spread::of_ms(&list_times),
        });
    }
    let mut out = String::from(
        "1. recording floor: raw ash (binds once, then a vkCmdDrawIndexed of its instance per draw) \
         against the display-list path (ForwardPass::record_chunk), one secondary, begin..end\n",
    );
    out += "   draws: unit cubes on a grid the camera sees whole, so the frustum culls nothing; the list \
            is built without instancing (a call per draw; table 6 has it on)\n";
    out += "   times per draw: median (min-max) over the rounds, ns; list over floor with its range\n";
    out += &format!(
        "{:>9} {:>7} {:>24} {:>24} {:>14}  {}\n",
        "draws", "culled", "floor ns/draw", "list ns/draw", "list build ms", "list over floor"
    );
    for r in &rows {
        let per_draw = |s: &Spread| {
            let k = 1e6 / r.draws.max(1) as f64;
            Spread { min: s.min * k, median: s.median * k, max: s.max * k }
        };
        out += &format!(
            "{:>9} {:>7} {:>24} {:>24} {:>14.2}  {}\n",
            r.draws,
            r.culled,
            per_draw(&r.floor).to_string(),
            per_draw(&r.list).to_string(),
            r.build.median,
            ratio(&r.floor, &r.list)
        );
    }
    let last = rows.last().map_or(0.0, |r| r.list.median / r.floor.median.max(1e-12));
    out += &format!(
        "   goal: display-list path at most 1.3x the floor at {} draws: {last:.2}x ({})\n",
        scaled(FLOOR_DRAWS[2], scale),
        if last <= 1.3 { "met" } else { "not met" }
    );
    Ok((out, last))
}

/// One renderer of the scaling table and what its frames measured.
struct ScalingRun {
    workers: usize,
    renderer: Renderer,
    target: HeadlessTarget,
    record: Vec<Duration>,
    whole: Vec<Duration>,
    secondaries: (usize, usize),
}

impl ScalingRun {
    /// Renders one frame and waits for it; keeps its times when `keep`.
    fn frame(&mut self, device: &Device, frame: &FrameScene, keep: bool) -> Result<(), CliError> {
        self.renderer.begin_frame()?;
        let t = Instant::now();
        let value = self.renderer.render(frame, &self.target.frame_target())?;
        device.wait_for(value)?;
        let whole = t.elapsed();
        self.target.rendered();
        let stats = self.renderer.stats();
        let forward = stats.passes.iter().position(|p| p == "forward").map_or(0, |i| stats.secondaries[i]);
        self.secondaries = (forward, stats.secondaries.iter().sum());
        if keep {
            self.record.push(stats.record_time);
            self.whole.push(whole);
        }
        Ok(())
    }
}

fn scaling_table(device: &Arc<Device>, rounds: usize, scale: usize) -> Result<(String, f64), CliError> {
    let scaling_draws = scaled(SCALING_DRAWS, scale);
    let frame = grid_frame(scaling_draws);
    let mut runs = Vec::new();
    for workers in [1, 2] {
        let mut renderer = Renderer::with_workers(
            device,
            ShaderLibrary::builtin(),
            PipelineCache::new(device, None)?,
            workers,
        )?;
        renderer.upload(&grid_assets())?;
        // A draw call per draw: with instancing the grid would be one call, nothing to share.
        renderer.settings.instancing = false;
        let target = HeadlessTarget::new(device, EXTENT.width, EXTENT.height, vk::Format::R8G8B8A8_SRGB)?;
        runs.push(ScalingRun {
            workers,
            renderer,
            target,
            record: Vec::new(),
            whole: Vec::new(),
            secondaries: (0, 0),
        });
    }
    // Two warm-up frames each (one per frame slot: transient images, pipelines, JIT), then
    // the renderers take turns so a noisy moment of the machine hits both alike.
    for round in 0..rounds + 2 {
        for run in &mut runs {
            run.frame(device, &frame, round >= 2)?;
        }
    }
    let mut out = format!(
        "2. worker threads: Renderer::with_workers on {scaling_draws} draws (one forward list) into {}x{}, \
         default settings but instancing=off, frames alternating between the two renderers\n",
        EXTENT.width, EXTENT.height
    );
    out += &format!(
        "{:>8} {:>22} {:>24} {:>24}  {}\n",
        "workers", "secondaries (forward)", "record ms", "whole frame ms", "1 worker's record over this"
    );
    let base = Spread::of_ms(&runs[0].record);
    let mut speedup = 0.0;
    for run in &mut runs {
        run.renderer.finish()?;
        let record = Spread::of_ms(&run.record);
        speedup = base.median / record.median.max(1e-12);
        out += &format!(
            "{:>8} {:>22} {:>24} {:>24}  {}\n",
            run.workers,
            format!("{} ({})", run.secondaries.1, run.secondaries.0),
            record.to_string(),
            Spread::of_ms(&run.whole).to_string(),
            if run.workers == 1 { "-".to_owned() } else { ratio(&record, &base) }
        );
    }
    let best = |run: &ScalingRun| run.record.iter().copied().min().unwrap_or_default().as_secs_f64();
    out += &format!(
        "   record: every pass's secondaries on the workers (FrameStats::record_time); whole frame: \
         plan + record + submit + wait. Speedup of the fastest rounds: {:.2}x\n",
        best(&runs[0]) / best(&runs[1]).max(1e-12)
    );
    out += &format!(
        "   goal: 2-thread recording speedup 1.7x: {speedup:.2}x ({})\n",
        if speedup >= 1.7 { "met" } else { "not met" }
    );
    Ok((out, speedup))
}

fn granularity_table(rig: &ForwardRig, rounds: usize, scale: usize) -> Result<String, CliError> {
    let granularity_draws = scaled(GRANULARITY_DRAWS, scale);
    let device = &rig.device;
    let workers = thread_pool(2)?;
    let pools: Vec<Mutex<CommandPool>> =
        (0..2).map(|_| CommandPool::new(device).map(Mutex::new)).collect::<Result<_, _>>()?;
    let mut primary_pool = CommandPool::new(device)?;
    let color =
        Image::new(device, ImageDesc::color_target(EXTENT.width, EXTENT.height, HDR).name("bench hdr"))?;
    let depth =
        Image::new(device, ImageDesc::depth(EXTENT.width, EXTENT.height, DEPTH_FORMAT).name("bench depth"))?;
    let frame = grid_frame(granularity_draws);
    let list = forward_list(&frame, false);
    rig.write_instances(&frame, &list)?;
    let mut out = format!(
        "3. granularity: {granularity_draws} draws split with DisplayList::chunks(n), one secondary per chunk \
         on 2 workers, then a primary that executes them in a rendering scope (recorded, not submitted)\n"
    );
    out += "   the splits take turns round by round; frame ms: median (min-max) over the rounds\n";
    out += &format!("{:>12} {:>24} {:>12} {:>14}\n", "secondaries", "frame ms", "ns/draw", "draws/chunk");
    let splits: Vec<_> = GRANULARITY_SPLITS.iter().map(|&split| list.chunks(split)).collect();
    let mut times: Vec<Vec<Duration>> = vec![Vec::new(); splits.len()];
    for round in 0..=rounds {
        for (chunks, times) in splits.iter().zip(&mut times) {
            for pool in &pools {
                pool.lock().unwrap_or_else(|e| e.into_inner()).reset()?;
            }
            primary_pool.reset()?;
            let primary = primary_pool.next(vk::CommandBufferLevel::PRIMARY)?;
            let t = Instant::now();
            let secondaries: Vec<vk::CommandBuffer> = workers.install(|| {
                chunks
                    .par_iter()
                    .map(|chunk| {
                        let worker = rayon::current_thread_index().unwrap_or(0) % pools.len();
                        let mut pool = pools[worker].lock().unwrap_or_else(|e| e.into_inner());
                        let cmd = pool.next(vk::CommandBufferLevel::SECONDARY)?;
                        rig.record_list(cmd, &list, chunk)?;
                        Ok(cmd)
                    })
                    .collect::<Result<_, CliError>>()
            })?;
            execute_in_primary(device, primary, &color, &depth, &secondaries)?;
            if round > 0 {
                times.push(t.elapsed());
            }
        }
    }
    for (chunks, times) in splits.iter().zip(&times) {
        let spread = Spread::of_ms(times);
        out += &format!(
            "{:>12} {:>24} {:>12.1} {:>14}\n",
            chunks.len(),
            spread.to_string(),
            spread.median * 1e6 / granularity_draws.max(1) as f64,
            granularity_draws / chunks.len()
        );
    }
    Ok(out)
}

/// Records `primary`: a rendering scope on `color` and `depth` executing `secondaries`.
fn execute_in_primary(
    device: &Device,
    primary: vk::CommandBuffer,
    color: &Image,
    depth: &Image,
    secondaries: &[vk::CommandBuffer],
) -> Result<(), CliError> {
    let colors = [vk::RenderingAttachmentInfo::default()
        .image_view(color.view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)];
    let depth = vk::RenderingAttachmentInfo::default()
        .image_view(depth.view)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::DONT_CARE);
    let info = vk::RenderingInfo::default()
        .flags(vk::RenderingFlags::CONTENTS_SECONDARY_COMMAND_BUFFERS)
        .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent: color.extent() })
        .layer_count(1)
        .color_attachments(&colors)
        .depth_attachment(&depth);
    // SAFETY: the primary comes from a reset pool; the secondaries were recorded for these
    // formats. It is never submitted, so the attachments' layouts are not transitioned.
    unsafe {
        device
            .raw
            .begin_command_buffer(primary, &vk::CommandBufferBeginInfo::default())
            .map_err(call("vkBeginCommandBuffer"))?;
        device.raw.cmd_begin_rendering(primary, &info);
        device.raw.cmd_execute_commands(primary, secondaries);
        device.raw.cmd_end_rendering(primary);
    }
    end(device, primary)
}

/// Table 5, first half: the demo scene's transient images after one 1920x1080 frame.
fn demo_transients(device: &Arc<Device>) -> Result<String, CliError> {
    let loaded = coal_runtime::scenes::demo_scene()?;
    let mut renderer = Renderer::with_default_caches(device)?;
    renderer.upload(&loaded.scene.assets)?;
    let (width, height) = (1920, 1080);
    let mut target = HeadlessTarget::new(device, width, height, vk::Format::R8G8B8A8_SRGB)?;
    renderer.begin_frame()?;
    let value = renderer.render(&loaded.frame(width as f32 / height as f32), &target.frame_target())?;
    device.wait_for(value)?;
    target.rendered();
    let passes = renderer.stats().passes.len();
    let sets = renderer.transient_memory();
    let memory = sets.iter().max_by_key(|m| m.images).copied().unwrap_or_default();
    renderer.finish()?;
    let mib = |bytes: u64| bytes as f64 / (1 << 20) as f64;
    let slots = coal_vk::renderer::FRAMES_IN_FLIGHT;
    let all: u64 = if renderer.share_transients { memory.bytes } else { memory.bytes * slots as u64 };
    Ok(format!(
        "   transient images of the demo scene at {width}x{height} after one frame ({passes} passes): transient \
         {:.1} MiB, aliased {:.1} MiB per frame ({} images; groups sharing memory: {}); {slots} frame slots {}: \
         {:.1} MiB in all, {:.1} MiB per slot\n",
        mib(memory.unaliased_bytes),
        mib(memory.bytes),
        memory.images,
        memory.groups,
        if renderer.share_transients { "sharing one set" } else { "with a set each" },
        mib(all),
        mib(all) / slots as f64,
    ))
}

/// `coal bench record`: the six recording tables (see the module doc); `rounds` per figure.
pub fn record(rounds: usize, scale: usize) -> Result<String, CliError> {
    let rounds = rounds.max(1);
    let started = Instant::now();
    let instance =
        Instance::new(&InstanceDesc { validation: Validation::from_env(), surface_extensions: Vec::new() })?;
    let (messages, validated) = (instance.messages(), instance.validation_enabled());
    let device = Device::new(instance, &DeviceDesc::from_env())?;
    let rig = ForwardRig::new(&device)?;
    // First, while the heap holds little freed memory that a new pool could reuse unseen.
    let memory = command_memory::measure(&rig, scaled(MEMORY_DRAWS, scale))?;

    let mut out = format!(
        "command recording on {} (median of {rounds} rounds after 1 warm-up{})\n\n",
        device.name(),
        if scale > 1 { format!("; every draw count divided by {scale}") } else { String::new() }
    );
    let (floor, ratio) = floor_table(&rig, rounds, scale)?;
    out += &floor;
    out += "\n";
    let (scaling, speedup) = scaling_table(&device, rounds, scale)?;
    out += &scaling;
    out += "\n";
    out += &granularity_table(&rig, rounds, scale)?;
    out += "\n";
    let workload = renderpass::run(&device, rounds.min(5), scaled(renderpass::DRAWS, scale))?;
    out += &workload.report;
    out += "\n";
    out += "5. memory\n";
    out += &demo_transients(&device)?;
    out += &memory;
    out += "\n";
    let copies = scaled(instanced::COPIES, scale);
    let (instanced, [record_off, record_on]) = instanced::table(&device, rounds, copies)?;
    out += &instanced;
    out += &format!("\n(total benchmark time {:.1} s)\n", started.elapsed().as_secs_f64());
    out += &format!(
        "headline: floor ratio at {} draws {ratio:.2}x (goal <= 1.3x); 2-thread recording speedup \
         {speedup:.2}x (goal 1.7x); wgpu renderpass workload record {:.2} ms on 1 thread, {:.2} ms on 2; \
         {copies} copies recorded in {record_off:.3} ms without instancing, {record_on:.3} ms with\n",
        scaled(FLOOR_DRAWS[2], scale),
        ms(workload.record_single),
        ms(workload.record_multi)
    );
    drop(rig);
    drop(device);
    if validated {
        coal_runtime::check_validation(&messages)?;
    }
    Ok(out)
}
