//! Live-object counters for leak hunting (`coal bench soak`, tests/soak.rs): what the device
//! holds right now, so a long run can compare its end against its warm-up.

use super::device::Device;
use std::sync::atomic::{AtomicI64, Ordering};

/// What is alive on a device at one moment. Every field is a count of live things, not a
/// running total, so a steady frame loop keeps each one flat.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ResourceCounts {
    /// Sub-allocations gpu-allocator holds (one per live buffer or image of Coal's own).
    pub allocations: u64,
    /// Bytes the live images and buffers asked for (their memory requirements). Not
    /// gpu-allocator's own sum, which includes alignment padding that depends on where in a
    /// block each allocation landed, so it moves by a few bytes whenever memory is freed and
    /// allocated again without anything leaking.
    pub allocated_bytes: u64,
    /// `vkAllocateMemory` blocks gpu-allocator holds (it sub-allocates from them).
    pub memory_blocks: u64,
    /// Their bytes.
    pub block_bytes: u64,
    /// Descriptor sets allocated by Coal's code and not yet freed, reset or destroyed with their
    /// pool.
    pub descriptor_sets: u64,
    /// Live [`crate::resources::Image`]s.
    pub images: u64,
    /// Live [`crate::resources::Buffer`]s.
    pub buffers: u64,
    /// Destructions waiting in the deferred-destruction queue ([`Device::retire`]).
    pub retired: u64,
}

impl ResourceCounts {
    /// The counters as (name, value) pairs, in declaration order (for reports and JSON).
    pub fn fields(&self) -> [(&'static str, u64); 8] {
        [
            ("allocations", self.allocations),
            ("allocated_bytes", self.allocated_bytes),
            ("memory_blocks", self.memory_blocks),
            ("block_bytes", self.block_bytes),
            ("descriptor_sets", self.descriptor_sets),
            ("images", self.images),
            ("buffers", self.buffers),
            ("retired", self.retired),
        ]
    }

    /// The counters as one JSON object.
    pub fn to_json(&self) -> String {
        let body: Vec<String> = self.fields().iter().map(|(k, v)| format!("\"{k}\":{v}")).collect();
        format!("{{{}}}", body.join(","))
    }
}

/// The counters a device keeps itself (gpu-allocator keeps the memory ones).
#[derive(Default)]
pub(crate) struct LiveObjects {
    // Signed: a decrement racing ahead of its increment must not wrap.
    pub descriptor_sets: AtomicI64,
    pub images: AtomicI64,
    pub buffers: AtomicI64,
    pub bytes: AtomicI64,
}

impl LiveObjects {
    pub fn add(counter: &AtomicI64, n: i64) {
        counter.fetch_add(n, Ordering::Relaxed);
    }

    fn get(counter: &AtomicI64) -> u64 {
        counter.load(Ordering::Relaxed).max(0) as u64
    }
}

impl Device {
    /// What the device holds now: gpu-allocator's allocations and blocks, Coal's live descriptor
    /// sets, images and buffers, and the deferred-destruction queue's length. Takes the
    /// allocator's lock and walks its blocks: cheap, but not for every draw.
    pub fn resource_counts(&self) -> ResourceCounts {
        let report = self.allocator().generate_report();
        let live = self.live();
        ResourceCounts {
            allocations: report.allocations.len() as u64,
            allocated_bytes: LiveObjects::get(&live.bytes),
            memory_blocks: report.blocks.len() as u64,
            block_bytes: report.total_capacity_bytes,
            descriptor_sets: LiveObjects::get(&live.descriptor_sets),
            images: LiveObjects::get(&live.images),
            buffers: LiveObjects::get(&live.buffers),
            retired: self.retired_len() as u64,
        }
    }

    /// Records `n` descriptor sets allocated (positive) or freed (negative) outside
    /// [`crate::pipelines::DescriptorPool`] (the editor's UI sets), so
    /// [`Device::resource_counts`] sees them.
    pub fn count_descriptor_sets(&self, n: i64) {
        LiveObjects::add(&self.live().descriptor_sets, n);
    }
}

/// The process's resident set size in bytes (VmRSS of /proc/self/status); `None` where there is
/// no procfs. On a CPU device (lavapipe) device memory is process memory, so this also covers
/// what no counter above sees: the driver's own memory.
pub fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: u64 = line.trim_start_matches("VmRSS:").trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kib * 1024)
}

/// CPU time the process has used so far, all its threads together (CLOCK_PROCESS_CPUTIME_ID):
/// what an idle figure divides by wall time.
pub fn process_cpu_time() -> Option<std::time::Duration> {
    let mut now = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes the timespec it is given.
    if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut now) } != 0 {
        return None;
    }
    Some(std::time::Duration::new(now.tv_sec as u64, now.tv_nsec as u32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn process_cpu_time_grows_with_work() {
        let before = process_cpu_time().expect("a process CPU clock");
        let mut x = 0u64;
        while process_cpu_time().unwrap() <= before {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
        assert!(process_cpu_time().unwrap() > before);
    }

    #[test]
    fn resident_bytes_reads_a_plausible_size_on_linux() {
        if cfg!(target_os = "linux") {
            let rss = resident_bytes().expect("VmRSS in /proc/self/status");
            // A running test binary is at least a megabyte and far below a terabyte.
            assert!((1 << 20..1 << 40).contains(&rss), "{rss}");
        }
    }

    #[test]
    fn counts_serialise_every_field_as_json() {
        let counts = ResourceCounts { descriptor_sets: 3, retired: 7, ..ResourceCounts::default() };
        let json = counts.to_json();
        assert!(json.starts_with("{\"allocations\":0,"), "{json}");
        assert!(json.contains("\"descriptor_sets\":3") && json.ends_with("\"retired\":7}"), "{json}");
    }
}
