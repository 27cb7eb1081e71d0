//! Per-name statistics of a capture, for benchmarks and a profiler panel.

use super::Capture;
use std::collections::HashMap;

/// Which clock a span was measured on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SpanKind {
    /// A CPU span, from [`Profiler::span`](super::Profiler::span) on any thread.
    Cpu,
    /// A GPU span, from [`Profiler::gpu_span`](super::Profiler::gpu_span).
    Gpu,
}

/// Statistics of all spans that share a name and a [`SpanKind`] (across threads and frames).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpanStats {
    /// The span name as passed to the profiler.
    pub name: String,
    /// CPU or GPU: a pass has one of each under the same name.
    pub kind: SpanKind,
    /// How many spans were recorded.
    pub count: usize,
    /// Sum of their durations, in nanoseconds.
    pub total_ns: u64,
    /// Median duration in nanoseconds (the mean of the two middle ones for an even count): robust to
    /// the odd hitch, unlike the mean.
    pub median_ns: u64,
    /// Longest duration in nanoseconds: the hitch itself.
    pub max_ns: u64,
}

/// Groups the capture's spans by (kind, name), largest total first (ties by name, so the order is
/// stable for tests and panels).
pub(crate) fn summarize(capture: &Capture) -> Vec<SpanStats> {
    let mut durations: HashMap<(SpanKind, &str), Vec<u64>> = HashMap::new();
    let cpu = capture.lanes.iter().flat_map(|(_, _, spans)| spans);
    for span in cpu {
        durations
            .entry((SpanKind::Cpu, &span.name))
            .or_default()
            .push(span.end_ns.saturating_sub(span.start_ns));
    }
    for span in &capture.gpu {
        durations
            .entry((SpanKind::Gpu, &span.name))
            .or_default()
            .push(span.end_ns.saturating_sub(span.start_ns));
    }

    let mut stats: Vec<SpanStats> = durations
        .into_iter()
        .map(|((kind, name), mut ns)| {
            ns.sort_unstable();
            let mid = ns.len() / 2;
            let median_ns = if ns.len() % 2 == 1 { ns[mid] } else { (ns[mid - 1] + ns[mid]) / 2 };
            SpanStats {
                name: name.to_owned(),
                kind,
                count: ns.len(),
                total_ns: ns.iter().sum(),
                median_ns,
                max_ns: ns[ns.len() - 1],
            }
        })
        .collect();
    stats.sort_by(|a, b| b.total_ns.cmp(&a.total_ns).then_with(|| (a.kind, &a.name).cmp(&(b.kind, &b.name))));
    stats
}
