//! The sandboxed Lua state every script file runs in, and the instruction budget that stops a
//! runaway call.
//!
//! Only `string`, `table`, `math`, `utf8` and `coroutine` are opened; `io`, `os`, `package`
//! and `debug` never exist in the state, so nothing can reach them. `sandbox.lua` then removes
//! or replaces the base functions that could load code from disk or binary chunks, run unbounded
//! work in C, or catch the budget's error and go on.

use crate::budget::{Budget, HOOK_EVERY};
use crate::context::{FrameSlot, ScriptInfo};
use crate::limits::ScriptLimits;
use mlua::{ffi, Function, Lua, LuaOptions, StdLib, Table, Value};
use std::ffi::{c_int, c_void};
use std::sync::Arc;

/// The Lua half of the sandbox (see the module docs).
const PRELUDE: &str = include_str!("sandbox.lua");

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
