//! The `coal` command line.

use clap::{Parser, Subcommand};
use coal::{bench, headless, parse_size, validation, view, CliError};
use coal_engine::settings::RenderSettings;
use coal_vk::vk;
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "coal", version, about = "Coal: a real-time 3D engine on raw Vulkan")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render headless and write a PNG (the demo scene unless --obj is given).
    Render {
        /// Render this OBJ alone, auto-framed, with default lighting.
        #[arg(long)]
        obj: Option<PathBuf>,
        /// Render this scene file (RON) instead of the built-in demo.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Build the scene with this Lua script (its entity scripts run every frame).
        #[arg(long)]
        script: Option<PathBuf>,
        /// Where to write the PNG.
        #[arg(long, default_value = "coal.png")]
        out: PathBuf,
        /// Image size, WIDTHxHEIGHT.
        #[arg(long, default_value = "256x256", value_parser = parse_size)]
        size: (u32, u32),
        /// Number of frames to render (the last is written).
        #[arg(long, default_value_t = 1)]
        frames: u32,
        /// Colour format of the target: rgba8, rgba16f or rgba32f.
        #[arg(long, default_value = "rgba8")]
        format: String,
        /// Turn the validation layer on; exit with status 3 if it reports an error.
        #[arg(long)]
        validate: bool,
        /// Override a render setting, KEY=VALUE (repeatable): path, shadows, bloom, exposure, ...
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Write a Chrome trace (Perfetto, chrome://tracing) of the frames to this file.
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Render to RGBA32F, read back every pass's output, and exit with status 4 naming the
        /// first pass that wrote a NaN or an infinity.
        #[arg(long)]
        check_finite: bool,
    },
    /// Print the compiled render graph of a scene: passes in order, their inputs, outputs and
    /// barriers, and the passes culled for this scene.
    Graph {
        /// The scene file (the demo scene by default).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Plan for this output size, WIDTHxHEIGHT.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// Override a render setting, KEY=VALUE (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// The editor: docked panels over the scene (the demo scene unless a file is given).
    Edit {
        /// The scene file (RON) to open; the built-in demo scene by default.
        scene: Option<PathBuf>,
        /// Start with an empty scene instead of the demo.
        #[arg(long, conflicts_with = "scene")]
        empty: bool,
        /// Initial window size, WIDTHxHEIGHT.
        #[arg(long, default_value = "1280x800", value_parser = parse_size)]
        size: (u32, u32),
        /// Exit after this many frames (counted once the scene has loaded).
        #[arg(long)]
        frames: Option<u32>,
        /// With --frames: write what the window shows after the last frame to this PNG.
        #[arg(long, requires = "frames")]
        screenshot: Option<PathBuf>,
        /// Turn the validation layer on; exit with status 3 if it reports an error.
        #[arg(long)]
        validate: bool,
        /// Present without vsync.
        #[arg(long)]
        no_vsync: bool,
        /// Override a render setting, KEY=VALUE (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Write a Chrome trace of the session to this file.
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Write the editor's state as JSON here every frame (for tests that drive the window).
        #[arg(long, hide = true)]
        report: Option<PathBuf>,
        /// Keep the layout, recent files and recovery file in this folder.
        #[arg(long)]
        config_dir: Option<PathBuf>,
        /// Select the entity with this name once the scene has loaded.
        #[arg(long)]
        select: Option<String>,
    },
    /// Open a window on the scene with an orbit camera (the demo scene unless a file is given).
    View {
        /// An OBJ to view alone.
        obj: Option<PathBuf>,
        /// View this scene file (RON) instead of the built-in demo.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Build the scene with this Lua script (its entity scripts run every frame).
        #[arg(long)]
        script: Option<PathBuf>,
        /// Initial window size, WIDTHxHEIGHT.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// Exit after this many presented frames.
        #[arg(long)]
        frames: Option<u32>,
        /// Present without vsync (mailbox or immediate when the surface has them).
        #[arg(long)]
        no_vsync: bool,
        /// Turn the validation layer on; exit with status 3 if it reports an error.
        #[arg(long)]
        validate: bool,
        /// Resize and minimise the window at given frames while running (the swapchain test):
        /// FRAME:WxH or FRAME:min, comma-separated; without a value, three resizes, a minimise
        /// and a restore.
        #[arg(long, hide = true, num_args = 0..=1, default_missing_value = coal::view::DEFAULT_EXERCISE, value_parser = coal::view::parse_exercise)]
        exercise: Option<coal::view::ExerciseScript>,
        /// Override a render setting, KEY=VALUE (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Write a Chrome trace (Perfetto, chrome://tracing) of the session to this file.
        #[arg(long)]
        trace: Option<PathBuf>,
    },
    /// Benchmarks that print their figures (build with --release for meaningful numbers).
    Bench {
        #[command(subcommand)]
        which: Bench,
    },
}

#[derive(Subcommand)]
enum Bench {
    /// Renderer start-up with cold against warm SPIR-V and pipeline caches.
    Pipelines {
        /// Rounds to take the median of.
        #[arg(long, default_value_t = 5)]
        rounds: usize,
    },
    /// OBJ and texture loading (decode + mips) on 1 and 2 threads.
    Assets {
        /// Generated textures to load besides the demo's.
        #[arg(long, default_value_t = 8)]
        count: usize,
        /// Their width and height.
        #[arg(long, default_value_t = 2048)]
        size: u32,
        /// Rounds to take the median of.
        #[arg(long, default_value_t = 3)]
        rounds: usize,
    },
    /// Command recording: the floor of raw ash calls against the display-list path, 1 vs 2
    /// worker threads, secondary-buffer granularity, wgpu's renderpass workload, and memory.
    Record {
        /// Rounds to take the median of (wgpu's workload, which lavapipe executes slowly,
        /// takes at most 5).
        #[arg(long, default_value_t = 15)]
        rounds: usize,
        /// Divide every draw count by this (a smoke run: `--scale 1000`).
        #[arg(long, default_value_t = 1)]
        scale: usize,
    },
    /// What accuracy costs: per quality knob (shadow size and filter, bloom levels, render path,
    /// energy compensation), each setting's GPU time per pass against its image's error (FLIP,
    /// PSNR) from the knob's reference; writes quality.md and quality.png.
    Quality {
        /// The scene file (RON); the built-in demo scene by default.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Where to write quality.md and quality.png.
        #[arg(long, default_value = ".")]
        out_dir: PathBuf,
        /// Image size, WIDTHxHEIGHT.
        #[arg(long, default_value = "640x360", value_parser = parse_size)]
        size: (u32, u32),
        /// Timed frames per setting (after 3 warm-up frames).
        #[arg(long, default_value_t = 20)]
        frames: u32,
    },
    /// What a frame costs: median frame time, CPU time per stage and GPU time per pass at 720p
    /// and 1080p, forward against deferred at 1, 16 and 64 lights, culled against forced passes.
    Frame {
        /// The scene file (RON); the built-in demo scene by default.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Timed frames per row (after 2 warm-up frames).
        #[arg(long, default_value_t = 100)]
        frames: u32,
        /// Output sizes, WIDTHxHEIGHT, one block of rows each (repeatable; 1280x720 and
        /// 1920x1080 by default).
        #[arg(long = "size", value_parser = parse_size)]
        sizes: Vec<(u32, u32)>,
        /// Light counts of the forward/deferred rows (repeatable; 1, 16 and 64 by default).
        #[arg(long = "lights")]
        light_counts: Vec<usize>,
    },
    /// Lua scripting: scripted entities each updating their transform from Lua every frame;
    /// microseconds per entity update and allocations per frame.
    Lua {
        /// Scripted entities.
        #[arg(long, default_value_t = 10_000)]
        entities: usize,
        /// Frames to time.
        #[arg(long, default_value_t = 100)]
        frames: usize,
    },
    /// The editor's frame time on a scene (the demo) and the share of it the UI takes (egui run,
    /// tessellation, UI pass); needs a display (Xvfb works).
    Editor {
        /// The scene file (RON); the built-in demo scene by default.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Window size, WIDTHxHEIGHT.
        #[arg(long, default_value = "1280x800", value_parser = parse_size)]
        size: (u32, u32),
        /// Frames to time (after 30 warm-up frames).
        #[arg(long, default_value_t = 60)]
        frames: u32,
    },
    /// A deep parent chain against as many siblings: each loaded from a scene file and rendered
    /// headless, alternating, with min/median/max and the chain's ratio to the siblings.
    Hierarchy {
        /// Entities in each scene (the chain's depth).
        #[arg(long, default_value_t = 20_000)]
        entities: usize,
        /// Timed rounds of each shape (after one untimed round).
        #[arg(long, default_value_t = 5)]
        rounds: usize,
        /// Image size, WIDTHxHEIGHT.
        #[arg(long, default_value = "64x64", value_parser = parse_size)]
        size: (u32, u32),
    },
    /// Leak hunt: the demo scene with scripts that move, spawn and despawn, rendered for many
    /// frames; prints the device's live allocations, descriptor sets, images and buffers and the
    /// resident memory after warm-up, every 1000 frames and at the end, FLAT or GROWING each.
    Soak {
        /// Frames to render.
        #[arg(long, default_value_t = 5000)]
        frames: u32,
        /// Image size (headless, 128x128 by default) or window size (--editor, 1280x800 by
        /// default), WIDTHxHEIGHT.
        #[arg(long, value_parser = parse_size)]
        size: Option<(u32, u32)>,
        /// Frames before the first sample, by when everything should exist: 100, plus four
        /// re-upload cycles headless (see the README's soak section for why).
        #[arg(long)]
        warm_up: Option<u32>,
        /// Headless: upload the scene's assets again every this many frames (0: never).
        #[arg(long, default_value_t = 500)]
        reupload_every: u32,
        /// Run through the editor's window (shadow-map and render-graph panels on screen);
        /// needs a display (Xvfb works).
        #[arg(long)]
        editor: bool,
        /// Turn the validation layer on; exit with status 3 if it reports an error.
        #[arg(long)]
        validate: bool,
    },
    /// Transform propagation of a large hierarchy on 1 and 2 threads, and memory per entity.
    Transforms {
        /// Entities in the scene.
        #[arg(long, default_value_t = 100_000)]
        entities: usize,
        /// Depth of each hierarchy.
        #[arg(long, default_value_t = 8)]
        depth: usize,
        /// Timed propagations per thread count (the thread counts alternate).
        #[arg(long, default_value_t = coal_engine::scene::bench::DEFAULT_RUNS)]
        rounds: usize,
    },
}

fn settings(assignments: &[String]) -> Result<RenderSettings, CliError> {
    RenderSettings::from_assignments(assignments).map_err(|e| CliError::Input(e.to_string()))
}

fn edit_error(e: coal_editor::EditError) -> CliError {
    match e {
        coal_editor::EditError::Validation(n) => CliError::Validation(n),
        coal_editor::EditError::Vulkan(v) => CliError::Gpu(v),
        other => CliError::Input(other.to_string()),
    }
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Graph { scene, size, set, json } => {
            let settings = settings(&set)?;
            print!("{}", coal::graph_command(scene.as_deref(), size, &settings, json)?);
            Ok(())
        }
        Command::Render {
            obj,
            scene,
            script,
            out,
            size,
            frames,
            format,
            validate,
            set,
            trace,
            check_finite,
        } => {
            let format = match format.as_str() {
                _ if check_finite => vk::Format::R32G32B32A32_SFLOAT,
                "rgba8" => vk::Format::R8G8B8A8_SRGB,
                "rgba16f" => vk::Format::R16G16B16A16_SFLOAT,
                "rgba32f" => vk::Format::R32G32B32A32_SFLOAT,
                other => {
                    return Err(CliError::Input(format!(
                        "unknown --format '{other}' (rgba8, rgba16f, rgba32f)"
                    )))
                }
            };
            let output = headless::run(&headless::RenderOptions {
                obj,
                scene,
                script,
                out: Some(out.clone()),
                size,
                frames,
                format,
                validation: validation(validate),
                settings: settings(&set)?,
                trace,
                check_finite,
                ..headless::RenderOptions::default()
            })?;
            println!(
                "wrote {} ({}x{}, validation {})",
                out.display(),
                output.image.width,
                output.image.height,
                if output.validated { "on, clean" } else { "off" }
            );
            Ok(())
        }
        Command::Edit {
            scene,
            empty,
            size,
            frames,
            screenshot,
            validate,
            no_vsync,
            set,
            trace,
            report,
            config_dir,
            select,
        } => {
            let scene = if empty { None } else { Some(scene.unwrap_or_else(coal::scenes::demo_scene_path)) };
            let report = coal_editor::run(&coal_editor::EditOptions {
                scene,
                size,
                frames,
                screenshot,
                validation: validation(validate),
                settings: settings(&set)?,
                vsync: !no_vsync,
                trace,
                report,
                config_dir,
                bench: false,
                select,
            })
            .map_err(edit_error)?;
            println!(
                "edited for {} frames, {} validation errors, {} warnings",
                report.frames, report.validation_errors, report.validation_warnings
            );
            Ok(())
        }
        Command::View { obj, scene, script, size, frames, no_vsync, validate, exercise, set, trace } => {
            let report = view::run(&view::ViewOptions {
                obj,
                scene,
                script,
                size,
                frames,
                vsync: !no_vsync,
                exercise: exercise.unwrap_or_default(),
                validation: validation(validate),
                settings: settings(&set)?,
                trace,
            })?;
            println!(
                "presented {} frames, skipped {} with no window area, {} swapchain rebuilds, {} validation errors, {} warnings",
                report.presented, report.skipped, report.recreations, report.validation_errors, report.validation_warnings
            );
            Ok(())
        }
        Command::Bench { which } => {
            let report = match which {
                Bench::Pipelines { rounds } => bench::pipelines(rounds)?,
                Bench::Assets { count, size, rounds } => bench::assets(count, size, rounds)?,
                Bench::Record { rounds, scale } => coal::bench_record::record(rounds, scale)?,
                Bench::Quality { scene, out_dir, size, frames } => {
                    coal::bench_quality::quality(&coal::bench_quality::QualityOptions {
                        scene,
                        out_dir,
                        size,
                        frames: frames.max(1),
                        ..Default::default()
                    })?
                }
                Bench::Frame { scene, frames, sizes, light_counts } => {
                    let defaults = coal::bench_frame::FrameOptions::default();
                    coal::bench_frame::frame(&coal::bench_frame::FrameOptions {
                        scene,
                        frames: frames.max(1),
                        sizes: if sizes.is_empty() { defaults.sizes.clone() } else { sizes },
                        light_counts: if light_counts.is_empty() {
                            defaults.light_counts.clone()
                        } else {
                            light_counts
                        },
                        ..defaults
                    })?
                }
                Bench::Lua { entities, frames } => coal_lua::bench::bench_lua(entities, frames),
                Bench::Editor { scene, size, frames } => coal::bench::editor(scene, size, frames)?,
                Bench::Hierarchy { entities, rounds, size } => {
                    coal::bench_hierarchy::hierarchy(entities, rounds, size)?
                }
                Bench::Soak { frames, size, warm_up, reupload_every, editor, validate } => {
                    let options = coal::bench_soak::SoakOptions {
                        frames,
                        size: size.unwrap_or(if editor { (1280, 800) } else { (128, 128) }),
                        warm_up: warm_up.unwrap_or(if editor { 100 } else { 100 + 4 * reupload_every }),
                        reupload_every,
                        editor,
                        validation: validation(validate),
                        ..Default::default()
                    };
                    let report = coal::bench_soak::run(&options)?;
                    if let Some(failures) = report.validation.filter(|&n| n > 0) {
                        print!("{report}");
                        return Err(CliError::Validation(failures));
                    }
                    report.to_string()
                }
                Bench::Transforms { entities, depth, rounds } => {
                    coal_engine::scene::bench::bench_transforms(entities, depth, &[1, 2], rounds).to_string()
                }
            };
            print!("{report}");
            Ok(())
        }
    }
}

// Counts allocations for `coal bench lua` (a relaxed atomic increment per allocation: noise
// next to the allocation itself).
#[global_allocator]
static ALLOCATOR: coal_lua::bench::CountingAllocator = coal_lua::bench::CountingAllocator;

fn main() {
    use tracing_subscriber::layer::SubscriberExt;
    use tracing_subscriber::util::SubscriberInitExt;
    use tracing_subscriber::Layer;
    let filter = tracing_subscriber::EnvFilter::try_from_env("COAL_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    tracing_subscriber::registry()
        .with(tracing_subscriber::fmt::layer().with_writer(std::io::stderr).with_filter(filter))
        // Warnings and errors also go to the editor's console (`coal edit`).
        .with(coal_editor::console::ConsoleLayer.with_filter(tracing_subscriber::filter::LevelFilter::WARN))
        .init();
    // Clap exits with status 2 on bad arguments, like bad input files.
    let cli = Cli::parse();
    if let Err(e) = run(cli) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
