//! `coal bench pipelines`: renderer start-up with cold against warm SPIR-V and pipeline caches.

use coal_engine::bench_stats::{ratio, Spread};
use coal_engine::glam::Vec3;
use coal_engine::MeshData;
use coal_runtime::scenes::single_mesh_scene;
use coal_runtime::CliError;
use coal_vk::context::{Device, DeviceDesc, Instance, InstanceDesc, Validation};
use coal_vk::pipelines::PipelineCache;
use coal_vk::renderer::Renderer;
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
    renderer.upload(&scene.scene.assets)?;
    let mut target = HeadlessTarget::new(device, 64, 64, vk::Format::R8G8B8A8_SRGB)?;
    let t3 = Instant::now();
    renderer.begin_frame()?;
    let value = renderer.render(&scene.frame(1.0), &target.frame_target())?;
    device.wait_for(value)?;
    let t4 = Instant::now();
    target.rendered();
    // Dropping the renderer saves the pipeline cache for the warm start.
    drop(renderer);
    Ok(StartupTimes { shaders: t1 - t0, pipelines: t2 - t1, first_frame: t4 - t3 })
}

/// `coal bench pipelines`: renderer start-up with empty caches (cold) against the same start
/// with the SPIR-V and pipeline caches a previous start wrote (warm), alternating, `rounds` of
/// each; Mesa's own shader cache is off so a cold start really compiles.
pub fn pipelines(rounds: usize) -> Result<String, CliError> {
    // Before the driver loads: otherwise Mesa's disk cache turns every cold start after the
    // first into a cache hit that Coal's caches do not explain.
    std::env::set_var("MESA_SHADER_CACHE_DISABLE", "true");
    let instance =
        Instance::new(&InstanceDesc { validation: Validation::from_env(), surface_extensions: Vec::new() })?;
    let messages = instance.messages();
    let validated = instance.validation_enabled();
    let device = Device::new(instance, &DeviceDesc::from_env())?;
    let (mut cold, mut warm) = (Vec::new(), Vec::new());
    for round in 0..rounds.max(1) {
        let dir = std::env::temp_dir().join(format!("coal-bench-pipelines-{}-{round}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        cold.push(startup(&device, &dir)?);
        warm.push(startup(&device, &dir)?);
        let _ = std::fs::remove_dir_all(&dir);
    }
    let row = |name: &str, f: fn(&StartupTimes) -> Duration| {
        let c = Spread::of_ms(&cold.iter().map(f).collect::<Vec<_>>());
        let w = Spread::of_ms(&warm.iter().map(f).collect::<Vec<_>>());
        format!("{name:<28} {:>24} {:>24}  cold is {}\n", c.to_string(), w.to_string(), ratio(&w, &c))
    };
    let mut out = format!(
        "renderer start-up on {} ({} rounds, cold and warm alternating; median (min-max) ms; MESA_SHADER_CACHE_DISABLE=true)\n",
        device.name(),
        rounds.max(1)
    );
    out += &format!("{:<28} {:>24} {:>24}\n", "phase", "cold ms", "warm ms");
    out += &row("shaders (compile | cache)", |t| t.shaders);
    out += &row("pipelines (create | cache)", |t| t.pipelines);
    out += &row("first frame (64x64 cube)", |t| t.first_frame);
    out += &row("total", |t| t.shaders + t.pipelines + t.first_frame);
    drop(device);
    if validated {
        coal_runtime::check_validation(&messages)?;
    }
    Ok(out)
}
