//! The scene API scripts see: `scene`, `assets`, `time`, `input`, `quat` and `log` (the last,
//! with `print`, is made in `sandbox.lua` from [`log_function`]), and entity handles.

pub(crate) mod assets;
mod convert;
pub(crate) mod entity;
pub(crate) mod handles;
mod scene;

use crate::context::{FrameSlot, ScriptInfo};
use crate::input::holds;
use crate::script_log::{LogLevel, LogLine};
use glam::{EulerRot, Quat, Vec3};
use mlua::{Function, Lua, Table};
use std::sync::Arc;

/// Log lines kept for the host's owner between two `take_log` calls; later ones only go to
/// the tracing log, so a script printing every frame cannot grow memory without bound.
const MAX_LOG_LINES: usize = 1000;

/// Puts the API tables into `lua`'s globals.
pub(crate) fn install(lua: &Lua, slot: &Arc<FrameSlot>) -> mlua::Result<()> {
    entity::install(lua, slot)?;
    let globals = lua.globals();
    globals.raw_set("scene", scene::install(lua, slot)?)?;
    globals.raw_set("assets", assets::install(lua, slot)?)?;
    globals.raw_set("time", time(lua, slot)?)?;
    globals.raw_set("input", input(lua, slot)?)?;
    globals.raw_set("quat", quat(lua)?)?;
    Ok(())
}

fn time(lua: &Lua, slot: &Arc<FrameSlot>) -> mlua::Result<Table> {
    let t = lua.create_table()?;
    let s = slot.clone();
    t.raw_set("delta", lua.create_function(move |_, ()| s.with(|f| Ok(f.state.clock.dt)))?)?;
    let s = slot.clone();
    t.raw_set("elapsed", lua.create_function(move |_, ()| s.with(|f| Ok(f.state.clock.elapsed)))?)?;
    let s = slot.clone();
    t.raw_set("frame", lua.create_function(move |_, ()| s.with(|f| Ok(f.state.clock.frame)))?)?;
    Ok(t)
}

fn input(lua: &Lua, slot: &Arc<FrameSlot>) -> mlua::Result<Table> {
    let t = lua.create_table()?;
    type Pick = fn(&crate::input::Input) -> &[String];
    let lists: [(&str, Pick); 5] = [
        ("key_down", |i| &i.keys_down),
        ("key_pressed", |i| &i.keys_pressed),
        ("key_released", |i| &i.keys_released),
        ("mouse_down", |i| &i.buttons_down),
        ("mouse_pressed", |i| &i.buttons_pressed),
    ];
    for (name, pick) in lists {
        let s = slot.clone();
        t.raw_set(
            name,
            lua.create_function(move |_, key: mlua::String| {
                let key = key.to_str()?;
                s.with(|f| Ok(holds(pick(&f.state.input), &key)))
            })?,
        )?;
    }
    let s = slot.clone();
    t.raw_set(
        "mouse_position",
        lua.create_function(move |_, ()| {
            s.with(|f| {
                let [x, y] = f.state.input.mouse_position;
                Ok((x, y))
            })
        })?,
    )?;
    let s = slot.clone();
    t.raw_set(
        "mouse_delta",
        lua.create_function(move |_, ()| {
            s.with(|f| {
                let [x, y] = f.state.input.mouse_delta;
                Ok((x, y))
            })
        })?,
    )?;
    let s = slot.clone();
    t.raw_set("scroll", lua.create_function(move |_, ()| s.with(|f| Ok(f.state.input.scroll)))?)?;
    Ok(t)
}

/// Quaternion helpers; each returns `x, y, z, w` as four numbers, which fit straight into
/// `entity:set_rotation(...)` or a `{...}` table.
fn quat(lua: &Lua) -> mlua::Result<Table> {
    let t = lua.create_table()?;
    let out = |q: Quat| {
        let [x, y, z, w] = q.normalize().to_array();
        (x, y, z, w)
    };
    // Degrees: yaw about Y, then pitch about X, then roll about Z.
    t.raw_set(
        "from_euler",
        lua.create_function(move |_, (x, y, z): (f32, f32, f32)| {
            Ok(out(Quat::from_euler(EulerRot::YXZ, y.to_radians(), x.to_radians(), z.to_radians())))
        })?,
    )?;
    t.raw_set(
        "from_axis_angle",
        lua.create_function(move |_, (x, y, z, degrees): (f32, f32, f32, f32)| {
            let axis = Vec3::new(x, y, z)
                .try_normalize()
                .ok_or_else(|| mlua::Error::runtime("quat.from_axis_angle: the axis is zero"))?;
            Ok(out(Quat::from_axis_angle(axis, degrees.to_radians())))
        })?,
    )?;
    // The rotation that turns -Z (where lights shine and cameras look) to `(x, y, z)`.
    t.raw_set(
        "look_along",
        lua.create_function(move |_, (x, y, z): (f32, f32, f32)| {
            let d = Vec3::new(x, y, z)
                .try_normalize()
                .ok_or_else(|| mlua::Error::runtime("quat.look_along: the direction is zero"))?;
            Ok(out(Quat::from_rotation_arc(Vec3::NEG_Z, d)))
        })?,
    )?;
    Ok(t)
}

/// `write_log(level, text)` for `sandbox.lua`: to tracing, and to the host's log buffer.
pub(crate) fn log_function(lua: &Lua, slot: &Arc<FrameSlot>) -> mlua::Result<Function> {
    let slot = slot.clone();
    lua.create_function(move |lua, (level, text): (String, String)| {
        let info = lua.app_data_ref::<ScriptInfo>().map(|i| (i.path.clone(), i.chunk.clone()));
        let (path, chunk) = info.unwrap_or_default();
        let level = match level.as_str() {
            "debug" => LogLevel::Debug,
            "warn" => LogLevel::Warn,
            "error" => LogLevel::Error,
            _ => LogLevel::Info,
        };
        match level {
            LogLevel::Debug => tracing::debug!(target: "coal_lua", script = %chunk, "{text}"),
            LogLevel::Info => tracing::info!(target: "coal_lua", script = %chunk, "{text}"),
            LogLevel::Warn => tracing::warn!(target: "coal_lua", script = %chunk, "{text}"),
            LogLevel::Error => tracing::error!(target: "coal_lua", script = %chunk, "{text}"),
        }
        if slot.is_open() {
            slot.with(|f| {
                if f.state.log.len() < MAX_LOG_LINES {
                    f.state.log.push(LogLine { script: path, level, message: text });
                }
                Ok(())
            })?;
        }
        Ok(())
    })
}
