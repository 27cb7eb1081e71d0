//! Entity handles: userdata that name one entity and raise a Lua error, never crash, once it is
//! gone. Component fields read through the stage and write into it (see `staging`).

use super::convert;
use super::handles::{entity_of, entity_value, handles};
use crate::context::{Frame, FrameSlot};
use crate::plain::PlainValue;
use crate::script::Script;
use coal_engine::scene::{
    CameraComponent, Light, Name, Parent, Render, Transform, TrsAnimation, WorldTransform,
};
use glam::{Mat3, Quat, Vec3};
use hecs::Entity;
use mlua::{Function, LightUserData, Lua, Table, Value};
use std::sync::Arc;

/// Entities whose parent (as scripts see it this update) is `parent`.
pub(crate) fn children(frame: &Frame<'_>, parent: Entity) -> Vec<Entity> {
    let (staging, world) = (&frame.state.staging, frame.world);
    let mut kids: Vec<Entity> = world
        .query::<&Parent>()
        .iter()
        .map(|(e, _)| e)
        .chain(staging.staged::<Parent>().map(|(e, _)| e))
        .filter(|&e| staging.alive(world, e) && staging.get::<Parent>(world, e) == Some(Parent(parent)))
        .collect();
    kids.sort_unstable();
    kids.dedup();
    kids
}

fn this(handle: LightUserData) -> mlua::Result<Entity> {
    Entity::from_bits(handle.0 as usize as u64)
        .ok_or_else(|| mlua::Error::runtime("expected an entity (call methods with ':')"))
}

fn gone(entity: Entity) -> mlua::Error {
    mlua::Error::runtime(format!("entity {entity:?} does not exist (it was despawned)"))
}

/// Fails unless scripts may still use `entity`.
pub(crate) fn live(frame: &Frame<'_>, entity: Entity) -> mlua::Result<()> {
    if frame.state.staging.alive(frame.world, entity) {
        Ok(())
    } else {
        Err(gone(entity))
    }
}

fn transform_of(frame: &Frame<'_>, entity: Entity) -> mlua::Result<Transform> {
    live(frame, entity)?;
    Ok(frame.state.staging.get::<Transform>(frame.world, entity).unwrap_or(Transform::IDENTITY))
}

fn finite(what: &str, v: &[f32]) -> mlua::Result<()> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err(mlua::Error::runtime(format!("{what}: {x} is not a finite number"))),
        None => Ok(()),
    }
}

/// Edits the entity's transform in place (read from the stage, written back to it).
fn edit_transform(
    frame: &mut Frame<'_>,
    entity: Entity,
    edit: impl FnOnce(&mut Transform),
) -> mlua::Result<()> {
    live(frame, entity)?;
    frame.state.staging.edit(frame.world, entity, Transform::IDENTITY, edit);
    Ok(())
}

/// A rotation whose -Z axis points along `forward`, with +Y as close to `up` as it can be.
fn look_rotation(forward: Vec3, up: Vec3) -> Option<Quat> {
    let back = (-forward).try_normalize()?;
    let right = up.cross(back).try_normalize().or_else(|| back.any_orthonormal_vector().try_normalize())?;
    let up = back.cross(right);
    Some(Quat::from_mat3(&Mat3::from_cols(right, up, back)).normalize())
}

/// `entity.<field>` for the component fields.
pub(crate) fn get_field(lua: &Lua, frame: &Frame<'_>, e: Entity, field: &str) -> mlua::Result<Value> {
    live(frame, e)?;
    let staging = &frame.state.staging;
    let world = frame.world;
    Ok(match field {
        "name" => match staging.get::<Name>(world, e) {
            Some(n) => Value::String(lua.create_string(&n.0)?),
            None => Value::Nil,
        },
        "transform" => {
            let t = staging.get::<Transform>(world, e).unwrap_or(Transform::IDENTITY);
            Value::Table(convert::transform_table(lua, &t)?)
        }
        "render" => {
            opt(staging.get::<Render>(world, e).map(|r| convert::render_table(lua, &r)).transpose()?)
        }
        "light" => opt(staging.get::<Light>(world, e).map(|l| convert::light_table(lua, &l)).transpose()?),
        "camera" => opt(staging
            .get::<CameraComponent>(world, e)
            .map(|c| convert::camera_table(lua, &c))
            .transpose()?),
        "animation" => opt(staging
            .get::<TrsAnimation>(world, e)
            .map(|a| convert::animation_table(lua, &a))
            .transpose()?),
        "parent" => match staging.get::<Parent>(world, e) {
            Some(Parent(p)) if staging.alive(world, p) => entity_value(p),
            _ => Value::Nil,
        },
        "script" => match staging.get::<Script>(world, e) {
            Some(s) => Value::String(lua.create_string(s.path().to_string_lossy().as_bytes())?),
            None => Value::Nil,
        },
        _ => return Err(mlua::Error::runtime(format!("entities have no field '{field}'"))),
    })
}

fn opt(table: Option<Table>) -> Value {
    table.map_or(Value::Nil, Value::Table)
}

fn table_or_nil<'v>(value: &'v Value, what: &str) -> mlua::Result<Option<&'v Table>> {
    match value {
        Value::Nil => Ok(None),
        Value::Table(t) => Ok(Some(t)),
        other => {
            Err(mlua::Error::runtime(format!("{what}: expected a table or nil, got {}", other.type_name())))
        }
    }
}

/// `entity.<field> = value`: patches a component from a table, or removes it with `nil`.
pub(crate) fn set_field(
    lua: &Lua,
    frame: &mut Frame<'_>,
    e: Entity,
    field: &str,
    value: Value,
) -> mlua::Result<()> {
    live(frame, e)?;
    let world = frame.world;
    let staging = &mut frame.state.staging;
    match field {
        "name" => match value {
            Value::Nil => staging.set::<Name>(e, None),
            v => staging.set(e, Some(Name(convert::text(&v, "name")?))),
        },
        "transform" => {
            let table = table_or_nil(&value, "transform")?.ok_or_else(|| {
                mlua::Error::runtime("transform: entities keep their transform; set a table")
            })?;
            let mut t = staging.get::<Transform>(world, e).unwrap_or(Transform::IDENTITY);
            convert::patch_transform(&mut t, table)?;
            staging.set(e, Some(t));
        }
        "render" => {
            let r = table_or_nil(&value, "render")?
                .map(|t| convert::render_from(staging.get::<Render>(world, e), t))
                .transpose()?;
            if let Some(r) = &r {
                if frame.assets.models.get(r.model.0 as usize).is_none() {
                    return Err(mlua::Error::runtime("render.model: that model is not in this scene"));
                }
            }
            frame.state.staging.set(e, r);
        }
        "light" => {
            let l = table_or_nil(&value, "light")?
                .map(|t| {
                    let mut l = staging.get::<Light>(world, e).unwrap_or_default();
                    convert::patch_light(&mut l, t).map(|()| l)
                })
                .transpose()?;
            staging.set(e, l);
        }
        "camera" => {
            let c = table_or_nil(&value, "camera")?
                .map(|t| {
                    let mut c = staging.get::<CameraComponent>(world, e).unwrap_or_default();
                    convert::patch_camera(&mut c, t).map(|()| c)
                })
                .transpose()?;
            staging.set(e, c);
        }
        "animation" => {
            let a = table_or_nil(&value, "animation")?
                .map(|t| {
                    let mut a = staging.get::<TrsAnimation>(world, e).unwrap_or_default();
                    convert::patch_animation(&mut a, t).map(|()| a)
                })
                .transpose()?;
            staging.set(e, a);
        }
        "parent" => match value {
            Value::Nil => staging.set::<Parent>(e, None),
            v if entity_of(&v).is_some() => set_parent(frame, e, entity_of(&v).unwrap_or(e))?,
            other => {
                return Err(mlua::Error::runtime(format!(
                    "parent: expected an entity or nil, got {}",
                    other.type_name()
                )))
            }
        },
        "script" => match value {
            Value::Nil => staging.set::<Script>(e, None),
            v => {
                let path = convert::text(&v, "script")?;
                let info = super::assets::script_info(lua)?;
                staging.set(e, Some(Script::new(info.resolve(&path))));
            }
        },
        _ => return Err(mlua::Error::runtime(format!("entities have no field '{field}'"))),
    }
    Ok(())
}

/// Makes `parent` the parent of `child`, keeping the child's local transform; refuses a cycle.
fn set_parent(frame: &mut Frame<'_>, child: Entity, parent: Entity) -> mlua::Result<()> {
    live(frame, parent)?;
    let staging = &frame.state.staging;
    let mut at = Some(parent);
    // Bounded, so a loop already in the world (made by inserting Parent directly) ends too.
    let mut steps = 0usize;
    while let Some(e) = at {
        if e == child {
            return Err(mlua::Error::runtime(format!(
                "parent: making {parent:?} the parent of {child:?} would make a cycle"
            )));
        }
        steps += 1;
        if steps > frame.world.len() as usize + 1024 {
            break;
        }
        at = staging.get::<Parent>(frame.world, e).map(|p| p.0);
    }
    frame.state.staging.set(child, Some(Parent(parent)));
    Ok(())
}

/// `entity:attach_script(path, params)`.
fn attach_script(lua: &Lua, frame: &mut Frame<'_>, e: Entity, path: &str, params: Value) -> mlua::Result<()> {
    live(frame, e)?;
    let params = match &params {
        Value::Nil => PlainValue::Table(Vec::new()),
        Value::Table(_) => PlainValue::from_lua(&params)?,
        other => {
            return Err(mlua::Error::runtime(format!(
                "attach_script: params must be a table, not {}",
                other.type_name()
            )))
        }
    };
    let info = super::assets::script_info(lua)?;
    frame.state.staging.set(e, Some(Script::with_params(info.resolve(path), params)));
    Ok(())
}

/// The Lua half of the handle metatable: methods first (the hot path is one table lookup),
/// then component fields.
const HANDLE_META: &str = r#"
local methods, fields, get_field, set_field, tostring = ...
local function index(e, k)
  local m = methods[k]
  if m ~= nil then return m end
  if fields[k] then return get_field(e, k) end
  error("entities have no field or method '" .. tostring(k) .. "'", 2)
end
local function newindex(e, k, v)
  if fields[k] and k ~= "id" then return set_field(e, k, v) end
  error("entities have no settable field '" .. tostring(k) .. "'", 2)
end
return index, newindex
"#;

/// Component fields of entity handles (`id` is read-only).
const FIELDS: [&str; 9] =
    ["id", "name", "transform", "render", "light", "camera", "animation", "parent", "script"];

/// Adds one method to `methods`: a function of the handle and `A`.
fn method<A, R>(
    lua: &Lua,
    methods: &Table,
    name: &str,
    f: impl Fn(&Lua, Entity, A) -> mlua::Result<R> + Send + 'static,
) -> mlua::Result<()>
where
    A: mlua::FromLuaMulti,
    R: mlua::IntoLuaMulti,
{
    let function =
        lua.create_function(move |lua, (handle, args): (LightUserData, A)| f(lua, this(handle)?, args))?;
    methods.raw_set(name, function)
}

/// Makes light userdata behave as entity handles in `lua`, with the API bound to `slot`.
pub(crate) fn install(lua: &Lua, slot: &Arc<FrameSlot>) -> mlua::Result<()> {
    let methods = lua.create_table()?;
    let fields = lua.create_table()?;
    for name in FIELDS {
        fields.raw_set(name, true)?;
    }
    let s = slot.clone();
    let get = lua.create_function(move |lua, (handle, field): (LightUserData, mlua::String)| {
        let e = this(handle)?;
        let field = field.to_str()?;
        if &*field == "id" {
            return Ok(Value::Integer(e.to_bits().get() as i64));
        }
        s.with(|f| get_field(lua, f, e, &field))
    })?;
    let s = slot.clone();
    let set =
        lua.create_function(move |lua, (handle, field, value): (LightUserData, mlua::String, Value)| {
            let e = this(handle)?;
            let field = field.to_str()?;
            s.with(|f| set_field(lua, f, e, &field, value))
        })?;
    let s = slot.clone();
    let to_string = lua.create_function(move |_, handle: LightUserData| {
        let e = this(handle)?;
        let name = s.with(|f| Ok(f.state.staging.get::<Name>(f.world, e).map(|n| n.0))).ok().flatten();
        Ok(match name {
            Some(n) => format!("Entity({e:?} '{n}')"),
            None => format!("Entity({e:?})"),
        })
    })?;
    add_methods(lua, &methods, slot)?;
    let (index, newindex): (Function, Function) = lua.load(HANDLE_META).set_name("=coal entity").call((
        methods,
        fields,
        get,
        set,
        lua.globals().raw_get::<Function>("tostring")?,
    ))?;
    let meta = lua.create_table()?;
    meta.raw_set("__index", index)?;
    meta.raw_set("__newindex", newindex)?;
    meta.raw_set("__tostring", to_string)?;
    meta.raw_set("__name", "Entity")?;
    // getmetatable(entity) gives scripts nothing to tamper with.
    meta.raw_set("__metatable", false)?;
    lua.set_type_metatable::<LightUserData>(Some(meta));
    Ok(())
}

fn add_methods(lua: &Lua, methods: &Table, slot: &Arc<FrameSlot>) -> mlua::Result<()> {
    // The transform's parts as plain numbers: no table is made, so these are the ones to use
    // every frame.
    let s = slot.clone();
    method(lua, methods, "position", move |_, e, ()| {
        let t = s.with(|f| transform_of(f, e))?;
        Ok((t.translation.x, t.translation.y, t.translation.z))
    })?;
    let s = slot.clone();
    method(lua, methods, "set_position", move |_, e, (x, y, z): (f32, f32, f32)| {
        finite("set_position", &[x, y, z])?;
        s.with(|f| edit_transform(f, e, |t| t.translation = Vec3::new(x, y, z)))
    })?;
    let s = slot.clone();
    method(lua, methods, "translate", move |_, e, (x, y, z): (f32, f32, f32)| {
        finite("translate", &[x, y, z])?;
        s.with(|f| edit_transform(f, e, |t| t.translation += Vec3::new(x, y, z)))
    })?;
    let s = slot.clone();
    method(lua, methods, "rotation", move |_, e, ()| {
        let [x, y, z, w] = s.with(|f| transform_of(f, e))?.rotation.to_array();
        Ok((x, y, z, w))
    })?;
    let s = slot.clone();
    method(lua, methods, "set_rotation", move |_, e, (x, y, z, w): (f32, f32, f32, f32)| {
        finite("set_rotation", &[x, y, z, w])?;
        let q = Quat::from_xyzw(x, y, z, w);
        if q.length_squared() < 1e-12 {
            return Err(mlua::Error::runtime("set_rotation: a zero quaternion is not a rotation"));
        }
        s.with(|f| edit_transform(f, e, |t| t.rotation = q.normalize()))
    })?;
    // Turns by `radians` about an axis of the parent's space (the world's for a root).
    let s = slot.clone();
    method(lua, methods, "rotate", move |_, e, (x, y, z, radians): (f32, f32, f32, f32)| {
        finite("rotate", &[x, y, z, radians])?;
        let axis = Vec3::new(x, y, z)
            .try_normalize()
            .ok_or_else(|| mlua::Error::runtime("rotate: the axis is zero"))?;
        let turn = Quat::from_axis_angle(axis, radians);
        s.with(|f| edit_transform(f, e, |t| t.rotation = (turn * t.rotation).normalize()))
    })?;
    let s = slot.clone();
    method(lua, methods, "scale", move |_, e, ()| {
        let v = s.with(|f| transform_of(f, e))?.scale;
        Ok((v.x, v.y, v.z))
    })?;
    let s = slot.clone();
    method(lua, methods, "set_scale", move |_, e, (x, y, z): (f32, f32, f32)| {
        finite("set_scale", &[x, y, z])?;
        s.with(|f| edit_transform(f, e, |t| t.scale = Vec3::new(x, y, z)))
    })?;
    // Aims the entity's -Z axis (where lights shine and cameras look) at a point of the
    // parent's space; `up` defaults to +Y.
    let s = slot.clone();
    type LookAt = (f32, f32, f32, Option<f32>, Option<f32>, Option<f32>);
    method(lua, methods, "look_at", move |_, e, (x, y, z, ux, uy, uz): LookAt| {
        let up = Vec3::new(ux.unwrap_or(0.0), uy.unwrap_or(1.0), uz.unwrap_or(0.0));
        finite("look_at", &[x, y, z, up.x, up.y, up.z])?;
        s.with(|f| {
            let t = transform_of(f, e)?;
            let q = look_rotation(Vec3::new(x, y, z) - t.translation, up)
                .ok_or_else(|| mlua::Error::runtime("look_at: the target is the entity's own position"))?;
            edit_transform(f, e, |t| t.rotation = q)
        })
    })?;
    // Where the last transform propagation placed the entity (last frame's, for an entity moved
    // this frame).
    let s = slot.clone();
    method(lua, methods, "world_position", move |_, e, ()| {
        s.with(|f| {
            live(f, e)?;
            let m = f.world.get::<&WorldTransform>(e).map(|w| w.0).unwrap_or_default();
            Ok((m.w_axis.x, m.w_axis.y, m.w_axis.z))
        })
    })?;
    let s = slot.clone();
    method(lua, methods, "children", move |lua, e, ()| {
        let kids = s.with(|f| {
            live(f, e)?;
            Ok(children(f, e))
        })?;
        handles(lua, kids)
    })?;
    let s = slot.clone();
    method(lua, methods, "has", move |_, e, component: String| {
        s.with(|f| {
            live(f, e)?;
            let (st, w) = (&f.state.staging, f.world);
            Ok(match component.as_str() {
                "name" => st.has::<Name>(w, e),
                "transform" => st.has::<Transform>(w, e),
                "render" => st.has::<Render>(w, e),
                "light" => st.has::<Light>(w, e),
                "camera" => st.has::<CameraComponent>(w, e),
                "animation" => st.has::<TrsAnimation>(w, e),
                "parent" => st.has::<Parent>(w, e),
                "script" => st.has::<Script>(w, e),
                other => return Err(mlua::Error::runtime(format!("has: no component called '{other}'"))),
            })
        })
    })?;
    let s = slot.clone();
    method(lua, methods, "attach_script", move |lua, e, (path, params): (String, Value)| {
        s.with(|f| attach_script(lua, f, e, &path, params))
    })?;
    let s = slot.clone();
    method(lua, methods, "detach_script", move |_, e, ()| {
        s.with(|f| {
            live(f, e)?;
            f.state.staging.set::<Script>(e, None);
            Ok(())
        })
    })?;
    let s = slot.clone();
    method(lua, methods, "despawn", move |_, e, ()| {
        s.with(|f| {
            live(f, e)?;
            f.state.staging.despawn(e);
            Ok(())
        })
    })?;
    // The one method that never fails on a despawned entity.
    let s = slot.clone();
    method(lua, methods, "alive", move |_, e, ()| s.with(|f| Ok(f.state.staging.alive(f.world, e))))?;
    Ok(())
}
