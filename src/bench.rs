//! `coal bench ...`: benchmarks that print what they measured (no timed assertions in tests).

use crate::scenes::single_mesh_scene;
use crate::CliError;
use coal_engine::glam::Vec3;
use coal_engine::MeshData;
use coal_vk::context::{Device, DeviceDesc, Instance, InstanceDesc, Validation};
use coal_vk::pipelines::PipelineCache;
use coal_vk::renderer::{FrameTarget, Renderer};
use coal_vk::sync::ImageAccess;
use coal_vk::targets::HeadlessTarget;
use coal_vk::{vk, ShaderLibrary};
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Times of one start-up of the renderer.
#[derive(Clone, Copy, Debug, Default)]
pub struct StartupTimes {
    /// Shader compilation or SPIR-V cache reads, plus module and layout creation.
    pub shaders: Duration,
    /// Graphics pipeline creation through the pipeline cache.
    pub pipelines: Duration,
    /// The first 64x64 frame of a cube, submitted and waited for: drivers that compile
    /// pipelines lazily (lavapipe JIT-compiles at first draw) pay here instead.
    pub first_frame: Duration,
}

fn startup(device: &Arc<Device>, cache_dir: &Path) -> Result<StartupTimes, CliError> {
    let t0 = Instant::now();
    let shaders = ShaderLibrary::builtin().with_cache_dir(Some(cache_dir.join("spirv")));
    let cache = PipelineCache::new(device, Some(cache_dir.join("pipeline_cache.bin")))?;
    let mut renderer = Renderer::new(device, shaders, cache)?;
    let t1 = Instant::now();
    renderer.prepare(vk::Format::R8G8B8A8_SRGB)?;
    let t2 = Instant::now();
    let scene = single_mesh_scene(
        MeshData::cuboid(Vec3::splat(0.5)),
        Vec3::new(-1.0, -0.7, -1.0),
        Vec3::new(0.3, -1.0, -0.4),
    );
    renderer.upload(&scene.assets)?;
    let mut target = HeadlessTarget::new(device, 64, 64, vk::Format::R8G8B8A8_SRGB)?;
    let t3 = Instant::now();
    renderer.begin_frame()?;
    let value = renderer.render(
        &scene.frame,
        &FrameTarget {
            color: target.target(),
            before: target.access,
            after: ImageAccess::TransferSrc,
            wait: None,
            signal: None,
        },
    )?;
    device.wait_for(value)?;
    let t4 = Instant::now();
    target.access = ImageAccess::TransferSrc;
    // Dropping the renderer saves the pipeline cache for the warm start.
    drop(renderer);
    Ok(StartupTimes { shaders: t1 - t0, pipelines: t2 - t1, first_frame: t4 - t3 })
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// `coal bench pipelines`: renderer start-up with empty caches (cold) against the same start
/// with the SPIR-V and pipeline caches a previous start wrote (warm), median of `rounds`.
pub fn pipelines(rounds: usize) -> Result<String, CliError> {
    let device = Device::new(
        Instance::new(&InstanceDesc { validation: Validation::Off, surface_extensions: Vec::new() })?,
        &DeviceDesc::from_env(),
    )?;
    let (mut cold, mut warm) = (Vec::new(), Vec::new());
    for round in 0..rounds.max(1) {
        let dir = std::env::temp_dir().join(format!("coal-bench-pipelines-{}-{round}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        cold.push(startup(&device, &dir)?);
        warm.push(startup(&device, &dir)?);
        let _ = std::fs::remove_dir_all(&dir);
    }
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let row = |name: &str, f: fn(&StartupTimes) -> Duration| {
        let c = median(cold.iter().map(f).collect());
        let w = median(warm.iter().map(f).collect());
        format!("{name:<28} {:>10.2} {:>10.2} {:>8.1}x\n", ms(c), ms(w), ms(c) / ms(w).max(1e-6))
    };
    let mut out = format!("renderer start-up on {} (median of {} rounds)\n", device.name(), rounds.max(1));
    out += &format!("{:<28} {:>10} {:>10} {:>9}\n", "phase", "cold ms", "warm ms", "speedup");
    out += &row("shaders (compile | cache)", |t| t.shaders);
    out += &row("pipelines (create | cache)", |t| t.pipelines);
    out += &row("first frame (64x64 cube)", |t| t.first_frame);
    out += &row("total", |t| t.shaders + t.pipelines + t.first_frame);
    Ok(out)
}
