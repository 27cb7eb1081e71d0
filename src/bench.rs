//! `coal bench ...`: benchmarks that print what they measured (no timed assertions in tests).

use crate::bench_stats::{alternate, ratio, Spread};
use crate::scenes::single_mesh_scene;
use crate::CliError;
use coal_engine::glam::Vec3;
use coal_engine::MeshData;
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
        crate::check_validation(&messages)?;
    }
    Ok(out)
}

/// One file the asset benchmark loads.
enum AssetJob {
    Obj(std::path::PathBuf),
    Texture(std::path::PathBuf),
}

/// Writes `count` procedural `size` x `size` PNGs (noise over gradients, so they do not
/// compress to nothing) into `dir`.
fn generate_textures(dir: &Path, count: usize, size: u32) -> Result<Vec<std::path::PathBuf>, CliError> {
    std::fs::create_dir_all(dir).map_err(|e| CliError::Input(format!("{}: {e}", dir.display())))?;
    let mut paths = Vec::with_capacity(count);
    for i in 0..count {
        let path = dir.join(format!("generated_{i}_{size}.png"));
        if !path.exists() {
            let mut state = 0x9e37_79b9_u32.wrapping_mul(i as u32 + 1);
            let image = image::RgbaImage::from_fn(size, size, |x, y| {
                // xorshift noise on top of a gradient: realistic PNG compression ratios.
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                let n = (state & 31) as u8;
                image::Rgba([
                    (x * 255 / size) as u8 ^ n,
                    (y * 255 / size) as u8,
                    ((x + y + i as u32 * 40) & 255) as u8 ^ n,
                    255,
                ])
            });
            image.save(&path).map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
        }
        paths.push(path);
    }
    Ok(paths)
}

/// `coal bench assets`: decode the demo's OBJ and texture plus `count` generated `size`-square
/// PNGs (decode, mip chain) on rayon pools of 1 and 2 threads; median of `rounds`.
pub fn assets(count: usize, size: u32, rounds: usize) -> Result<String, CliError> {
    use coal_engine::texture::{load_texture, ColorSpace};
    use rayon::prelude::*;
    let spot = crate::scenes::assets_dir().join("spot");
    let generated = generate_textures(&std::env::temp_dir().join("coal-bench-assets"), count, size)?;
    let mut jobs = vec![
        AssetJob::Obj(spot.join("spot_triangulated.obj")),
        AssetJob::Texture(spot.join("spot_texture.png")),
    ];
    jobs.extend(generated.into_iter().map(AssetJob::Texture));
    let file_size = |j: &AssetJob| match j {
        AssetJob::Obj(p) | AssetJob::Texture(p) => std::fs::metadata(p).map_or(0, |m| m.len()),
    };
    // Largest first, one file per task: the greedy schedule that keeps both threads busy.
    jobs.sort_by_key(|j| std::cmp::Reverse(file_size(j)));
    let bytes: u64 = jobs.iter().map(file_size).sum();
    let load_all = || -> Result<(), CliError> {
        jobs.par_iter().with_max_len(1).try_for_each(|job| match job {
            AssetJob::Obj(p) => coal_engine::load_obj(p).map(|_| ()),
            AssetJob::Texture(p) => load_texture(p, ColorSpace::Srgb).map(|_| ()),
        })?;
        Ok(())
    };
    let mut out = format!(
        "asset loading: Spot OBJ + texture and {count} generated {size}x{size} PNGs ({:.1} MB on disk), \
         decode + mip chain, {} rounds alternating 1 and 2 threads; median (min-max)\n",
        bytes as f64 / 1e6,
        rounds.max(1)
    );
    let pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| CliError::Input(format!("cannot start {threads} threads: {e}")))
    };
    let (one, two) = (pool(1)?, pool(2)?);
    let timed = |pool: &rayon::ThreadPool| -> Result<Duration, CliError> {
        let t = Instant::now();
        pool.install(load_all)?;
        Ok(t.elapsed())
    };
    let samples = alternate(rounds, &mut [&mut || timed(&one), &mut || timed(&two)])?;
    let spreads: Vec<Spread> = samples.iter().map(|s| Spread::of_ms(s)).collect();
    out += &format!("{:>8} {:>24} {:>10}  {}\n", "threads", "ms", "MB/s", "1 thread over this");
    for (threads, spread) in [1, 2].into_iter().zip(&spreads) {
        out += &format!(
            "{threads:>8} {:>24} {:>10.1}  {}\n",
            spread.to_string(),
            bytes as f64 / 1e3 / spread.median,
            if threads == 1 { "-".to_owned() } else { ratio(spread, &spreads[0]) }
        );
    }
    Ok(out)
}

/// `coal bench editor`: the editor on `scene` (the demo) at `size`, `frames` frames after
/// [`coal_editor::BENCH_WARM_UP`] warm-up ones, with the first entity that draws selected (so its gizmo and bounds are drawn);
/// prints the mean time of every stage and the UI's share of the frame.
pub fn editor(scene: Option<std::path::PathBuf>, size: (u32, u32), frames: u32) -> Result<String, CliError> {
    let config = std::env::temp_dir().join(format!("coal-bench-editor-{}", std::process::id()));
    let report = coal_editor::run(&coal_editor::EditOptions {
        scene: Some(scene.unwrap_or_else(crate::scenes::demo_scene_path)),
        size,
        frames: Some(frames + coal_editor::BENCH_WARM_UP),
        screenshot: None,
        validation: Validation::from_env(),
        settings: Default::default(),
        vsync: false,
        trace: None,
        report: None,
        config_dir: Some(config.clone()),
        bench: true,
        select: None,
    })
    .map_err(|e| match e {
        coal_editor::EditError::Validation(n) => CliError::Validation(n),
        e => CliError::Input(format!("coal bench editor: {e}")),
    })?;
    let _ = std::fs::remove_dir_all(&config);
    let get = |name: &str| report.timings.iter().find(|(n, _)| n == name).map_or(0.0, |(_, ms)| ms.median);
    let frame = get("frame");
    let ui: f64 = report.timings.iter().filter(|(n, _)| n.starts_with("ui:")).map(|(_, ms)| ms.median).sum();
    let mut out = format!(
        "editor at {}x{}, {} frames after {} warm-up ones, the first drawing entity selected; ms: median (min-max) over the frames\n",
        size.0,
        size.1,
        frames,
        coal_editor::BENCH_WARM_UP
    );
    for (name, ms) in &report.timings {
        out += &format!("  {name:<40} {:>24} ms\n", ms.to_string());
    }
    out += &format!(
        "UI (egui run + tessellation + UI pass record/submit + UI pass on the GPU), medians: {ui:.2} ms of {frame:.2} ms = {:.1}% (goal < 10%: {})\n",
        100.0 * ui / frame.max(1e-9),
        if ui < 0.1 * frame { "met" } else { "NOT met" }
    );
    Ok(out)
}
