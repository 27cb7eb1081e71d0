//! `coal render --frames N --trace FILE`: one Chrome trace with named CPU lanes (update, the
//! main thread, at least two recording workers) and a GPU lane with a span per pass per frame.

mod common;

use common::run::assert_clean_run;
use serde_json::Value;
use std::collections::HashMap;
use std::process::Command;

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
    let events = trace["traceEvents"].as_array().expect("traceEvents");

    let mut lanes: HashMap<(u64, u64), String> = HashMap::new();
    for e in events.iter().filter(|e| e["ph"] == "M" && e["name"] == "thread_name") {
        lanes.insert(
            (e["pid"].as_u64().unwrap(), e["tid"].as_u64().unwrap()),
            e["args"]["name"].as_str().unwrap().into(),
        );
    }
    let spans: Vec<(&str, &str, f64, f64)> = events
        .iter()
        .filter(|e| e["ph"] == "X")
        .map(|e| {
            let lane = &lanes[&(e["pid"].as_u64().unwrap(), e["tid"].as_u64().unwrap())];
            let (ts, dur) = (e["ts"].as_f64().unwrap(), e["dur"].as_f64().unwrap());
            assert!(dur >= 0.0 && ts >= 0.0, "{e}");
            (lane.as_str(), e["name"].as_str().unwrap(), ts, dur)
        })
        .collect();

    let workers: Vec<&String> = lanes
        .values()
        .filter(|name| name.starts_with("record worker"))
        .filter(|name| spans.iter().any(|s| s.0 == name.as_str() && s.1.starts_with("record ")))
        .collect();
    assert!(workers.len() >= 2, "two worker lanes must record secondaries: {lanes:?}");
    assert!(spans.iter().any(|s| s.1 == "record forward"), "recording spans name their pass");
    for name in
        ["update", "extract", "plan", "plan graph", "display-list build", "submit", "wait for frame slot"]
    {
        assert!(spans.iter().any(|s| s.1 == name), "no '{name}' span");
    }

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
