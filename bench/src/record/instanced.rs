//! Table 6, instanced draws: copies of one mesh, each its own entity, rendered with instancing off
//! (a draw call per copy and pass, as before instancing) and on (one instanced draw per pass),
//! the two in alternation on one renderer. The copies cast shadows under a sun, so the shadow
//! pass draws them too.

use super::{grid_assets, grid_frame, EXTENT};
use coal_engine::bench_stats::{ratio, Spread};
use coal_engine::frame::FrameScene;
use coal_runtime::CliError;
use coal_vk::context::Device;
use coal_vk::pipelines::PipelineCache;
use coal_vk::renderer::Renderer;
use coal_vk::targets::HeadlessTarget;
use coal_vk::{vk, ShaderLibrary};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Copies of the mesh at full scale.
pub(super) const COPIES: usize = 10_000;

/// One variant's samples over the rounds.
struct Variant {
    instancing: bool,
    plan: Vec<Duration>,
    instances: Vec<Duration>,
    record: Vec<Duration>,
    frame: Vec<Duration>,
    /// Draw calls and draws per drawing pass of the last frame.
    calls: Vec<(String, usize, usize)>,
}

impl Variant {
    fn new(instancing: bool) -> Variant {
        let (plan, instances, record, frame) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        Variant { instancing, plan, instances, record, frame, calls: Vec::new() }
    }

    /// Plans, records and submits one frame with this variant's setting and waits for it; keeps
    /// its times when `keep`.
    fn frame(
        &mut self,
        renderer: &mut Renderer,
        target: &mut HeadlessTarget,
        frame: &FrameScene,
        keep: bool,
    ) -> Result<(), CliError> {
        renderer.settings.instancing = self.instancing;
        renderer.begin_frame()?;
        let started = Instant::now();
        let plan = renderer.plan(frame, &target.frame_target())?;
        let planned = started.elapsed();
        let value = renderer.execute(frame, &plan, &target.frame_target())?;
        renderer.device().wait_for(value)?;
        let whole = started.elapsed();
        target.rendered();
        let stats = renderer.stats();
        self.calls = (stats.passes.iter().zip(&stats.draw_calls).zip(&stats.draws))
            .filter(|((pass, _), _)| pass.starts_with("shadow") || *pass == "forward")
            .map(|((pass, calls), draws)| (pass.clone(), *calls, *draws))
            .collect();
        if keep {
            self.plan.push(planned);
            self.instances.push(stats.instance_time);
            self.record.push(stats.record_time);
            self.frame.push(whole);
        }
        Ok(())
    }
}

/// The grid of `copies` unit cubes, every one a shadow caster, under a shadow-casting sun.
fn casting_frame(copies: usize) -> FrameScene {
    let mut frame = grid_frame(copies);
    frame.draws.iter_mut().for_each(|d| d.casts_shadows = true);
    frame.lights.iter_mut().for_each(|l| l.casts_shadows = true);
    frame
}

/// Table 6 and the median record time of each variant (off, on), for the headline.
pub(super) fn table(
    device: &Arc<Device>,
    rounds: usize,
    copies: usize,
) -> Result<(String, [f64; 2]), CliError> {
    let frame = casting_frame(copies);
    let cache = PipelineCache::new(device, None)?;
    let mut renderer = Renderer::with_workers(device, ShaderLibrary::builtin(), cache, 2)?;
    renderer.upload(&grid_assets())?;
    let mut target = HeadlessTarget::new(device, EXTENT.width, EXTENT.height, vk::Format::R8G8B8A8_SRGB)?;
    let mut variants = [Variant::new(false), Variant::new(true)];
    // Two warm-up frames each (one per frame slot: pipelines, JIT, buffers grown), then the two
    // take turns frame by frame.
    for round in 0..rounds + 2 {
        for v in &mut variants {
            v.frame(&mut renderer, &mut target, &frame, round >= 2)?;
        }
    }
    renderer.finish()?;
    let mut out = format!(
        "6. instanced draws: {copies} copies of one cube (one mesh, one material, each its own draw), casting \
         shadows under a sun, on Renderer::with_workers(2) into {}x{}; instancing=off (a draw call per copy) and \
         =on (one instanced draw per pass) alternating frame by frame\n",
        EXTENT.width, EXTENT.height
    );
    out +=
        "   ms: median (min-max) over the rounds. plan: graph and display lists; instances: writing every \
            draw's transforms and every pass's instances into the frame slot's storage buffers; record: the \
            secondaries on the workers; frame: plan + instances + record + submit + the device's work\n";
    out += &format!(
        "{:>11}  {:<46} {:>22} {:>22} {:>22} {:>22}\n",
        "instancing", "draw calls (draws) per pass", "plan ms", "instances ms", "record ms", "frame ms"
    );
    for v in &variants {
        let calls: Vec<String> =
            v.calls.iter().map(|(pass, calls, draws)| format!("{pass} {calls} ({draws})")).collect();
        out += &format!(
            "{:>11}  {:<46} {:>22} {:>22} {:>22} {:>22}\n",
            if v.instancing { "on" } else { "off" },
            calls.join(", "),
            Spread::of_ms(&v.plan).to_string(),
            Spread::of_ms(&v.instances).to_string(),
            Spread::of_ms(&v.record).to_string(),
            Spread::of_ms(&v.frame).to_string(),
        );
    }
    let [off, on] = &variants;
    let spread = |v: &Variant, f: fn(&Variant) -> &Vec<Duration>| Spread::of_ms(f(v));
    out += &format!(
        "   off over on: record {}; frame {}\n",
        ratio(&spread(on, |v| &v.record), &spread(off, |v| &v.record)),
        ratio(&spread(on, |v| &v.frame), &spread(off, |v| &v.frame)),
    );
    Ok((out, [spread(off, |v| &v.record).median, spread(on, |v| &v.record).median]))
}
