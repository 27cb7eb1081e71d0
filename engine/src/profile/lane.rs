//! Per-thread span buffers ("lanes") and the thread-local lookup that finds the calling thread's.
//!
//! Each thread that records gets its own `Mutex<Vec<..>>`, registered once in the profiler's list.
//! The mutex is only ever contended by an export, so two rayon workers recording at once never
//! serialise on a shared lock.

use super::{lock, CpuSpan, Inner};
use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// One CPU thread's buffer: a track in the trace.
pub(crate) struct ThreadLane {
    /// Chrome trace `tid`: 1-based, in order of first use, unique within one profiler.
    pub(crate) tid: u32,
    /// Shown as the track name; set by `Profiler::name_thread` or taken from the OS thread.
    pub(crate) name: Mutex<String>,
    /// Finished spans, in the order they ended (children before their parents).
    pub(crate) spans: Mutex<Vec<CpuSpan>>,
}

/// Hands out profiler ids, so a thread-local entry of a dropped profiler can never match a new one
/// (an `Arc` address could be reused).
static NEXT_PROFILER_ID: AtomicU64 = AtomicU64::new(1);

pub(crate) fn next_profiler_id() -> u64 {
    NEXT_PROFILER_ID.fetch_add(1, Ordering::Relaxed)
}

thread_local! {
    /// (profiler id, this thread's lane in it). Usually one entry: a linear scan beats a map. The
    /// `Arc` (not a `Weak`) keeps the per-span lookup free of reference-count traffic.
    static LANES: RefCell<Vec<(u64, Arc<ThreadLane>)>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` on the calling thread's lane in `inner`, registering the lane on first use.
///
/// Returns `None` only while the thread is being torn down (its thread-locals are gone), where the
/// event is dropped rather than panicking inside a destructor.
pub(crate) fn with_lane<R>(inner: &Inner, f: impl FnOnce(&ThreadLane) -> R) -> Option<R> {
    LANES
        .try_with(|lanes| {
            if let Some((_, lane)) = lanes.borrow().iter().find(|(id, _)| *id == inner.id) {
                return f(lane);
            }
            let lane = register(inner);
            let mut lanes = lanes.borrow_mut();
            // A strong count of 1 means the profiler that owned the lane is gone; prune it here, off
            // the hot path, so long-lived threads don't accumulate dead lanes across test runs.
            lanes.retain(|(_, lane)| Arc::strong_count(lane) > 1);
            lanes.push((inner.id, lane.clone()));
            drop(lanes);
            f(&lane)
        })
        .ok()
}

fn register(inner: &Inner) -> Arc<ThreadLane> {
    let mut all = lock(&inner.lanes);
    let tid = all.len() as u32 + 1;
    let lane = Arc::new(ThreadLane {
        tid,
        name: Mutex::new(default_thread_name(tid)),
        spans: Mutex::new(Vec::new()),
    });
    all.push(lane.clone());
    lane
}

/// The OS thread name where there is one ("main", "rayon-worker-3" for a pool built with a
/// `thread_name`), else `thread N` with N the lane's tid.
fn default_thread_name(tid: u32) -> String {
    match std::thread::current().name() {
        Some(name) => name.to_owned(),
        None => format!("thread {tid}"),
    }
}
