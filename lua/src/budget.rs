//! The instruction and time budget of one script call: charged by the sandbox's count hook and
//! by the library wrappers that do work in C, reset by the host before each call, and forgiven
//! for slow scene API calls (asset loading).

use crate::limits::ScriptLimits;
use std::ffi::{CStr, CString};
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::time::Instant;

/// The budget is checked every this many VM instructions: often enough to stop a loop within
/// microseconds of its limit, rarely enough that the check costs about 1% of run time.
pub(crate) const HOOK_EVERY: u32 = 1000;

/// Work one call may still do. Shared by the count hook, the library wrappers that charge
/// for work done in C, and the host that resets it before each call.
pub(crate) struct Budget {
    limit: u64,
    time_limit_ns: Option<u64>,
    origin: Instant,
    used: AtomicU64,
    started_ns: AtomicU64,
    /// The call number the driver last wrote (see `run_updates` in `sandbox.lua`).
    call: AtomicI64,
    spent: AtomicBool,
    /// The count hook's error messages, made here so the hook allocates nothing in Rust.
    over_budget: CString,
    over_time: CString,
}

impl Budget {
    pub(crate) fn new(limits: &ScriptLimits) -> Budget {
        Budget {
            limit: limits.instructions_per_call,
            time_limit_ns: limits.time_per_call.map(|t| t.as_nanos().min(u64::MAX as u128) as u64),
            origin: Instant::now(),
            used: AtomicU64::new(0),
            started_ns: AtomicU64::new(0),
            call: AtomicI64::new(0),
            spent: AtomicBool::new(false),
            over_budget: CString::new(format!(
                "instruction budget exceeded ({} instructions per call)",
                limits.instructions_per_call
            ))
            .unwrap_or_default(),
            over_time: CString::new(format!(
                "time limit per call exceeded ({} ms)",
                limits.time_per_call.map_or(0, |t| t.as_millis())
            ))
            .unwrap_or_default(),
        }
    }

    fn now_ns(&self) -> u64 {
        self.origin.elapsed().as_nanos().min(u64::MAX as u128) as u64
    }

    /// A fresh budget for the next call.
    pub(crate) fn reset(&self) {
        self.used.store(0, Ordering::Relaxed);
        self.spent.store(false, Ordering::Relaxed);
        if self.time_limit_ns.is_some() {
            self.started_ns.store(self.now_ns(), Ordering::Relaxed);
        }
    }

    /// Takes `time` spent in a slow scene API call (loading a model) off the call's time limit:
    /// the limit is there to stop runaway scripts, not asset loading.
    pub(crate) fn forgive(&self, time: std::time::Duration) {
        let ns = time.as_nanos().min(u64::MAX as u128) as u64;
        self.started_ns.fetch_add(ns, Ordering::Relaxed);
    }

    /// Whether the current call ran out (its error may have been caught and re-raised since).
    pub(crate) fn spent(&self) -> bool {
        self.spent.load(Ordering::Relaxed)
    }

    /// Charges `units` instructions' worth of work: `Err` with the message once the call is
    /// over budget or over time (and from then on until the next reset).
    fn charge(&self, units: u64) -> Result<(), &CStr> {
        let used = self.used.fetch_add(units, Ordering::Relaxed).saturating_add(units);
        let late = self.time_limit_ns.is_some_and(|limit| {
            self.now_ns().saturating_sub(self.started_ns.load(Ordering::Relaxed)) > limit
        });
        if used > self.limit || late || self.spent() {
            self.spent.store(true, Ordering::Relaxed);
            return Err(if used > self.limit || !late { &self.over_budget } else { &self.over_time });
        }
        Ok(())
    }

    /// [`Budget::charge`] as a Lua error, for the library wrappers.
    pub(crate) fn spend(&self, units: u64) -> mlua::Result<()> {
        self.charge(units).map_err(|m| mlua::Error::RuntimeError(m.to_string_lossy().into_owned()))
    }

    /// The count hook: a new call number from the driver starts a fresh budget.
    pub(crate) fn tick(&self, call: i64) -> Result<(), &CStr> {
        if self.call.swap(call, Ordering::Relaxed) != call {
            self.reset();
        }
        self.charge(HOOK_EVERY as u64)
    }
}
