//! `coal render --frames N --trace FILE`: one Chrome trace with named CPU lanes (update, the
//! main thread, at least two recording workers) and a GPU lane with a span per pass per frame;
//! `coal edit --trace` names every lane too.

mod common;

use common::run::assert_clean_run;
use serde_json::Value;
use std::collections::HashMap;
use std::process::Command;

/// Every lane with spans is named for what runs there, not numbered ("thread 4").
fn assert_every_lane_named(lanes: &Lanes, spans: &[Span]) {
    for name in lanes.values().filter(|n| spans.iter().any(|s| s.0 == **n)) {
        assert!(!name.starts_with("thread "), "an unnamed lane: {name} in {lanes:?}");
    }
}

/// A trace's lane names by (pid, tid).
type Lanes<'a> = HashMap<(u64, u64), &'a str>;

/// A span: its lane, name, start and duration.
type Span<'a> = (&'a str, &'a str, f64, f64);

/// The trace's lanes and spans, borrowed from its events.
fn lanes_and_spans(events: &[Value]) -> (Lanes<'_>, Vec<Span<'_>>) {
    let mut lanes = HashMap::new();
    for e in events.iter().filter(|e| e["ph"] == "M" && e["name"] == "thread_name") {
        lanes.insert(
            (e["pid"].as_u64().unwrap(), e["tid"].as_u64().unwrap()),
            e["args"]["name"].as_str().unwrap(),
        );
    }
    let spans = (events.iter().filter(|e| e["ph"] == "X"))
        .map(|e| {
            let lane = lanes[&(e["pid"].as_u64().unwrap(), e["tid"].as_u64().unwrap())];
            let (ts, dur) = (e["ts"].as_f64().unwrap(), e["dur"].as_f64().unwrap());
            (lane, e["name"].as_str().unwrap(), ts, dur)
        })
        .collect();
    (lanes, spans)
}

#[test]
fn editor_trace_names_every_lane() {
    let xvfb = common::Xvfb::start("1024x768x24");
    let dir = std::env::temp_dir().join(format!("coal-edit-trace-{}", std::process::id()));
    let path = dir.join("trace.json");
    let o = Command::new(env!("CARGO_BIN_EXE_coal"))
        .args(["edit", "--validate", "--frames", "6", "--size", "800x600", "--config-dir"])
        .arg(dir.join("config"))
        .arg("--trace")
        .arg(&path)
        .env("DISPLAY", &xvfb.display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run coal edit");
    assert_clean_run(&o);
    let trace: Value = serde_json::from_str(&std::fs::read_to_string(&path).expect("trace")).expect("JSON");
    let (lanes, spans) = lanes_and_spans(trace["traceEvents"].as_array().expect("traceEvents"));
    assert!(spans.iter().any(|s| s.1 == "display-list build"), "the planner's lanes are in the trace");
    assert_every_lane_named(&lanes, &spans);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_trace_has_worker_lanes_and_gpu_pass_spans() {
    let path = std::env::temp_dir().join(format!("coal-trace-{}.json", std::process::id()));
    let out = std::env::temp_dir().join(format!("coal-trace-{}.png", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_coal"))
        .args(["render", "--validate", "--frames", "30", "--size", "128x128"])
        .args(["--trace", path.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .expect("run coal");
    assert_clean_run(&o);
    let trace: Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("trace written")).expect("JSON");
    let (lanes, spans) = lanes_and_spans(trace["traceEvents"].as_array().expect("traceEvents"));
    for s in &spans {
        assert!(s.3 >= 0.0 && s.2 >= 0.0, "{s:?}");
    }

    let workers: Vec<&&str> = lanes
        .values()
        .filter(|name| name.starts_with("record worker"))
        .filter(|name| spans.iter().any(|s| s.0 == **name && s.1.starts_with("record ")))
        .collect();
    assert!(workers.len() >= 2, "two worker lanes must record secondaries: {lanes:?}");
    assert!(spans.iter().any(|s| s.1 == "record forward"), "recording spans name their pass");
    for name in
        ["update", "extract", "plan", "plan graph", "display-list build", "submit", "wait for frame slot"]
    {
        assert!(spans.iter().any(|s| s.1 == name), "no '{name}' span");
    }

    assert_every_lane_named(&lanes, &spans);

    let gpu: Vec<_> = spans.iter().filter(|s| s.0.contains("GPU")).collect();
    for pass in ["shadow 0", "forward", "tonemap"] {
        let count = gpu.iter().filter(|s| s.1 == pass).count();
        assert_eq!(count, 30, "one GPU span per frame for {pass}");
    }

    // Frame pipelining: the next frame's update or extraction overlaps this frame's planning
    // or recording.
    let main: Vec<_> = spans.iter().filter(|s| s.1 == "plan" || s.1.starts_with("record ")).collect();
    let overlapping = spans
        .iter()
        .filter(|s| s.0 == "update")
        .filter(|u| main.iter().any(|m| m.2 < u.2 + u.3 && u.2 < m.2 + m.3))
        .count();
    assert!(overlapping > 0, "no update overlaps planning or recording");
    let _ = std::fs::remove_file(&path);
}
