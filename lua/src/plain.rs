//! Plain data copied between script states: a script's parameters travel from the script that
//! attached it (one Lua state) to the script itself (another).

use crate::api::handles::{entity_of, entity_value, LuaMaterial, LuaModel};
use mlua::{Lua, Value};

/// Nested tables deeper than this are refused (they are almost surely a cycle).
const MAX_DEPTH: usize = 16;
/// Values in one copy, at most: parameters are a handful of numbers, not a data set.
const MAX_VALUES: usize = 4096;

/// A Lua value with no state of its own: nil, booleans, numbers, strings, scene handles and
/// tables of those.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum PlainValue {
    Nil,
    Boolean(bool),
    Integer(i64),
    Number(f64),
    String(Vec<u8>),
    Entity(hecs::Entity),
    Model(coal_engine::frame::ModelId),
    Material(coal_engine::frame::MaterialId),
    Table(Vec<(PlainValue, PlainValue)>),
}

impl PlainValue {
    /// Copies `value` out of a state; functions, coroutines and other userdata are refused.
    pub fn from_lua(value: &Value) -> mlua::Result<PlainValue> {
        let mut budget = MAX_VALUES;
        copy_out(value, 0, &mut budget)
    }

    /// Recreates the value in `lua`.
    pub fn to_lua(&self, lua: &Lua) -> mlua::Result<Value> {
        Ok(match self {
            PlainValue::Nil => Value::Nil,
            PlainValue::Boolean(b) => Value::Boolean(*b),
            PlainValue::Integer(i) => Value::Integer(*i),
            PlainValue::Number(n) => Value::Number(*n),
            PlainValue::String(s) => Value::String(lua.create_string(s)?),
            PlainValue::Entity(e) => entity_value(*e),
            PlainValue::Model(m) => Value::UserData(lua.create_userdata(LuaModel(*m))?),
            PlainValue::Material(m) => Value::UserData(lua.create_userdata(LuaMaterial(*m))?),
            PlainValue::Table(entries) => {
                let table = lua.create_table_with_capacity(0, entries.len())?;
                for (k, v) in entries {
                    table.raw_set(k.to_lua(lua)?, v.to_lua(lua)?)?;
                }
                Value::Table(table)
            }
        })
    }
}

fn copy_out(value: &Value, depth: usize, budget: &mut usize) -> mlua::Result<PlainValue> {
    *budget = budget.checked_sub(1).ok_or_else(|| {
        mlua::Error::runtime(format!("script parameters hold more than {MAX_VALUES} values"))
    })?;
    Ok(match value {
        Value::Nil => PlainValue::Nil,
        Value::Boolean(b) => PlainValue::Boolean(*b),
        Value::Integer(i) => PlainValue::Integer(*i),
        Value::Number(n) => PlainValue::Number(*n),
        Value::String(s) => PlainValue::String(s.as_bytes().to_vec()),
        v if entity_of(v).is_some() => PlainValue::Entity(entity_of(v).unwrap_or(hecs::Entity::DANGLING)),
        Value::UserData(ud) => {
            if let Ok(m) = ud.borrow::<LuaModel>() {
                PlainValue::Model(m.0)
            } else if let Ok(m) = ud.borrow::<LuaMaterial>() {
                PlainValue::Material(m.0)
            } else {
                return Err(mlua::Error::runtime("script parameters cannot hold this userdata"));
            }
        }
        Value::Table(t) => {
            if depth >= MAX_DEPTH {
                return Err(mlua::Error::runtime(format!(
                    "script parameters nest deeper than {MAX_DEPTH} tables (a cycle?)"
                )));
            }
            let mut entries = Vec::new();
            // Raw iteration: a parameter table's metamethods would run script code here.
            for pair in t.pairs::<Value, Value>() {
                let (k, v) = pair?;
                entries.push((copy_out(&k, depth + 1, budget)?, copy_out(&v, depth + 1, budget)?));
            }
            PlainValue::Table(entries)
        }
        other => {
            return Err(mlua::Error::runtime(format!(
                "script parameters can only hold plain data, not a {}",
                other.type_name()
            )))
        }
    })
}
