//! GPU timestamps on the CPU clock, so GPU pass spans line up with CPU spans in a trace.

use crate::context::Device;
use crate::error::{VkError, VkResult};
use ash::vk;
use coal_engine::profile::Profiler;
use std::sync::Arc;

/// Maps GPU timestamp ticks onto the CPU clock: through VK_EXT_calibrated_timestamps where the
/// device has it (exact to its reported deviation), otherwise by one timestamp taken at start-up
/// between two CPU readings (good to about the submission latency).
#[derive(Clone, Copy, Debug)]
pub(super) struct GpuClock {
    cpu: std::time::Instant,
    gpu_ns: f64,
    period_ns: f64,
    pub(super) valid: bool,
}

impl GpuClock {
    pub(super) fn measure(device: &Arc<Device>) -> VkResult<GpuClock> {
        let period_ns = device.properties.limits.timestamp_period as f64;
        if let Some(clock) = GpuClock::calibrated(device, period_ns) {
            return Ok(clock);
        }
        // SAFETY: plain object creation, destroyed below.
        let pool = unsafe {
            device.raw.create_query_pool(
                &vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(1),
                None,
            )
        }
        .map_err(VkError::call("vkCreateQueryPool"))?;
        tracing::debug!("GPU clock from a timestamp between two CPU readings");
        let before = std::time::Instant::now();
        let result = device.one_shot("clock calibration", |cmd| unsafe {
            // SAFETY: `cmd` is recording; the query is reset before it is written.
            device.raw.cmd_reset_query_pool(cmd, pool, 0, 1);
            device.raw.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, pool, 0);
        });
        let after = std::time::Instant::now();
        let mut ticks = [0u64; 1];
        // SAFETY: the submission finished in one_shot.
        let read =
            unsafe { device.raw.get_query_pool_results(pool, 0, &mut ticks, vk::QueryResultFlags::TYPE_64) };
        unsafe { device.raw.destroy_query_pool(pool, None) };
        result?;
        Ok(GpuClock {
            cpu: before + (after - before) / 2,
            gpu_ns: ticks[0] as f64 * period_ns,
            period_ns,
            valid: read.is_ok() && period_ns > 0.0,
        })
    }

    /// From calibrated timestamps: the device tick and CLOCK_MONOTONIC of one instant, and
    /// CLOCK_MONOTONIC read again next to an `Instant` (Rust's `Instant` is CLOCK_MONOTONIC on
    /// Linux, but it exposes no raw value) to turn the pair into an `Instant`.
    fn calibrated(device: &Device, period_ns: f64) -> Option<GpuClock> {
        let (ticks, monotonic_ns, deviation) = device.calibrated_timestamps()?;
        tracing::debug!("GPU clock from calibrated timestamps (max deviation {deviation} ns)");
        let mut now = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        let instant = std::time::Instant::now();
        // SAFETY: clock_gettime writes the timespec it is given.
        if unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut now) } != 0 {
            return None;
        }
        let now_ns = now.tv_sec as u64 * 1_000_000_000 + now.tv_nsec as u64;
        let cpu =
            instant.checked_sub(std::time::Duration::from_nanos(now_ns.saturating_sub(monotonic_ns)))?;
        Some(GpuClock { cpu, gpu_ns: ticks as f64 * period_ns, period_ns, valid: period_ns > 0.0 })
    }

    /// A GPU tick count as nanoseconds on `profiler`'s axis.
    pub(super) fn profiler_ns(&self, profiler: &Profiler, ticks: u64) -> u64 {
        let now_profiler = profiler.now_ns() as f64;
        let since_calibration = self.cpu.elapsed().as_nanos() as f64;
        let gpu_since_calibration = ticks as f64 * self.period_ns - self.gpu_ns;
        (now_profiler - since_calibration + gpu_since_calibration).max(0.0) as u64
    }
}
