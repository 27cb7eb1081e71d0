//! Per-frame figures from a profiler capture, shared by `coal bench frame` and `coal bench quality`.
//!
//! The profiler's public summary pools spans across frames; a benchmark wants medians *per frame*
//! (a pass recorded in several chunks, a stage split across threads), so it reads the capture back
//! from the profiler's Chrome trace, whose layout is documented in coal-engine's `profile` module.

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};

/// One CPU span of the capture.
#[derive(Clone, Debug)]
struct CpuSpan {
    name: String,
    start_ns: u64,
    dur_ns: u64,
}

/// One GPU pass of one frame.
#[derive(Clone, Debug)]
struct GpuSpan {
    name: String,
    frame: u64,
    start_ns: u64,
    dur_ns: u64,
}

/// The spans and frame markers of one capture.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// (frame, time) of each marker, in time order.
    markers: Vec<(u64, u64)>,
    cpu: Vec<CpuSpan>,
    gpu: Vec<GpuSpan>,
}

/// Chrome trace times are microseconds with three decimals: back to whole nanoseconds.
fn ns(v: &Value) -> Option<u64> {
    v.as_f64().map(|us| (us * 1e3).round().max(0.0) as u64)
}

/// The median of `v` (the mean of the middle two for an even count); 0 for none.
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let mid = v.len() / 2;
    if v.len() % 2 == 1 {
        v[mid]
    } else {
        (v[mid - 1] + v[mid]) / 2.0
    }
}

impl Trace {
    /// Reads the JSON of [`coal_engine::profile::Profiler::to_chrome_json`].
    pub fn parse(json: &str) -> Result<Trace, String> {
        let root: Value = serde_json::from_str(json).map_err(|e| format!("profiler trace: {e}"))?;
        let events = root["traceEvents"].as_array().ok_or("profiler trace: no traceEvents")?;
        let mut trace = Trace::default();
        for e in events {
            let name = e["name"].as_str().unwrap_or_default().to_owned();
            match (e["ph"].as_str(), e["cat"].as_str()) {
                (Some("X"), Some("cpu")) => {
                    if let (Some(start_ns), Some(dur_ns)) = (ns(&e["ts"]), ns(&e["dur"])) {
                        trace.cpu.push(CpuSpan { name, start_ns, dur_ns });
                    }
                }
                (Some("X"), Some("gpu")) => {
                    if let (Some(start_ns), Some(dur_ns), Some(frame)) =
                        (ns(&e["ts"]), ns(&e["dur"]), e["args"]["frame"].as_u64())
                    {
                        trace.gpu.push(GpuSpan { name, frame, start_ns, dur_ns });
                    }
                }
                (Some("i"), Some("frame")) => {
                    if let (Some(ts), Some(frame)) = (ns(&e["ts"]), e["args"]["frame"].as_u64()) {
                        trace.markers.push((frame, ts));
                    }
                }
                _ => {}
            }
        }
        trace.markers.sort_by_key(|m| m.1);
        trace.gpu.sort_by_key(|s| s.start_ns);
        Ok(trace)
    }

    /// Wall time of each frame in nanoseconds: from its marker to the next one (so the last
    /// marker only closes the frame before it).
    pub fn frame_times_ns(&self) -> Vec<u64> {
        self.markers.windows(2).map(|w| w[1].1.saturating_sub(w[0].1)).collect()
    }

    /// Per CPU stage, its time in each frame (nanoseconds summed over every span and thread that
    /// `stage_of` maps to it, for spans starting between one marker and the next). Frames where a
    /// stage has no span count as 0 for it.
    pub fn cpu_stages_ns(
        &self,
        stage_of: impl Fn(&str) -> Option<&'static str>,
    ) -> BTreeMap<&'static str, Vec<u64>> {
        let frames = self.markers.len().saturating_sub(1);
        let mut stages: BTreeMap<&'static str, Vec<u64>> = BTreeMap::new();
        for span in &self.cpu {
            let Some(stage) = stage_of(&span.name) else { continue };
            // The frame whose window holds the span's start: the last marker at or before it.
            let index = self.markers.partition_point(|m| m.1 <= span.start_ns);
            if index == 0 || index > frames {
                continue;
            }
            stages.entry(stage).or_insert_with(|| vec![0; frames])[index - 1] += span.dur_ns;
        }
        stages
    }

    /// The GPU passes of the last `count` frames that have any (earlier ones are warm-up), each
    /// frame as (pass, nanoseconds) in execution order.
    pub fn gpu_frames(&self, count: usize) -> Vec<Vec<(String, u64)>> {
        let ids: BTreeSet<u64> = self.gpu.iter().map(|s| s.frame).collect();
        let keep: BTreeSet<u64> = ids.iter().rev().take(count).copied().collect();
        let mut frames: BTreeMap<u64, Vec<(String, u64)>> = BTreeMap::new();
        for span in self.gpu.iter().filter(|s| keep.contains(&s.frame)) {
            frames.entry(span.frame).or_default().push((span.name.clone(), span.dur_ns));
        }
        frames.into_values().collect()
    }
}

/// Splits `frames` timed frames into rounds of at most `per_round`, as even as can be. The
/// configurations a benchmark compares take turns round by round: these machines are shared,
/// and a build running next to the benchmark then slows every configuration a little instead of
/// one a lot.
pub fn rounds(frames: u32, per_round: u32) -> Vec<u32> {
    let frames = frames.max(1);
    let n = frames.div_ceil(per_round.max(1));
    (0..n).map(|i| frames / n + u32::from(i < frames % n)).collect()
}

/// Medians of a run: the figures a benchmark row shows.
#[derive(Clone, Debug, Default)]
pub struct RunStats {
    /// Frames measured.
    pub frames: usize,
    /// Median wall-clock time between frame starts, ms.
    pub frame_ms: f64,
    /// Min, median and max over rounds of each round's median frame time, ms: the spread a
    /// comparison with another row must clear.
    pub frame_rounds: coal_engine::bench_stats::Spread,
    /// Rounds measured (a spread needs at least two).
    pub rounds: usize,
    /// Per CPU stage, the median over frames of its time per frame, ms.
    pub cpu_ms: BTreeMap<&'static str, f64>,
    /// Per GPU pass in execution order, the median of its time, ms (over the frames that ran it).
    pub gpu_ms: Vec<(String, f64)>,
    /// Median over frames of the sum of every pass's GPU time, ms.
    pub gpu_total_ms: f64,
    /// Min, median and max over rounds of each round's median GPU total, ms.
    pub gpu_rounds: coal_engine::bench_stats::Spread,
}

impl RunStats {
    /// The medians of the last `frames` frames of `trace`, CPU spans grouped by `stage_of`.
    pub fn from_trace(
        trace: &Trace,
        frames: usize,
        stage_of: impl Fn(&str) -> Option<&'static str>,
    ) -> RunStats {
        RunStats::from_rounds(&[(trace.clone(), frames)], stage_of)
    }

    /// The medians over every timed frame of several rounds of the same configuration, each a
    /// capture and its timed frame count (see [`rounds`]).
    pub fn from_rounds(
        rounds: &[(Trace, usize)],
        stage_of: impl Fn(&str) -> Option<&'static str>,
    ) -> RunStats {
        let to_ms = |n: &u64| *n as f64 / 1e6;
        let mut frame_ms: Vec<f64> = Vec::new();
        let mut round_medians: Vec<f64> = Vec::new();
        let mut gpu_round_medians: Vec<f64> = Vec::new();
        let mut cpu: BTreeMap<&'static str, Vec<f64>> = BTreeMap::new();
        let mut gpu: Vec<Vec<(String, u64)>> = Vec::new();
        let mut totals: Vec<f64> = Vec::new();
        for (trace, frames) in rounds {
            let mut times: Vec<f64> = trace.frame_times_ns().iter().map(to_ms).collect();
            if !times.is_empty() {
                // The median sorts the round's times; their order does not matter past here.
                round_medians.push(median(&mut times));
            }
            frame_ms.append(&mut times);
            for (stage, per_frame) in trace.cpu_stages_ns(&stage_of) {
                cpu.entry(stage).or_default().extend(per_frame.iter().map(to_ms));
            }
            let round = trace.gpu_frames(*frames);
            let mut round_totals: Vec<f64> =
                round.iter().map(|f| f.iter().map(|(_, d)| to_ms(d)).sum()).collect();
            if !round_totals.is_empty() {
                gpu_round_medians.push(median(&mut round_totals));
            }
            totals.append(&mut round_totals);
            gpu.extend(round);
        }
        let cpu_ms = cpu.into_iter().map(|(k, mut v)| (k, median(&mut v))).collect();
        let mut order: Vec<String> = Vec::new();
        let mut per_pass: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for frame in &gpu {
            for (name, dur) in frame {
                if !order.contains(name) {
                    order.push(name.clone());
                }
                per_pass.entry(name.clone()).or_default().push(to_ms(dur));
            }
        }
        let gpu_ms = order
            .into_iter()
            .map(|name| {
                let m = median(per_pass.get_mut(&name).map_or(&mut [][..], |v| &mut v[..]));
                (name, m)
            })
            .collect();
        // No rounds (an empty capture): zeros, as the medians give.
        let spread = |v: &[f64]| coal_engine::bench_stats::Spread::of(if v.is_empty() { &[0.0] } else { v });
        RunStats {
            frames: gpu.len(),
            frame_ms: median(&mut frame_ms),
            rounds: round_medians.len(),
            frame_rounds: spread(&round_medians),
            cpu_ms,
            gpu_ms,
            gpu_total_ms: median(&mut totals),
            gpu_rounds: spread(&gpu_round_medians),
        }
    }

    /// The GPU passes as `name ms, ...`, with the bloom chain's passes summed into one `bloom`
    /// entry and a point light's cube faces into one `shadow N` (a dozen passes of a fraction of
    /// a millisecond each would drown the rest).
    pub fn compact_passes(&self) -> String {
        let mut groups: Vec<(String, f64)> = Vec::new();
        for (name, ms) in &self.gpu_ms {
            let key = pass_group(name);
            match groups.iter_mut().find(|(k, _)| *k == key) {
                Some(g) => g.1 += ms,
                None => groups.push((key, *ms)),
            }
        }
        groups.iter().map(|(k, ms)| format!("{k} {}", fmt_ms(*ms))).collect::<Vec<_>>().join(", ")
    }
}

/// The entry a pass is summed into by [`RunStats::compact_passes`].
pub fn pass_group(pass: &str) -> String {
    if pass.starts_with("bloom ") {
        return "bloom".to_owned();
    }
    let words: Vec<&str> = pass.split(' ').collect();
    match words[..] {
        ["shadow", light, face] if ["+x", "-x", "+y", "-y", "+z", "-z"].contains(&face) => {
            format!("shadow {light}")
        }
        _ => pass.to_owned(),
    }
}

/// Milliseconds with three significant digits or so: `0.142`, `5.91`, `301`.
pub fn fmt_ms(ms: f64) -> String {
    if ms >= 100.0 {
        format!("{ms:.0}")
    } else if ms >= 10.0 {
        format!("{ms:.1}")
    } else if ms >= 1.0 {
        format!("{ms:.2}")
    } else {
        format!("{ms:.3}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coal_engine::profile::Profiler;

    #[test]
    fn spans_are_attributed_to_the_frame_whose_window_holds_them() {
        let p = Profiler::new();
        p.start();
        for frame in 0..3u64 {
            p.frame_marker(frame);
            drop(p.span("plan"));
            drop(p.span("record a"));
            drop(p.span("record b"));
            let t = p.now_ns();
            p.gpu_span("forward", frame, t, t + 2_000_000);
            p.gpu_span("tonemap", frame, t + 2_000_000, t + 3_000_000);
        }
        p.frame_marker(3);
        drop(p.span("after the last marker"));
        p.stop();
        let trace = Trace::parse(&p.to_chrome_json()).unwrap();
        assert_eq!(trace.frame_times_ns().len(), 3);
        let stages = trace.cpu_stages_ns(|n: &str| n.starts_with("record").then_some("record"));
        assert_eq!(stages["record"].len(), 3);
        let stats = RunStats::from_trace(&trace, 2, |n| (n == "plan").then_some("plan"));
        assert_eq!(stats.frames, 2);
        assert_eq!(stats.gpu_ms.iter().map(|p| p.0.as_str()).collect::<Vec<_>>(), ["forward", "tonemap"]);
        assert!((stats.gpu_total_ms - 3.0).abs() < 1e-3, "{}", stats.gpu_total_ms);
        assert!(stats.cpu_ms.contains_key("plan"));
    }

    #[test]
    fn cube_faces_and_the_bloom_chain_are_grouped() {
        assert_eq!(pass_group("shadow 1 +x"), "shadow 1");
        assert_eq!(pass_group("shadow 0"), "shadow 0");
        assert_eq!(pass_group("bloom down 2"), "bloom");
        assert_eq!(pass_group("forward"), "forward");
    }

    #[test]
    fn rounds_split_the_frames_evenly() {
        assert_eq!(rounds(20, 5), [5, 5, 5, 5]);
        assert_eq!(rounds(7, 5), [4, 3]);
        assert_eq!(rounds(1, 5), [1]);
        assert_eq!(rounds(0, 5), [1]);
    }

    #[test]
    fn median_of_even_and_odd_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median(&mut []), 0.0);
    }
}
