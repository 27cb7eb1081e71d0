//! The `coal bench` subcommands: their arguments (clap) and which benchmark each runs.

use clap::Subcommand;
use coal_runtime::{parse_size, validation, CliError};
use std::path::PathBuf;

/// `coal bench ...`: one benchmark and its arguments, as the command line spells them.
#[derive(Subcommand)]
pub enum BenchCommand {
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
    /// worker threads, secondary-buffer granularity, wgpu's renderpass workload, memory, and
    /// 10,000 copies of a mesh with and without instanced draws.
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
    /// and 1080p, forward against deferred at 1, 16, 64, 256 and 1,024 lights, culled against
    /// forced passes.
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
        /// Light counts of the forward/deferred rows (repeatable; 1, 16, 64, 256 and 1,024 by
        /// default).
        #[arg(long = "lights")]
        light_counts: Vec<usize>,
        /// A render setting for every row, KEY=VALUE (repeatable; after each row's own, so it
        /// wins): `--set light_clusters=32x18x24`.
        #[arg(long = "set")]
        set: Vec<String>,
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
        /// Seconds to leave the editor idle afterwards, measuring the CPU it uses.
        #[arg(long, default_value_t = 10.0)]
        idle_secs: f64,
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

impl BenchCommand {
    /// Runs the benchmark and prints its report on stdout. A soak the validation layer
    /// complained about prints its report, then fails with [`CliError::Validation`].
    pub fn run(self) -> Result<(), CliError> {
        let report = match self {
            BenchCommand::Pipelines { rounds } => crate::pipelines::pipelines(rounds)?,
            BenchCommand::Assets { count, size, rounds } => crate::assets::assets(count, size, rounds)?,
            BenchCommand::Record { rounds, scale } => crate::record::record(rounds, scale)?,
            BenchCommand::Quality { scene, out_dir, size, frames } => {
                crate::quality::quality(&crate::quality::QualityOptions {
                    scene,
                    out_dir,
                    size,
                    frames: frames.max(1),
                    ..Default::default()
                })?
            }
            BenchCommand::Frame { scene, frames, sizes, light_counts, set } => {
                let defaults = crate::frame::FrameOptions::default();
                crate::frame::frame(&crate::frame::FrameOptions {
                    scene,
                    frames: frames.max(1),
                    sizes: if sizes.is_empty() { defaults.sizes.clone() } else { sizes },
                    light_counts: if light_counts.is_empty() {
                        defaults.light_counts.clone()
                    } else {
                        light_counts
                    },
                    set,
                    ..defaults
                })?
            }
            BenchCommand::Lua { entities, frames } => coal_lua::bench::bench_lua(entities, frames),
            BenchCommand::Editor { scene, size, frames, idle_secs } => {
                crate::editor::editor(scene, size, frames, idle_secs)?
            }
            BenchCommand::Hierarchy { entities, rounds, size } => {
                crate::hierarchy::hierarchy(entities, rounds, size)?
            }
            BenchCommand::Soak { frames, size, warm_up, reupload_every, editor, validate } => {
                let options = crate::soak::SoakOptions {
                    frames,
                    size: size.unwrap_or(if editor { (1280, 800) } else { (128, 128) }),
                    warm_up: warm_up.unwrap_or(if editor { 100 } else { 100 + 4 * reupload_every }),
                    reupload_every,
                    editor,
                    validation: validation(validate),
                    ..Default::default()
                };
                let report = crate::soak::run(&options)?;
                if let Some(failures) = report.validation.filter(|&n| n > 0) {
                    print!("{report}");
                    return Err(CliError::Validation(failures));
                }
                report.to_string()
            }
            BenchCommand::Transforms { entities, depth, rounds } => {
                coal_engine::scene::bench::bench_transforms(entities, depth, &[1, 2], rounds).to_string()
            }
        };
        print!("{report}");
        Ok(())
    }
}
