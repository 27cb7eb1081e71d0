//! Components as Lua tables and back. Field names follow the scene file format (cones and
//! field of view in degrees), so a scene file entry and a script table read the same.
//!
//! Writing a table patches: fields it names replace the component's, the others keep their
//! value (or the default, for an entity that lacks the component). An unknown field is an
//! error, so a typo does not pass silently.

use super::handles::{LuaMaterial, LuaModel};
use coal_engine::scene::{
    CameraComponent, Light, LightKind, Render, ShadowFilter, ShadowSettings, Transform, TrsAnimation,
};
use glam::{Quat, Vec3};
use mlua::{Lua, Result, Table, Value};

fn bad(what: &str, expected: &str, got: &Value) -> mlua::Error {
    mlua::Error::runtime(format!("{what}: expected {expected}, got {}", got.type_name()))
}

/// A finite number.
pub(crate) fn number(value: &Value, what: &str) -> Result<f32> {
    let n = match value {
        Value::Integer(i) => *i as f32,
        Value::Number(n) => *n as f32,
        other => return Err(bad(what, "a number", other)),
    };
    if !n.is_finite() {
        return Err(mlua::Error::runtime(format!("{what}: {n} is not a finite number")));
    }
    Ok(n)
}

/// A boolean.
pub(crate) fn flag(value: &Value, what: &str) -> Result<bool> {
    match value {
        Value::Boolean(b) => Ok(*b),
        other => Err(bad(what, "a boolean", other)),
    }
}

/// A string (names, paths, enum values).
pub(crate) fn text(value: &Value, what: &str) -> Result<String> {
    match value {
        Value::String(s) => Ok(s.to_str()?.to_owned()),
        other => Err(bad(what, "a string", other)),
    }
}

/// `N` finite numbers from `{a, b, ...}` (or `{x = .., y = .., z = .., w = ..}`).
fn numbers<const N: usize>(value: &Value, what: &str) -> Result<[f32; N]> {
    let Value::Table(t) = value else {
        return Err(bad(what, &format!("a table of {N} numbers"), value));
    };
    let mut out = [0.0; N];
    for (i, slot) in out.iter_mut().enumerate() {
        let mut v: Value = t.raw_get(i + 1)?;
        if v.is_nil() {
            v = t.raw_get(["x", "y", "z", "w"][i])?;
        }
        *slot = number(&v, &format!("{what}[{}]", i + 1))?;
    }
    Ok(out)
}

/// A vector from a 3-number table.
pub(crate) fn vec3(value: &Value, what: &str) -> Result<Vec3> {
    numbers::<3>(value, what).map(Vec3::from)
}

/// A unit quaternion from `{x, y, z, w}`, normalised; a zero one is refused.
pub(crate) fn quat(value: &Value, what: &str) -> Result<Quat> {
    let q = Quat::from_array(numbers::<4>(value, what)?);
    if q.length_squared() < 1e-12 {
        return Err(mlua::Error::runtime(format!("{what}: a zero quaternion is not a rotation")));
    }
    Ok(q.normalize())
}

/// A colour from `{r, g, b}` or `{r, g, b, a}` (alpha 1 when absent).
pub(crate) fn color4(value: &Value, what: &str) -> Result<[f32; 4]> {
    if let Value::Table(t) = value {
        if t.raw_len() == 3 {
            let [r, g, b] = numbers::<3>(value, what)?;
            return Ok([r, g, b, 1.0]);
        }
    }
    numbers::<4>(value, what)
}

/// `{x, y, z}`.
pub(crate) fn vec3_table(lua: &Lua, v: Vec3) -> Result<Table> {
    let t = lua.create_table_with_capacity(3, 0)?;
    for (i, c) in v.to_array().into_iter().enumerate() {
        t.raw_set(i + 1, c)?;
    }
    Ok(t)
}

fn array_table<const N: usize>(lua: &Lua, v: [f32; N]) -> Result<Table> {
    let t = lua.create_table_with_capacity(N, 0)?;
    for (i, c) in v.into_iter().enumerate() {
        t.raw_set(i + 1, c)?;
    }
    Ok(t)
}

/// Calls `f` with each `(field, value)` of a patch table; keys must be strings.
pub(crate) fn fields(table: &Table, what: &str, mut f: impl FnMut(&str, Value) -> Result<()>) -> Result<()> {
    for pair in table.pairs::<Value, Value>() {
        let (key, value) = pair?;
        let Value::String(key) = key else {
            return Err(bad(&format!("{what} field name"), "a string", &key));
        };
        f(&key.to_str()?, value)?;
    }
    Ok(())
}

/// The error for a field a table type does not have.
pub(crate) fn unknown(what: &str, field: &str, known: &str) -> mlua::Error {
    mlua::Error::runtime(format!("{what} has no field '{field}' (it has {known})"))
}

/// `{translation, rotation, scale}`.
pub(crate) fn transform_table(lua: &Lua, t: &Transform) -> Result<Table> {
    let table = lua.create_table_with_capacity(0, 3)?;
    table.raw_set("translation", vec3_table(lua, t.translation)?)?;
    table.raw_set("rotation", array_table(lua, t.rotation.to_array())?)?;
    table.raw_set("scale", vec3_table(lua, t.scale)?)?;
    Ok(table)
}

/// Patches `t` from a transform table.
pub(crate) fn patch_transform(t: &mut Transform, table: &Table) -> Result<()> {
    fields(table, "transform", |field, v| {
        match field {
            "translation" => t.translation = vec3(&v, "transform.translation")?,
            "rotation" => t.rotation = quat(&v, "transform.rotation")?,
            "scale" => t.scale = vec3(&v, "transform.scale")?,
            _ => return Err(unknown("transform", field, "translation, rotation, scale")),
        }
        Ok(())
    })
}

/// `{model, material, casts_shadows, receives_shadows, visible}`.
pub(crate) fn render_table(lua: &Lua, r: &Render) -> Result<Table> {
    let table = lua.create_table_with_capacity(0, 5)?;
    table.raw_set("model", LuaModel(r.model))?;
    if let Some(m) = r.material_override {
        table.raw_set("material", LuaMaterial(m))?;
    }
    table.raw_set("casts_shadows", r.casts_shadows)?;
    table.raw_set("receives_shadows", r.receives_shadows)?;
    table.raw_set("visible", r.visible)?;
    Ok(table)
}

/// A render component from a table: patches `current`, or needs a `model` when there is none.
/// `material = false` removes the material override.
pub(crate) fn render_from(current: Option<Render>, table: &Table) -> Result<Render> {
    let mut model = current.map(|r| r.model);
    let mut r = current.unwrap_or(Render::new(coal_engine::frame::ModelId(0)));
    fields(table, "render", |field, v| {
        match field {
            "model" => match &v {
                Value::UserData(ud) => model = Some(ud.borrow::<LuaModel>()?.0),
                other => return Err(bad("render.model", "a model (from assets)", other)),
            },
            "material" => match &v {
                Value::Boolean(false) => r.material_override = None,
                Value::UserData(ud) => r.material_override = Some(ud.borrow::<LuaMaterial>()?.0),
                other => return Err(bad("render.material", "a material (from assets) or false", other)),
            },
            "casts_shadows" => r.casts_shadows = flag(&v, "render.casts_shadows")?,
            "receives_shadows" => r.receives_shadows = flag(&v, "render.receives_shadows")?,
            "visible" => r.visible = flag(&v, "render.visible")?,
            _ => {
                return Err(unknown(
                    "render",
                    field,
                    "model, material, casts_shadows, receives_shadows, visible",
                ))
            }
        }
        Ok(())
    })?;
    r.model = model.ok_or_else(|| mlua::Error::runtime("render: a new render component needs a model"))?;
    Ok(r)
}

fn kind_name(kind: LightKind) -> &'static str {
    match kind {
        LightKind::Directional => "directional",
        LightKind::Point => "point",
        LightKind::Spot => "spot",
    }
}

/// `{kind, color, intensity, range, inner_cone_degrees, outer_cone_degrees, casts_shadows, shadow}`.
pub(crate) fn light_table(lua: &Lua, l: &Light) -> Result<Table> {
    let table = lua.create_table_with_capacity(0, 8)?;
    table.raw_set("kind", kind_name(l.kind))?;
    table.raw_set("color", vec3_table(lua, l.color)?)?;
    table.raw_set("intensity", l.intensity)?;
    table.raw_set("range", l.range)?;
    table.raw_set("inner_cone_degrees", l.inner_cone.to_degrees())?;
    table.raw_set("outer_cone_degrees", l.outer_cone.to_degrees())?;
    table.raw_set("casts_shadows", l.casts_shadows)?;
    let s = &l.shadow;
    let shadow = lua.create_table_with_capacity(0, 7)?;
    shadow.raw_set("resolution", s.resolution)?;
    shadow.raw_set("constant_bias", s.constant_bias)?;
    shadow.raw_set("slope_bias", s.slope_bias)?;
    shadow.raw_set("normal_offset", s.normal_offset)?;
    shadow.raw_set("filter", ShadowFilter::name(s.filter))?;
    shadow.raw_set("cull_front_faces", s.cull_front_faces)?;
    shadow.raw_set("source_size", s.source_size)?;
    table.raw_set("shadow", shadow)?;
    Ok(table)
}

/// Patches `l` from a light table; the cones are reordered so inner <= outer, as scene files are.
pub(crate) fn patch_light(l: &mut Light, table: &Table) -> Result<()> {
    fields(table, "light", |field, v| {
        match field {
            "kind" => {
                l.kind = match text(&v, "light.kind")?.as_str() {
                    "directional" => LightKind::Directional,
                    "point" => LightKind::Point,
                    "spot" => LightKind::Spot,
                    other => {
                        return Err(mlua::Error::runtime(format!(
                            "light.kind: '{other}' is not directional, point or spot"
                        )))
                    }
                }
            }
            "color" => l.color = vec3(&v, "light.color")?,
            "intensity" => l.intensity = number(&v, "light.intensity")?,
            "range" => l.range = number(&v, "light.range")?,
            "inner_cone_degrees" => l.inner_cone = number(&v, "light.inner_cone_degrees")?.to_radians(),
            "outer_cone_degrees" => l.outer_cone = number(&v, "light.outer_cone_degrees")?.to_radians(),
            "casts_shadows" => l.casts_shadows = flag(&v, "light.casts_shadows")?,
            "shadow" => match &v {
                Value::Table(t) => patch_shadow(&mut l.shadow, t)?,
                other => return Err(bad("light.shadow", "a table", other)),
            },
            _ => {
                return Err(unknown(
                    "light",
                    field,
                    "kind, color, intensity, range, inner_cone_degrees, outer_cone_degrees, \
                     casts_shadows, shadow",
                ))
            }
        }
        Ok(())
    })?;
    let (inner, outer) = (l.inner_cone, l.outer_cone);
    l.inner_cone = inner.min(outer);
    l.outer_cone = outer.max(inner);
    Ok(())
}

fn patch_shadow(s: &mut ShadowSettings, table: &Table) -> Result<()> {
    fields(table, "light.shadow", |field, v| {
        match field {
            "resolution" => {
                let r = number(&v, "light.shadow.resolution")?;
                if !(1.0..=16384.0).contains(&r) {
                    return Err(mlua::Error::runtime(format!(
                        "light.shadow.resolution: {r} is not between 1 and 16384"
                    )));
                }
                s.resolution = r as u32;
            }
            "constant_bias" => s.constant_bias = number(&v, "light.shadow.constant_bias")?,
            "slope_bias" => s.slope_bias = number(&v, "light.shadow.slope_bias")?,
            "normal_offset" => s.normal_offset = number(&v, "light.shadow.normal_offset")?,
            "filter" => {
                let name = text(&v, "light.shadow.filter")?;
                s.filter = ShadowFilter::from_name(&name).ok_or_else(|| {
                    mlua::Error::runtime(format!(
                        "light.shadow.filter: '{name}' is not off, hw2x2, pcf3x3, pcf5x5, poisson16 or pcss"
                    ))
                })?
            }
            "cull_front_faces" => s.cull_front_faces = flag(&v, "light.shadow.cull_front_faces")?,
            "source_size" => s.source_size = number(&v, "light.shadow.source_size")?.max(0.0),
            _ => {
                return Err(unknown(
                    "light.shadow",
                    field,
                    "resolution, constant_bias, slope_bias, normal_offset, filter, cull_front_faces, \
                     source_size",
                ))
            }
        }
        Ok(())
    })
}

/// `{fov_y_degrees, near, active}`.
pub(crate) fn camera_table(lua: &Lua, c: &CameraComponent) -> Result<Table> {
    let table = lua.create_table_with_capacity(0, 3)?;
    table.raw_set("fov_y_degrees", c.fov_y.to_degrees())?;
    table.raw_set("near", c.near)?;
    table.raw_set("active", c.active)?;
    Ok(table)
}

/// Patches `c` from a camera table.
pub(crate) fn patch_camera(c: &mut CameraComponent, table: &Table) -> Result<()> {
    fields(table, "camera", |field, v| {
        match field {
            "fov_y_degrees" => c.fov_y = number(&v, "camera.fov_y_degrees")?.to_radians(),
            "near" => c.near = number(&v, "camera.near")?,
            "active" => c.active = flag(&v, "camera.active")?,
            _ => return Err(unknown("camera", field, "fov_y_degrees, near, active")),
        }
        Ok(())
    })
}

/// `{translation_rate, rotation_rate, scale_rate}`.
pub(crate) fn animation_table(lua: &Lua, a: &TrsAnimation) -> Result<Table> {
    let table = lua.create_table_with_capacity(0, 3)?;
    table.raw_set("translation_rate", vec3_table(lua, a.translation_rate)?)?;
    table.raw_set("rotation_rate", vec3_table(lua, a.rotation_rate)?)?;
    table.raw_set("scale_rate", vec3_table(lua, a.scale_rate)?)?;
    Ok(table)
}

/// Patches `a` from an animation table.
pub(crate) fn patch_animation(a: &mut TrsAnimation, table: &Table) -> Result<()> {
    fields(table, "animation", |field, v| {
        match field {
            "translation_rate" => a.translation_rate = vec3(&v, "animation.translation_rate")?,
            "rotation_rate" => a.rotation_rate = vec3(&v, "animation.rotation_rate")?,
            "scale_rate" => a.scale_rate = vec3(&v, "animation.scale_rate")?,
            _ => return Err(unknown("animation", field, "translation_rate, rotation_rate, scale_rate")),
        }
        Ok(())
    })
}
