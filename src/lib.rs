//! coal: the command line of the Coal engine (`coal render`, `coal view`) as a library, so the
//! integration tests drive the same code paths as the binary.
#![warn(missing_docs)]

pub mod bench;
pub mod bench_frame;
pub mod bench_hierarchy;
pub mod bench_quality;
pub mod bench_record;
pub mod bench_soak;
pub use coal_engine::bench_stats;
pub mod headless;
pub mod pipelining;
pub mod scenes;
pub mod view;

use coal_vk::VkError;

/// Why a command failed, and the exit status it maps to.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input: a missing or malformed file, an unwritable output, a bad argument (status 2).
    #[error("{0}")]
    Input(String),
    /// The validation layer reported errors or warnings (status 3).
    #[error("the validation layer reported {0} message(s)")]
    Validation(usize),
    /// `--check-finite` found NaN or infinite values (status 4).
    #[error("pass '{pass}' wrote {count} non-finite value(s)")]
    NotFinite {
        /// The first pass, in execution order, whose output holds a non-finite value.
        pass: String,
        /// How many pixels of that output are affected.
        count: usize,
    },
    /// The device or the window system failed (status 1).
    #[error(transparent)]
    Gpu(#[from] VkError),
}

impl CliError {
    /// The process exit status for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) | CliError::Gpu(VkError::Unsupported(_)) => 2,
            CliError::Validation(_) => 3,
            CliError::NotFinite { .. } => 4,
            CliError::Gpu(_) => 1,
        }
    }
}

impl From<coal_engine::AssetError> for CliError {
    fn from(e: coal_engine::AssetError) -> Self {
        CliError::Input(e.to_string())
    }
}

/// Prints the validation summary line and the first failing messages; any failure (an error or a
/// warning not in [`coal_vk::context::ALLOWED`]) is [`CliError::Validation`], exit status 3.
pub fn check_validation(messages: &coal_vk::context::MessageLog) -> Result<(), CliError> {
    match messages.report_to_stderr() {
        0 => Ok(()),
        n => Err(CliError::Validation(n)),
    }
}

/// Parses `WxH` (e.g. `256x256`); both sides 1..=16384.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("size '{s}' is not WIDTHxHEIGHT"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|n| (1..=16384).contains(n))
            .ok_or_else(|| format!("size '{s}': each side must be 1 to 16384"))
    };
    Ok((parse(w)?, parse(h)?))
}

/// `coal graph`: plans the scene's first frame (headless output of `size`) and prints the
/// compiled render graph as text or JSON, with each pass's display-list size.
pub fn graph_command(
    scene: Option<&std::path::Path>,
    size: (u32, u32),
    settings: &coal_engine::settings::RenderSettings,
    json: bool,
) -> Result<String, CliError> {
    use coal_engine::plan::{plan_frame, OutputDesc, OutputKind};
    let loaded = headless::load_scene(None, scene)?;
    let frame = loaded.frame(size.0 as f32 / size.1 as f32);
    let output = OutputDesc {
        width: size.0,
        height: size.1,
        format: coal_engine::graph::Format::Rgba8Srgb,
        kind: OutputKind::Readback,
    };
    let plan =
        plan_frame(&frame, settings, output).map_err(|e| CliError::Input(format!("render graph: {e}")))?;
    if json {
        return Ok(plan.graph.to_json() + "\n");
    }
    let mut out = plan.graph.to_string();
    out +=
        "barriers (one vkCmdPipelineBarrier2 per pass boundary; src stages access -> dst stages access):\n";
    out += &coal_vk::graph::barriers::describe(&plan.graph);
    out += "display lists:\n";
    for list in &plan.lists {
        out += &format!(
            "  {:<16} {:>6} draws, {:>6} culled by the pass's frustum\n",
            list.pass, list.draws, list.culled
        );
    }
    Ok(out)
}
