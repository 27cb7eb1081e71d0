//! The frame profiler: CPU spans per thread, GPU spans per pass, frame markers, written as one
//! Chrome Trace Event Format JSON file that opens in Perfetto (ui.perfetto.dev) and
//! chrome://tracing.
//!
//! A [`Profiler`] is either recording or idle. Idle, every call is one relaxed atomic load and
//! returns, so spans can stay in hot paths (per-worker command recording) permanently. Recording,
//! a span costs two clock reads, a thread-local lookup and a push into the calling thread's own
//! buffer; threads never share a lock per span.
//!
//! Times are nanoseconds since the profiler was created ([`Profiler::now_ns`]). GPU spans arrive
//! already on that axis: the Vulkan side converts timestamp-query ticks itself (calibrated
//! timestamps, or a CPU/GPU offset measured at start), see [`Profiler::gpu_span`].
//!
//! ```
//! use coal_engine::profile::Profiler;
//!
//! let profiler = Profiler::new();
//! profiler.start();
//! profiler.name_thread("update");
//! profiler.frame_marker(0);
//! {
//!     let mut frame = profiler.span_with("frame", &[("frame", &0)]);
//!     let _cull = profiler.span("cull");
//!     frame.arg("draws", 12);
//! }
//! let t = profiler.now_ns();
//! profiler.gpu_span("forward", 0, t, t + 1_000_000);
//! profiler.stop();
//! assert!(profiler.to_chrome_json().contains("\"GPU\""));
//! assert_eq!(profiler.summary().len(), 3);
//! ```

mod chrome;
mod lane;
mod summary;
/// Names the threads of rayon's global pool ("rayon worker N"), which builds the display lists
/// and loads assets, so they have named lanes in traces. Call it before anything uses the pool;
/// once the pool exists this does nothing.
pub fn name_global_pool_threads() {
    let _ = rayon::ThreadPoolBuilder::new()
        .thread_name(|i| format!("rayon worker {i} (display lists, assets)"))
        .build_global();
}

#[cfg(test)]
mod tests;

pub use summary::{SpanKind, SpanStats};

use lane::{with_lane, ThreadLane};
use std::fmt::{self, Display};
use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::Instant;

/// Records CPU and GPU spans while started; a handle that is cheap to clone and share between
/// threads (all clones record into the same trace).
#[derive(Clone)]
pub struct Profiler {
    inner: Arc<Inner>,
}

pub(crate) struct Inner {
    /// Keys this profiler's thread-local lanes.
    id: u64,
    recording: AtomicBool,
    /// Bumped by every `start`, so a span opened in an earlier capture is not recorded into this one.
    generation: AtomicU64,
    epoch: Instant,
    lanes: Mutex<Vec<Arc<ThreadLane>>>,
    gpu: Mutex<Vec<GpuSpan>>,
    markers: Mutex<Vec<FrameMarker>>,
}

/// A finished CPU span, in nanoseconds since the epoch.
#[derive(Clone)]
pub(crate) struct CpuSpan {
    pub(crate) name: Box<str>,
    pub(crate) start_ns: u64,
    pub(crate) end_ns: u64,
    pub(crate) args: Vec<(Box<str>, String)>,
}

#[derive(Clone)]
pub(crate) struct GpuSpan {
    pub(crate) name: Box<str>,
    pub(crate) frame: u64,
    pub(crate) start_ns: u64,
    pub(crate) end_ns: u64,
}

#[derive(Clone)]
pub(crate) struct FrameMarker {
    pub(crate) frame: u64,
    pub(crate) ts_ns: u64,
    /// The lane of the thread that marked it.
    pub(crate) tid: u32,
}

/// A copy of everything recorded, taken under each lock in turn so export never blocks recording
/// for longer than a `Vec` clone.
pub(crate) struct Capture {
    /// (tid, name, spans) per CPU thread, in tid order.
    pub(crate) lanes: Vec<(u32, String, Vec<CpuSpan>)>,
    pub(crate) gpu: Vec<GpuSpan>,
    pub(crate) markers: Vec<FrameMarker>,
}

/// Locks `mutex`, recovering the data if a thread panicked while holding it: a profiler must not
/// turn one panic into a cascade, and a half-pushed `Vec` is still a valid `Vec`.
pub(crate) fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Profiler {
    /// An idle profiler whose epoch (time 0 of [`Profiler::now_ns`]) is now.
    pub fn new() -> Self {
        Self {
            inner: Arc::new(Inner {
                id: lane::next_profiler_id(),
                recording: AtomicBool::new(false),
                generation: AtomicU64::new(0),
                epoch: Instant::now(),
                lanes: Mutex::new(Vec::new()),
                gpu: Mutex::new(Vec::new()),
                markers: Mutex::new(Vec::new()),
            }),
        }
    }

    /// Starts a new capture, discarding the previous one's events (thread names are kept).
    pub fn start(&self) {
        let inner = &*self.inner;
        inner.recording.store(false, Ordering::Relaxed);
        inner.generation.fetch_add(1, Ordering::Relaxed);
        for lane in lock(&inner.lanes).iter() {
            lock(&lane.spans).clear();
        }
        lock(&inner.gpu).clear();
        lock(&inner.markers).clear();
        inner.recording.store(true, Ordering::Relaxed);
    }

    /// Stops recording; what was captured stays readable until the next [`Profiler::start`].
    /// Spans still open finish into the capture when their guards drop.
    pub fn stop(&self) {
        self.inner.recording.store(false, Ordering::Relaxed);
    }

    /// Whether spans, GPU spans and markers are being recorded now.
    #[inline]
    pub fn is_recording(&self) -> bool {
        // Relaxed: the events themselves are published through mutexes; this flag only gates them.
        self.inner.recording.load(Ordering::Relaxed)
    }

    /// Nanoseconds since this profiler was created, on a monotonic clock: the time axis of every
    /// event. The GPU side samples this next to a GPU timestamp to map its ticks onto it.
    #[inline]
    pub fn now_ns(&self) -> u64 {
        self.inner.epoch.elapsed().as_nanos() as u64
    }

    /// Names the calling thread's lane (e.g. "update", "extract", "record"). Works while idle, so
    /// threads can be named once at startup; the last name wins. Unnamed threads use their OS
    /// name, else `thread N`.
    pub fn name_thread(&self, name: &str) {
        with_lane(&self.inner, |lane| *lock(&lane.name) = name.to_owned());
    }

    /// Opens a CPU span on the calling thread; it ends when the guard drops. Spans nest.
    #[inline]
    pub fn span(&self, name: &str) -> Span<'_> {
        self.span_with(name, &[])
    }

    /// Opens a CPU span with small key/values shown in the trace, e.g.
    /// `span_with("record", &[("pass", &pass.name), ("draws", &n)])`. Values are formatted only
    /// while recording, so an idle call allocates nothing.
    #[inline]
    pub fn span_with(&self, name: &str, args: &[(&str, &dyn Display)]) -> Span<'_> {
        if !self.is_recording() {
            return Span { active: None, _same_thread: PhantomData };
        }
        self.open(name, args)
    }

    #[cold]
    fn open(&self, name: &str, args: &[(&str, &dyn Display)]) -> Span<'_> {
        let active = ActiveSpan {
            inner: &self.inner,
            generation: self.inner.generation.load(Ordering::Relaxed),
            name: name.into(),
            args: args.iter().map(|(k, v)| ((*k).into(), v.to_string())).collect(),
            start_ns: self.now_ns(),
        };
        Span { active: Some(active), _same_thread: PhantomData }
    }

    /// Records a GPU span (one pass of one frame) on the "GPU" lane.
    ///
    /// `start_ns`/`end_ns` must already be on this profiler's axis ([`Profiler::now_ns`]): the
    /// caller converts timestamp-query ticks (times `timestampPeriod`) and adds the CPU-GPU offset
    /// from `VK_EXT_calibrated_timestamps` or from a query measured right after a CPU `now_ns`.
    /// Spans on the lane should not partially overlap (one queue); an `end_ns` before `start_ns`
    /// is clamped to a zero-length span.
    pub fn gpu_span(&self, name: &str, frame: u64, start_ns: u64, end_ns: u64) {
        if !self.is_recording() {
            return;
        }
        let span = GpuSpan { name: name.into(), frame, start_ns, end_ns: end_ns.max(start_ns) };
        lock(&self.inner.gpu).push(span);
    }

    /// Marks the start of `frame` at the current time, as an instant event across the whole trace.
    pub fn frame_marker(&self, frame: u64) {
        if !self.is_recording() {
            return;
        }
        let ts_ns = self.now_ns();
        if let Some(tid) = with_lane(&self.inner, |lane| lane.tid) {
            lock(&self.inner.markers).push(FrameMarker { frame, ts_ns, tid });
        }
    }

    /// The capture as Chrome Trace Event Format JSON (see [`Profiler::write_chrome_trace`]).
    pub fn to_chrome_json(&self) -> String {
        let mut out = Vec::new();
        // Writing into a Vec cannot fail, and every byte comes from a `&str` or a number.
        let _ = chrome::write_trace(&self.capture(), &mut out);
        String::from_utf8(out).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
    }

    /// Writes the capture to `path` as `{"traceEvents":[...],"displayTimeUnit":"ms"}`, through a
    /// temporary file in the same directory renamed over `path`, so a reader never sees half a
    /// trace and a failed write leaves any previous file intact.
    pub fn write_chrome_trace(&self, path: &std::path::Path) -> std::io::Result<()> {
        chrome::write_file_atomically(&self.capture(), path)
    }

    /// Per span name (CPU and GPU separately): count, total and median duration, largest total
    /// first. For benchmarks and a profiler panel.
    pub fn summary(&self) -> Vec<SpanStats> {
        summary::summarize(&self.capture())
    }

    fn capture(&self) -> Capture {
        let lanes = lock(&self.inner.lanes).clone();
        Capture {
            lanes: lanes
                .iter()
                .map(|lane| (lane.tid, lock(&lane.name).clone(), lock(&lane.spans).clone()))
                .collect(),
            gpu: lock(&self.inner.gpu).clone(),
            markers: lock(&self.inner.markers).clone(),
        }
    }
}

impl Default for Profiler {
    fn default() -> Self {
        Self::new()
    }
}

impl fmt::Debug for Profiler {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Profiler").field("recording", &self.is_recording()).finish_non_exhaustive()
    }
}

/// An open CPU span; it ends (and is recorded on the calling thread's lane) when dropped.
///
/// Not `Send`: a span belongs to the thread that opened it, so it must end there too.
#[must_use = "a span measures until this guard is dropped; `let _ = ...` drops it at once"]
pub struct Span<'p> {
    /// `None` when the profiler was idle at open: dropping costs a branch.
    active: Option<ActiveSpan<'p>>,
    _same_thread: PhantomData<*const ()>,
}

struct ActiveSpan<'p> {
    inner: &'p Inner,
    generation: u64,
    name: Box<str>,
    args: Vec<(Box<str>, String)>,
    start_ns: u64,
}

impl Span<'_> {
    /// Adds a key/value known only once the work is done (e.g. the number of draws recorded).
    /// Does nothing, and formats nothing, if the span is not being recorded.
    pub fn arg(&mut self, key: &str, value: impl Display) {
        if let Some(active) = &mut self.active {
            active.args.push((key.into(), value.to_string()));
        }
    }

    /// Whether this span will be recorded (the profiler was recording when it opened).
    pub fn is_recording(&self) -> bool {
        self.active.is_some()
    }
}

impl Drop for Span<'_> {
    fn drop(&mut self) {
        let Some(active) = self.active.take() else { return };
        let inner = active.inner;
        let end_ns = inner.epoch.elapsed().as_nanos() as u64;
        // A `start` since this span opened began a new capture; this span belongs to neither.
        if inner.generation.load(Ordering::Relaxed) != active.generation {
            return;
        }
        let span = CpuSpan { name: active.name, start_ns: active.start_ns, end_ns, args: active.args };
        with_lane(inner, |lane| lock(&lane.spans).push(span));
    }
}
