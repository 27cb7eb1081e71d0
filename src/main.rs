//! The `coal` command line.

use clap::{Parser, Subcommand};
use coal::{headless, parse_size, validation, view, CliError};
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
    /// Render headless and write a PNG (the demo scene unless --model is given).
    Render {
        /// Render this model alone (OBJ, or glTF: .gltf/.glb), auto-framed, with default lighting
        /// unless the glTF brings its own lights and camera.
        #[arg(long = "model", visible_alias = "obj")]
        model: Option<PathBuf>,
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
        /// Resize and minimise the window at given frames, as `coal view --exercise` does
        /// (frames count from the first, loading ones included); prints the swapchain's figures.
        #[arg(long, hide = true, value_parser = coal::view::parse_exercise)]
        exercise: Option<coal_vk::targets::ExerciseScript>,
        /// Compile the shaders from this folder (a clone's shaders-glsl) instead of the built-in
        /// ones, and rebuild the pipelines live when a file there is saved (`COAL_SHADER_DIR`
        /// does the same).
        #[arg(long, value_name = "DIR")]
        shader_dir: Option<PathBuf>,
    },
    /// Open a window on the scene with an orbit camera (the demo scene unless a file is given).
    View {
        /// A model to view alone (OBJ, or glTF: .gltf/.glb).
        file: Option<PathBuf>,
        /// The same as the positional FILE.
        #[arg(long = "model", visible_alias = "obj", conflicts_with = "file")]
        model: Option<PathBuf>,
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
        exercise: Option<coal_vk::targets::ExerciseScript>,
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
        which: coal_bench::BenchCommand,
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
            model,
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
                model,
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
            exercise,
            shader_dir,
        } => {
            let scene = if empty { None } else { Some(scene.unwrap_or_else(coal::scenes::demo_scene_path)) };
            let report = coal_editor::run(&coal_editor::EditOptions {
                scene,
                size,
                frames,
                screenshot,
                validation: validation(validate),
                settings: coal_editor::editor_settings(&set).map_err(|e| CliError::Input(e.to_string()))?,
                vsync: !no_vsync,
                trace,
                report,
                config_dir,
                bench: false,
                select,
                exercise: exercise.clone().unwrap_or_default(),
                bench_idle: None,
                shader_dir,
            })
            .map_err(edit_error)?;
            println!(
                "edited for {} frames, {} validation errors, {} warnings",
                report.frames, report.validation_errors, report.validation_warnings
            );
            if exercise.is_some() {
                println!(
                    "swapchain: {} rebuilds, {} out of date or suboptimal, skipped {} frames with no window area",
                    report.swapchain_rebuilds, report.surface_reports, report.skipped
                );
            }
            Ok(())
        }
        Command::View {
            file,
            model,
            scene,
            script,
            size,
            frames,
            no_vsync,
            validate,
            exercise,
            set,
            trace,
        } => {
            let report = view::run(&view::ViewOptions {
                model: model.or(file),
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
                "presented {} frames, skipped {} with no window area, {} swapchain rebuilds, {} out of date or suboptimal, {} validation errors, {} warnings",
                report.presented,
                report.skipped,
                report.recreations,
                report.surface_reports,
                report.validation_errors,
                report.validation_warnings
            );
            Ok(())
        }
        Command::Bench { which } => which.run(),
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
    coal_engine::profile::name_global_pool_threads();
    // Clap exits with status 2 on bad arguments, like bad input files.
    let cli = Cli::parse();
    if let Err(e) = run(cli) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
