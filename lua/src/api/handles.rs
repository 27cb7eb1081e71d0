//! The values scripts hold for scene objects: entity handles, and model and material handles.
//! Only what a handle is lives here (the methods scripts call on a model are in `assets`), so
//! every other API module, and the copying of script parameters, can name them without
//! importing each other.

use coal_engine::frame::{MaterialId, ModelId};
use hecs::Entity;
use mlua::{LightUserData, Lua, Table, Value};
use std::ffi::c_void;

/// Turns an entity into the value scripts hold: a light userdata whose pointer bits are the
/// entity's bits. Handles are plain values, so the same entity is always the same handle
/// (`==` and table keys work without a cache), and making one allocates nothing.
pub(crate) fn entity_value(entity: Entity) -> Value {
    Value::LightUserData(LightUserData(entity.to_bits().get() as usize as *mut c_void))
}

/// The entity a handle names. Light userdata never reach scripts any other way, so every one
/// is a handle.
pub(crate) fn entity_of(value: &Value) -> Option<Entity> {
    match value {
        Value::LightUserData(p) => Entity::from_bits(p.0 as usize as u64),
        _ => None,
    }
}

/// A list of handles.
pub(crate) fn handles(lua: &Lua, entities: Vec<Entity>) -> mlua::Result<Table> {
    let list = lua.create_table_with_capacity(entities.len(), 0)?;
    for (i, e) in entities.into_iter().enumerate() {
        list.raw_set(i + 1, entity_value(e))?;
    }
    Ok(list)
}

/// A model handle (an index into the scene's models).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LuaModel(pub ModelId);

/// A material handle (an index into the scene's materials).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LuaMaterial(pub MaterialId);
