//! coal: the command line of the Coal engine (`coal render`, `coal view`) as a library, so the
//! integration tests drive the same code paths as the binary.
#![warn(missing_docs)]

pub mod view;

pub use coal_runtime::{check_validation, headless, parse_size, pipelining, scenes, validation, CliError};

/// `coal graph`: plans the scene's first frame (headless output of `size`) and prints the
/// compiled render graph as text or JSON, with each pass's display-list size.
pub fn graph_command(
    scene: Option<&std::path::Path>,
    size: (u32, u32),
    settings: &coal_engine::settings::RenderSettings,
    json: bool,
) -> Result<String, CliError> {
    use coal_engine::plan::{OutputDesc, OutputKind};
    use coal_vk::plan_frame;
    let loaded = headless::load_scene(None, scene)?;
    let frame = loaded.frame(size.0 as f32 / size.1 as f32);
    let output = OutputDesc {
        width: size.0,
        height: size.1,
        format: coal_engine::graph::Format::Rgba8Srgb,
        kind: OutputKind::Readback,
        uploads: Default::default(),
    };
    let plan =
        plan_frame(&frame, settings, output).map_err(|e| CliError::Input(format!("render graph: {e}")))?;
    if json {
        return Ok(plan.graph.to_json() + "\n");
    }
    let mut out = plan.graph.to_string();
    out +=
        "barriers (one vkCmdPipelineBarrier2 per pass boundary; src stages access -> dst stages access):\n";
    // The renderer's default: the frame slots share their transients.
    out += &coal_vk::graph::barriers::describe(&plan.graph, true);
    out += &plan.graph.describe_aliasing(size);
    let slots = coal_vk::renderer::FRAMES_IN_FLIGHT;
    let mib = plan.graph.estimated_aliasing(size).bytes as f64 / (1 << 20) as f64;
    out += &format!(
        "frame slots: {slots} sharing one set of transients (a frame's first use of one waits for the \
         previous frame): {mib:.1} MiB in all, {:.1} MiB per slot\n",
        mib / slots as f64
    );
    if plan.shadow_maps.sun.is_some() || plan.shadow_maps.atlas.is_some() {
        out += if settings.shadow_cache {
            "shadow maps: kept across frames (shadow_cache=on); a later frame records no pass for a face \
             whose view and casters did not change\n"
        } else {
            "shadow maps: transient (shadow_cache=off); every frame renders every face\n"
        };
    }
    out += "display lists:\n";
    for list in &plan.lists {
        out += &format!(
            "  {:<16} {:>6} draws in {:>6} draw calls, {:>6} culled by the pass's frustum\n",
            list.pass, list.draws, list.draw_calls, list.culled
        );
    }
    Ok(out)
}
