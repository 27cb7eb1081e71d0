//! The sandboxed Lua state every script file runs in, and the instruction budget that stops a
//! runaway call.
//!
//! Only `string`, `table`, `math`, `utf8` and `coroutine` are opened; `io`, `os`, `package`
//! and `debug` never exist in the state, so nothing can reach them. `sandbox.lua` then removes
//! or replaces the base functions that could load code from disk or binary chunks, run unbounded
//! work in C, or catch the budget's error and go on.

use crate::context::{FrameSlot, ScriptInfo};
use crate::limits::ScriptLimits;
use mlua::{ffi, Function, Lua, LuaOptions, StdLib, Table, Value};
use std::ffi::{c_int, c_void, CStr, CString};
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The budget is checked every this many VM instructions: often enough to stop a loop within
/// microseconds of its limit, rarely enough that the check costs about 1% of run time.
const HOOK_EVERY: u32 = 1000;

/// The Lua half of the sandbox (see the module docs).
const PRELUDE: &str = include_str!("sandbox.lua");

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
    fn new(limits: &ScriptLimits) -> Budget {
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
    fn spend(&self, units: u64) -> mlua::Result<()> {
        self.charge(units).map_err(|m| mlua::Error::RuntimeError(m.to_string_lossy().into_owned()))
    }

    /// The count hook: a new call number from the driver starts a fresh budget.
    fn tick(&self, call: i64) -> Result<(), &CStr> {
        if self.call.swap(call, Ordering::Relaxed) != call {
            self.reset();
        }
        self.charge(HOOK_EVERY as u64)
    }
}

/// Registry keys (their addresses) of the budget and the driver's call table, for the hook.
static BUDGET_KEY: u8 = 0;
static CALLS_KEY: u8 = 0;

fn key(k: &'static u8) -> *const c_void {
    (k as *const u8).cast()
}

/// The count hook, in C: it raises the budget's error with `lua_error` like `lua.c`'s interrupt
/// hook does. mlua's hook wrapper resets the stack top on its error path, which, inside a hook,
/// runs the interrupted function's `__close` handlers right there, while Lua has hooks turned
/// off: a looping `__close` would never stop. Raised this way, they run during unwinding, after
/// the catching protected call has turned hooks back on.
unsafe extern "C-unwind" fn count_hook(state: *mut ffi::lua_State, _ar: *mut ffi::lua_Debug) {
    // SAFETY: Lua calls hooks on a running thread of a sandbox state with at least LUA_MINSTACK
    // free slots. `install_hook` put both registry entries there before any script ran; the
    // budget lives in the state's app data, so as long as the state. The pops only remove what
    // is pushed here (never the interrupted function's slots), and `lua_error` is reached with
    // no Rust value needing a drop.
    unsafe {
        ffi::lua_rawgetp(state, ffi::LUA_REGISTRYINDEX, key(&CALLS_KEY));
        ffi::lua_rawgeti(state, -1, 1);
        let call = ffi::lua_tointegerx(state, -1, std::ptr::null_mut());
        ffi::lua_rawgetp(state, ffi::LUA_REGISTRYINDEX, key(&BUDGET_KEY));
        let budget = ffi::lua_touserdata(state, -1) as *const Budget;
        ffi::lua_settop(state, -4);
        if budget.is_null() {
            return;
        }
        let Err(message) = (*budget).tick(call) else { return };
        ffi::luaL_where(state, 1);
        ffi::lua_pushstring(state, message.as_ptr());
        ffi::lua_concat(state, 2);
        ffi::lua_error(state);
    }
}

/// Sets [`count_hook`] on the main thread; coroutines made later inherit it (Lua copies the
/// hook into every new thread), so a loop inside a coroutine is counted too.
fn install_hook(lua: &Lua, budget: &Arc<Budget>, calls: &Table) -> mlua::Result<()> {
    let budget = Arc::as_ptr(budget) as *mut c_void;
    // SAFETY: `exec_raw` runs the closure protected, on the main state, with `calls` pushed as
    // its one argument at the top of the stack.
    unsafe {
        lua.exec_raw::<()>(calls.clone(), |state| {
            ffi::lua_rawsetp(state, ffi::LUA_REGISTRYINDEX, key(&CALLS_KEY));
            ffi::lua_pushlightuserdata(state, budget);
            ffi::lua_rawsetp(state, ffi::LUA_REGISTRYINDEX, key(&BUDGET_KEY));
            ffi::lua_sethook(state, Some(count_hook), ffi::LUA_MASKCOUNT, HOOK_EVERY as c_int);
        })
    }
}

/// A ready script state: the sandbox, its budget and the functions the host drives it with.
pub(crate) struct Sandbox {
    /// The state.
    pub lua: Lua,
    /// The budget of its calls.
    pub budget: Arc<Budget>,
    /// `run_updates(envs, first, last, dt)`: calls `update(dt)` of each instance in one Lua call.
    pub driver: Function,
    /// `new_env(entity, params)`: a fresh global table for one script instance.
    pub new_env: Function,
    /// `calls[1]`: the index of the instance the driver is running (0 outside the driver).
    pub calls: Table,
}

/// Creates a sandboxed state for the script `info`, with the scene API bound to `slot`.
pub(crate) fn new_sandbox(
    limits: &ScriptLimits,
    slot: Arc<FrameSlot>,
    info: ScriptInfo,
) -> mlua::Result<Sandbox> {
    let libs = StdLib::STRING | StdLib::TABLE | StdLib::MATH | StdLib::UTF8 | StdLib::COROUTINE;
    let lua = Lua::new_with(libs, LuaOptions::new())?;
    let budget = Arc::new(Budget::new(limits));
    lua.set_app_data(info);
    lua.set_app_data(budget.clone());
    lua.set_app_data(slot.clone());

    crate::api::install(&lua, &slot)?;

    let spent = {
        let budget = budget.clone();
        lua.create_function(move |_, ()| Ok(budget.spent()))?
    };
    let charge = {
        let budget = budget.clone();
        lua.create_function(move |_, units: f64| budget.spend(units.max(0.0) as u64))?
    };
    let describe = lua.create_function(|lua, value: Value| {
        Ok(match value {
            Value::Error(e) => {
                let chunk = lua.app_data_ref::<ScriptInfo>().map(|i| i.chunk.clone()).unwrap_or_default();
                Value::String(lua.create_string(crate::error::script_message(&e, &chunk))?)
            }
            other => other,
        })
    })?;
    let write_log = crate::api::log_function(&lua, &slot)?;
    let calls = lua.create_table()?;
    calls.raw_set(1, 0)?;
    let (driver, new_env): (Function, Function) = lua
        .load(PRELUDE)
        .set_name("=coal sandbox")
        .set_mode(mlua::ChunkMode::Text)
        .call((spent, charge, describe, write_log, calls.clone()))?;

    install_hook(&lua, &budget, &calls)?;
    lua.set_memory_limit(limits.memory_bytes)?;
    Ok(Sandbox { lua, budget, driver, new_env, calls })
}
