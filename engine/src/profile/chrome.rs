//! Chrome Trace Event Format output (the JSON object form), as Perfetto and chrome://tracing read
//! it.
//!
//! Layout: pid 1 is the engine ("coal"), one tid per CPU thread; pid 2 is the GPU, one tid named
//! "GPU". Spans are "X" (complete) events, frame markers global "i" (instant) events, and "M"
//! (metadata) events name and order the processes and threads. Times are microseconds, written
//! as exact decimals of the nanosecond values (`1234.567`) rather than through `f64` formatting,
//! so a child's end can never round past its parent's.

use super::{Capture, CpuSpan};
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Chrome trace pid of the CPU threads.
pub(crate) const CPU_PID: u32 = 1;
/// Chrome trace pid of the GPU lane: a separate process so it gets its own group below the CPU.
pub(crate) const GPU_PID: u32 = 2;
/// The GPU lane's tid within [`GPU_PID`].
pub(crate) const GPU_TID: u32 = 1;

/// Writes the whole trace as one JSON object.
pub(crate) fn write_trace(capture: &Capture, w: &mut impl Write) -> io::Result<()> {
    w.write_all(b"{\"traceEvents\":[\n")?;
    let mut events = EventList { w, first: true };

    events.metadata(CPU_PID, 0, "process_name", "name", &Str("coal"))?;
    events.metadata(CPU_PID, 0, "process_sort_index", "sort_index", &0)?;
    events.metadata(GPU_PID, 0, "process_name", "name", &Str("GPU"))?;
    events.metadata(GPU_PID, 0, "process_sort_index", "sort_index", &1)?;
    events.metadata(GPU_PID, GPU_TID, "thread_name", "name", &Str("GPU"))?;
    events.metadata(GPU_PID, GPU_TID, "thread_sort_index", "sort_index", &0)?;

    for (tid, name, spans) in &capture.lanes {
        let marks = capture.markers.iter().any(|m| m.tid == *tid);
        // A named thread pool records nothing on most threads most of the time: empty tracks are noise.
        if spans.is_empty() && !marks {
            continue;
        }
        events.metadata(CPU_PID, *tid, "thread_name", "name", &Str(name))?;
        events.metadata(CPU_PID, *tid, "thread_sort_index", "sort_index", &thread_sort_index(name, *tid))?;

        let mut spans: Vec<&CpuSpan> = spans.iter().collect();
        // Spans were pushed as they ended (children first); viewers nest best with parents first.
        spans.sort_by_key(|s| (s.start_ns, std::cmp::Reverse(s.end_ns)));
        for span in spans {
            events.begin()?;
            write!(events.w, "{{\"ph\":\"X\",\"cat\":\"cpu\",\"pid\":{CPU_PID},\"tid\":{tid},\"name\":")?;
            json_str(events.w, &span.name)?;
            write_times(events.w, span.start_ns, span.end_ns)?;
            events.w.write_all(b",\"args\":{")?;
            for (i, (key, value)) in span.args.iter().enumerate() {
                if i > 0 {
                    events.w.write_all(b",")?;
                }
                json_str(events.w, key)?;
                events.w.write_all(b":")?;
                json_str(events.w, value)?;
            }
            events.w.write_all(b"}}")?;
        }
    }

    let mut gpu: Vec<_> = capture.gpu.iter().collect();
    gpu.sort_by_key(|s| (s.start_ns, std::cmp::Reverse(s.end_ns)));
    for span in gpu {
        events.begin()?;
        write!(events.w, "{{\"ph\":\"X\",\"cat\":\"gpu\",\"pid\":{GPU_PID},\"tid\":{GPU_TID},\"name\":")?;
        json_str(events.w, &span.name)?;
        write_times(events.w, span.start_ns, span.end_ns)?;
        write!(events.w, ",\"args\":{{\"frame\":{}}}}}", span.frame)?;
    }

    for marker in &capture.markers {
        events.begin()?;
        // Scope "g": drawn as a line across every track, which is what a frame boundary is.
        write!(
            events.w,
            "{{\"ph\":\"i\",\"s\":\"g\",\"cat\":\"frame\",\"pid\":{CPU_PID},\"tid\":{},\"name\":\"frame {}\",\
             \"ts\":{},\"args\":{{\"frame\":{}}}}}",
            marker.tid,
            marker.frame,
            Micros(marker.ts_ns),
            marker.frame
        )?;
    }

    w.write_all(b"\n],\"displayTimeUnit\":\"ms\"}\n")
}

/// Writes the trace next to `path` and renames it into place.
pub(crate) fn write_file_atomically(capture: &Capture, path: &Path) -> io::Result<()> {
    let temp = temp_path(path);
    let result = (|| {
        let mut w = BufWriter::new(File::create(&temp)?);
        write_trace(capture, &mut w)?;
        let file = w.into_inner().map_err(io::IntoInnerError::into_error)?;
        // Without the sync, a crash after the rename can leave an empty file under the final name.
        file.sync_all()?;
        fs::rename(&temp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&temp);
    }
    result
}

/// Same directory (a rename across file systems is not atomic), hidden, and unique per process so
/// two processes writing the same trace don't share a temporary.
fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Orders CPU tracks by pipeline stage, then by first use. Matched on the name because lanes are
/// named by the engine's threads ("update", "record 2", "rayon-worker-3"), not declared here.
fn thread_sort_index(name: &str, tid: u32) -> i64 {
    const STAGES: [&str; 9] =
        ["main", "update", "extract", "plan", "record", "rayon", "submit", "present", "gpu"];
    let name = name.to_ascii_lowercase();
    let stage = STAGES.iter().position(|s| name.contains(s)).unwrap_or(STAGES.len());
    stage as i64 * 1000 + i64::from(tid)
}

/// Comma-separates events in the `traceEvents` array.
struct EventList<'w, W: Write> {
    w: &'w mut W,
    first: bool,
}

impl<W: Write> EventList<'_, W> {
    fn begin(&mut self) -> io::Result<()> {
        if !std::mem::take(&mut self.first) {
            self.w.write_all(b",\n")?;
        }
        Ok(())
    }

    fn metadata(
        &mut self,
        pid: u32,
        tid: u32,
        name: &str,
        key: &str,
        value: &dyn std::fmt::Display,
    ) -> io::Result<()> {
        self.begin()?;
        write!(
            self.w,
            "{{\"ph\":\"M\",\"pid\":{pid},\"tid\":{tid},\"name\":\"{name}\",\"args\":{{\"{key}\":{value}}}}}"
        )
    }
}

fn write_times(w: &mut impl Write, start_ns: u64, end_ns: u64) -> io::Result<()> {
    write!(w, ",\"ts\":{},\"dur\":{}", Micros(start_ns), Micros(end_ns.saturating_sub(start_ns)))
}

fn json_str(w: &mut impl Write, s: &str) -> io::Result<()> {
    serde_json::to_writer(w, s).map_err(io::Error::from)
}

/// Nanoseconds shown as microseconds with three exact decimals.
struct Micros(u64);

impl std::fmt::Display for Micros {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{:03}", self.0 / 1000, self.0 % 1000)
    }
}

/// A JSON string literal, for metadata values.
struct Str<'a>(&'a str);

impl std::fmt::Display for Str<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let quoted = serde_json::to_string(self.0).map_err(|_| std::fmt::Error)?;
        f.write_str(&quoted)
    }
}
