use super::{Profiler, SpanKind};
use serde_json::Value;
use std::collections::{HashMap, HashSet};
use std::sync::Barrier;

fn events(profiler: &Profiler) -> Vec<Value> {
    let json: Value = serde_json::from_str(&profiler.to_chrome_json()).expect("trace is valid JSON");
    assert_eq!(json["displayTimeUnit"], "ms");
    json["traceEvents"].as_array().expect("traceEvents is an array").clone()
}

fn complete_events<'a>(events: &'a [Value], name: &str) -> Vec<&'a Value> {
    events.iter().filter(|e| e["ph"] == "X" && e["name"] == name).collect()
}

/// (pid, tid) -> thread_name, from the metadata events.
fn thread_names(events: &[Value]) -> HashMap<(u64, u64), String> {
    events
        .iter()
        .filter(|e| e["ph"] == "M" && e["name"] == "thread_name")
        .map(|e| {
            let key = (e["pid"].as_u64().unwrap(), e["tid"].as_u64().unwrap());
            (key, e["args"]["name"].as_str().unwrap().to_owned())
        })
        .collect()
}

fn lane_name(events: &[Value], event: &Value) -> String {
    let key = (event["pid"].as_u64().unwrap(), event["tid"].as_u64().unwrap());
    thread_names(events).get(&key).cloned().unwrap_or_default()
}

#[test]
fn profiler_is_a_cheap_shared_handle() {
    fn assert_send_sync<T: Send + Sync + Clone>() {}
    assert_send_sync::<Profiler>();
}

#[test]
fn spans_from_two_threads_land_on_two_named_lanes() {
    let profiler = Profiler::new();
    profiler.start();
    // Both threads are inside their span at once: the lanes must not depend on taking turns.
    let barrier = Barrier::new(2);
    std::thread::scope(|s| {
        for name in ["update", "record"] {
            let (profiler, barrier) = (&profiler, &barrier);
            s.spawn(move || {
                profiler.name_thread(name);
                let _span = profiler.span(&format!("{name} work"));
                barrier.wait();
            });
        }
    });
    let events = events(&profiler);
    let update = complete_events(&events, "update work");
    let record = complete_events(&events, "record work");
    assert_eq!((update.len(), record.len()), (1, 1));
    assert_ne!(update[0]["tid"], record[0]["tid"]);
    assert_eq!(update[0]["pid"], record[0]["pid"]);
    assert_eq!(lane_name(&events, update[0]), "update");
    assert_eq!(lane_name(&events, record[0]), "record");
}

#[test]
fn unnamed_thread_falls_back_to_its_os_name() {
    let profiler = Profiler::new();
    profiler.start();
    let worker = std::thread::Builder::new().name("rayon-worker-7".into());
    let (a, b) = (profiler.clone(), profiler.clone());
    worker.spawn(move || drop(a.span("job"))).unwrap().join().unwrap();
    std::thread::spawn(move || drop(b.span("anonymous job"))).join().unwrap();
    let events = events(&profiler);
    assert_eq!(lane_name(&events, complete_events(&events, "job")[0]), "rayon-worker-7");
    assert!(lane_name(&events, complete_events(&events, "anonymous job")[0]).starts_with("thread "));
}

#[test]
fn nested_spans_nest_in_time() {
    let profiler = Profiler::new();
    profiler.start();
    {
        let _frame = profiler.span("frame");
        std::thread::sleep(std::time::Duration::from_millis(1));
        let _cull = profiler.span("cull");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    let events = events(&profiler);
    let (parent, child) = (complete_events(&events, "frame")[0], complete_events(&events, "cull")[0]);
    let span = |e: &Value| {
        let ts = e["ts"].as_f64().unwrap();
        (ts, ts + e["dur"].as_f64().unwrap())
    };
    let ((p0, p1), (c0, c1)) = (span(parent), span(child));
    assert!(p0 <= c0 && c1 <= p1, "child {c0}..{c1} outside parent {p0}..{p1}");
    assert!(c0 - p0 >= 1000.0, "ts is in microseconds");
    assert_eq!(parent["tid"], child["tid"]);
    let order = |name| events.iter().position(|e| e["name"] == name).unwrap();
    assert!(order("frame") < order("cull"), "parents are written before their children");
}

#[test]
fn gpu_spans_land_on_a_lane_named_gpu() {
    let profiler = Profiler::new();
    profiler.start();
    let _cpu = profiler.span("submit");
    profiler.gpu_span("shadow", 3, 1_000, 251_500);
    profiler.gpu_span("inverted", 3, 9_000, 8_000);
    drop(_cpu);
    let events = events(&profiler);
    let gpu = complete_events(&events, "shadow")[0];
    assert!(lane_name(&events, gpu).contains("GPU"));
    assert_eq!(gpu["cat"], "gpu");
    assert_eq!(gpu["ts"].as_f64(), Some(1.0));
    assert_eq!(gpu["dur"].as_f64(), Some(250.5));
    assert_eq!(gpu["args"]["frame"], 3);
    assert_eq!(complete_events(&events, "inverted")[0]["dur"].as_f64(), Some(0.0));
    let cpu = complete_events(&events, "submit")[0];
    assert_ne!((&cpu["pid"], &cpu["tid"]), (&gpu["pid"], &gpu["tid"]));
    let process = events
        .iter()
        .find(|e| e["ph"] == "M" && e["name"] == "process_name" && e["pid"] == gpu["pid"])
        .expect("the GPU process is named");
    assert_eq!(process["args"]["name"], "GPU");
}

#[test]
fn idle_profiler_records_nothing() {
    let profiler = Profiler::new();
    assert!(!profiler.is_recording());
    {
        let mut span = profiler.span_with("frame", &[("frame", &1)]);
        span.arg("draws", 3);
        assert!(!span.is_recording());
    }
    profiler.gpu_span("forward", 1, 0, 10);
    profiler.frame_marker(1);
    assert!(profiler.summary().is_empty());
    assert!(events(&profiler).iter().all(|e| e["ph"] == "M"));

    profiler.start();
    profiler.stop();
    drop(profiler.span("after stop"));
    assert!(profiler.summary().is_empty());
}

#[test]
fn restart_discards_the_previous_capture_and_spans_open_across_it() {
    let profiler = Profiler::new();
    profiler.start();
    drop(profiler.span("old"));
    let open = profiler.span("straddles restart");
    profiler.start();
    drop(open);
    drop(profiler.span("new"));
    let names: Vec<_> = profiler.summary().into_iter().map(|s| s.name).collect();
    assert_eq!(names, ["new"]);
}

#[test]
fn trace_json_parses_and_every_complete_event_is_well_formed() {
    let profiler = Profiler::new();
    profiler.start();
    profiler.name_thread("main \"quoted\" \\ lane");
    profiler.frame_marker(7);
    {
        let mut span = profiler.span_with("record \"forward\"", &[("pass", &"forward\n"), ("frame", &7)]);
        span.arg("draws", 42);
    }
    profiler.gpu_span("forward", 7, 10, 20);
    let events = events(&profiler);
    let complete: Vec<_> = events.iter().filter(|e| e["ph"] == "X").collect();
    assert_eq!(complete.len(), 2);
    for e in &complete {
        assert!(e["ts"].as_f64().is_some_and(|ts| ts >= 0.0), "{e}");
        assert!(e["dur"].as_f64().is_some_and(|dur| dur >= 0.0), "{e}");
        assert!(e["pid"].is_u64() && e["tid"].is_u64() && e["name"].is_string(), "{e}");
    }
    let cpu = complete_events(&events, "record \"forward\"")[0];
    assert_eq!(cpu["cat"], "cpu");
    assert_eq!(cpu["args"]["pass"], "forward\n");
    assert_eq!(cpu["args"]["draws"], "42");
    assert_eq!(lane_name(&events, cpu), "main \"quoted\" \\ lane");
    let marker = events.iter().find(|e| e["ph"] == "i").expect("frame marker");
    assert_eq!(
        (&marker["name"], &marker["s"], &marker["args"]["frame"]),
        (&"frame 7".into(), &"g".into(), &7.into())
    );
}

#[test]
fn metadata_names_every_tid_used() {
    let profiler = Profiler::new();
    profiler.start();
    std::thread::scope(|s| {
        for i in 0..3 {
            let profiler = &profiler;
            s.spawn(move || {
                profiler.frame_marker(i);
                drop(profiler.span("work"));
            });
        }
    });
    profiler.gpu_span("forward", 0, 0, 1);
    let events = events(&profiler);
    let names = thread_names(&events);
    let used: HashSet<(u64, u64)> = events
        .iter()
        .filter(|e| e["ph"] != "M")
        .map(|e| (e["pid"].as_u64().unwrap(), e["tid"].as_u64().unwrap()))
        .collect();
    assert_eq!(used.len(), 4, "3 CPU lanes and the GPU lane");
    for key in used {
        assert!(names.contains_key(&key), "{key:?} has no thread_name");
    }
    let sort_indexed = events.iter().filter(|e| e["name"] == "thread_sort_index").count();
    assert_eq!(sort_indexed, names.len());
}

#[test]
fn summary_counts_totals_and_medians_per_name() {
    let profiler = Profiler::new();
    profiler.start();
    for (i, dur) in [100, 300, 200, 1000].into_iter().enumerate() {
        profiler.gpu_span("forward", i as u64, 0, dur);
    }
    profiler.gpu_span("shadow", 0, 0, 50);
    drop(profiler.span("forward"));
    let stats = profiler.summary();
    assert_eq!(stats.len(), 3, "CPU and GPU spans of one name are kept apart");
    let forward = &stats[0];
    assert_eq!((forward.kind, forward.name.as_str()), (SpanKind::Gpu, "forward"));
    assert_eq!((forward.count, forward.total_ns, forward.median_ns, forward.max_ns), (4, 1600, 250, 1000));
    assert!(stats.iter().any(|s| s.kind == SpanKind::Cpu && s.name == "forward" && s.count == 1));
}

#[test]
fn write_is_atomic_and_leaves_no_temp_file() {
    let dir = std::env::temp_dir().join(format!("coal-profile-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("frame.json");
    std::fs::write(&path, "stale").unwrap();

    let profiler = Profiler::new();
    profiler.start();
    drop(profiler.span("frame"));
    profiler.write_chrome_trace(&path).unwrap();

    let written: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(complete_events(written["traceEvents"].as_array().unwrap(), "frame").len(), 1);
    let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(leftovers, ["frame.json"]);

    assert!(profiler.write_chrome_trace(&dir.join("missing").join("frame.json")).is_err());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "a failed write leaves nothing behind");
    std::fs::remove_dir_all(&dir).unwrap();
}
