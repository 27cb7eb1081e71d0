//! `scene`: spawning, finding and despawning entities, and the environment.

use super::convert;
use super::entity::{live, set_field};
use super::handles::{entity_of, entity_value, handles};
use crate::context::{Frame, FrameSlot};
use crate::plain::PlainValue;
use crate::script::Script;
use coal_engine::scene::{CameraComponent, Light, Name, Parent, Render, Transform, TrsAnimation};
use hecs::Entity;
use mlua::{Lua, Table, Value};
use std::sync::Arc;

/// Entities whose name (as scripts see it this update) is `name`.
fn named(frame: &Frame<'_>, name: &str, first_only: bool) -> Vec<Entity> {
    let (staging, world) = (&frame.state.staging, frame.world);
    let mut found = Vec::new();
    let mut query = world.query::<&Name>();
    for (e, n) in query.iter() {
        let current = match staging.staged_one::<Name>(e) {
            Some(staged) => staged.map(|n| n.0.as_str()),
            None => Some(n.0.as_str()),
        };
        if current == Some(name) && staging.alive(world, e) {
            found.push(e);
            if first_only {
                return found;
            }
        }
    }
    // Names given this update to entities the world has no name for yet.
    for (e, staged) in staging.staged::<Name>() {
        let fresh = !world.satisfies::<&Name>(e).unwrap_or(false);
        if fresh && staged.is_some_and(|n| n.0 == name) && staging.alive(world, e) {
            found.push(e);
            if first_only {
                break;
            }
        }
    }
    found
}

/// `scene.spawn(def)`: `def` is nil, a name, or a table of component fields (as on entities,
/// plus `params` for `script`).
fn spawn(lua: &Lua, frame: &mut Frame<'_>, def: Value) -> mlua::Result<Entity> {
    let name = match &def {
        Value::String(name) => Some(name.to_str()?.to_owned()),
        Value::Table(t) => match t.raw_get::<Value>("name")? {
            Value::String(name) => Some(name.to_str()?.to_owned()),
            _ => None,
        },
        _ => None,
    };
    let state = &mut *frame.state;
    // A re-run scene script gets back the entity its previous run made for this spawn, reset to
    // what the definition now says.
    let reused = state.spawn_log.as_mut().and_then(|log| log.reuse(name.as_deref()));
    let e = match reused {
        Some(e) if state.staging.alive(frame.world, e) => {
            let staging = &mut state.staging;
            staging.set(e, Some(Transform::IDENTITY));
            staging.set::<Name>(e, None);
            staging.set::<Render>(e, None);
            staging.set::<Light>(e, None);
            staging.set::<CameraComponent>(e, None);
            staging.set::<TrsAnimation>(e, None);
            staging.set::<Parent>(e, None);
            staging.set::<Script>(e, None);
            e
        }
        _ => state.staging.spawn(frame.world, &state.commands),
    };
    if let Some(log) = state.spawn_log.as_mut() {
        log.spawned.push((e, name));
    }
    match def {
        Value::Nil => {}
        Value::String(name) => frame.state.staging.set(e, Some(Name(name.to_str()?.to_owned()))),
        Value::Table(table) => {
            let mut script = None;
            let mut params = PlainValue::Table(Vec::new());
            let mut fields = Vec::new();
            convert::fields(&table, "spawn", |field, v| {
                match field {
                    "script" => script = Some(convert::text(&v, "spawn.script")?),
                    "params" => params = PlainValue::from_lua(&v)?,
                    "name" | "transform" | "render" | "light" | "camera" | "animation" | "parent" => {
                        fields.push((field.to_owned(), v))
                    }
                    _ => {
                        return Err(convert::unknown(
                            "spawn",
                            field,
                            "name, transform, render, light, camera, animation, parent, script, params",
                        ))
                    }
                }
                Ok(())
            })?;
            for (field, v) in fields {
                set_field(lua, frame, e, &field, v)?;
            }
            if let Some(path) = script {
                let info = super::assets::script_info(lua)?;
                frame.state.staging.set(e, Some(Script::with_params(info.resolve(&path), params)));
            }
        }
        other => {
            return Err(mlua::Error::runtime(format!(
                "scene.spawn: expected nil, a name or a table, got {}",
                other.type_name()
            )))
        }
    }
    Ok(e)
}

fn environment_table(lua: &Lua, frame: &Frame<'_>) -> mlua::Result<Table> {
    let env = &*frame.environment;
    let t = lua.create_table_with_capacity(0, 3)?;
    t.raw_set("sky_ambient", convert::vec3_table(lua, env.sky_ambient)?)?;
    t.raw_set("ground_ambient", convert::vec3_table(lua, env.ground_ambient)?)?;
    t.raw_set("background", convert::vec3_table(lua, env.background)?)?;
    Ok(t)
}

fn patch_environment(frame: &mut Frame<'_>, table: &Table) -> mlua::Result<()> {
    let env = &mut *frame.environment;
    convert::fields(table, "environment", |field, v| {
        match field {
            "sky_ambient" => env.sky_ambient = convert::vec3(&v, "environment.sky_ambient")?,
            "ground_ambient" => env.ground_ambient = convert::vec3(&v, "environment.ground_ambient")?,
            "background" => env.background = convert::vec3(&v, "environment.background")?,
            _ => {
                return Err(convert::unknown("environment", field, "sky_ambient, ground_ambient, background"))
            }
        }
        Ok(())
    })
}

/// The `scene` table.
pub(crate) fn install(lua: &Lua, slot: &Arc<FrameSlot>) -> mlua::Result<Table> {
    let t = lua.create_table()?;
    let s = slot.clone();
    t.raw_set(
        "spawn",
        lua.create_function(move |lua, def: Value| {
            let e = s.with(|f| spawn(lua, f, def))?;
            Ok(entity_value(e))
        })?,
    )?;
    let s = slot.clone();
    t.raw_set(
        "despawn",
        lua.create_function(move |_, handle: Value| {
            let e = entity_of(&handle)
                .ok_or_else(|| mlua::Error::runtime("scene.despawn: expected an entity"))?;
            s.with(|f| {
                live(f, e)?;
                f.state.staging.despawn(e);
                Ok(())
            })
        })?,
    )?;
    let s = slot.clone();
    t.raw_set(
        "find",
        lua.create_function(move |_, name: String| {
            match s.with(|f| Ok(named(f, &name, true).first().copied()))? {
                Some(e) => Ok(entity_value(e)),
                None => Ok(Value::Nil),
            }
        })?,
    )?;
    let s = slot.clone();
    t.raw_set(
        "find_all",
        lua.create_function(move |lua, name: String| {
            let found = s.with(|f| Ok(named(f, &name, false)))?;
            handles(lua, found)
        })?,
    )?;
    let s = slot.clone();
    t.raw_set(
        "entities",
        lua.create_function(move |lua, ()| {
            let all = s.with(|f| {
                let staging = &f.state.staging;
                let mut all: Vec<Entity> = f.world.iter().map(|e| e.entity()).collect();
                all.extend(staging.spawned());
                all.retain(|&e| staging.alive(f.world, e));
                all.sort_unstable();
                all.dedup();
                Ok(all)
            })?;
            handles(lua, all)
        })?,
    )?;
    let s = slot.clone();
    t.raw_set("environment", lua.create_function(move |lua, ()| s.with(|f| environment_table(lua, f)))?)?;
    let s = slot.clone();
    t.raw_set(
        "set_environment",
        lua.create_function(move |_, table: Table| s.with(|f| patch_environment(f, &table)))?,
    )?;
    Ok(t)
}
