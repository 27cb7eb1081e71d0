//! `assets`: built-in primitives, OBJ models and materials, loaded once per source and added to
//! the scene's assets, handed to scripts as model and material handles.

use super::convert;
use super::handles::{LuaMaterial, LuaModel};
use crate::asset_cache::ModelKey;
use crate::budget::Budget;
use crate::context::{Frame, FrameSlot, HostState, ScriptInfo};
use coal_engine::frame::{MaterialAsset, MaterialId, ModelId, ModelSource, SceneAssets, TextureSlot};
use coal_engine::load_obj;
use coal_engine::material::{AlphaMode, LightModel, Material};
use coal_engine::texture::ColorSpace;
use mlua::{Lua, Table, UserData, UserDataFields, UserDataMethods, Value};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

impl UserData for LuaModel {
    fn add_fields<F: UserDataFields<Self>>(fields: &mut F) {
        fields.add_field_method_get("name", |lua, this| {
            let slot = lua.app_data_ref::<Arc<FrameSlot>>().map(|s| s.clone());
            match slot {
                Some(slot) => slot.with(|f| Ok(model(f, this.0)?.name.clone())),
                None => Ok(String::new()),
            }
        });
    }

    fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
        // Object-space bounds: min and max corners, e.g. to stand a model on the ground.
        methods.add_method("bounds", |lua, this, ()| {
            let slot = lua.app_data_ref::<Arc<FrameSlot>>().map(|s| s.clone());
            let slot = slot.ok_or_else(|| mlua::Error::runtime("no scene"))?;
            let aabb = slot.with(|f| Ok(model(f, this.0)?.aabb))?;
            Ok((convert::vec3_table(lua, aabb.min)?, convert::vec3_table(lua, aabb.max)?))
        });
        methods
            .add_meta_method(mlua::MetaMethod::ToString, |_, this, ()| Ok(format!("Model({})", this.0 .0)));
        methods.add_meta_method(mlua::MetaMethod::Eq, |_, this, other: mlua::UserDataRef<LuaModel>| {
            Ok(this.0 == other.0)
        });
    }
}

impl UserData for LuaMaterial {
    fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
        methods.add_meta_method(mlua::MetaMethod::ToString, |_, this, ()| {
            Ok(format!("Material({})", this.0 .0))
        });
        methods.add_meta_method(mlua::MetaMethod::Eq, |_, this, other: mlua::UserDataRef<LuaMaterial>| {
            Ok(this.0 == other.0)
        });
    }
}

fn model<'f>(frame: &'f Frame<'_>, id: ModelId) -> mlua::Result<&'f coal_engine::frame::Model> {
    frame
        .assets
        .models
        .get(id.0 as usize)
        .ok_or_else(|| mlua::Error::runtime(format!("model {} does not exist in this scene", id.0)))
}

/// The texture index for an optional path (sRGB colour or `linear` data).
fn texture(
    lua: &Lua,
    state: &mut HostState,
    assets: &mut SceneAssets,
    path: &Option<PathBuf>,
    linear: bool,
) -> Option<usize> {
    let path = path.as_ref()?;
    Some(untimed(lua, || state.asset_cache.texture(assets, &mut state.warnings, path, linear)))
}

/// Runs a slow loader without charging its time to the calling script's time limit.
fn untimed<R>(lua: &Lua, f: impl FnOnce() -> R) -> R {
    let start = Instant::now();
    let r = f();
    if let Some(budget) = lua.app_data_ref::<Arc<Budget>>() {
        budget.forgive(start.elapsed());
    }
    r
}

/// `assets.plane()`, `assets.cube()`, `assets.sphere()`: the unit primitives of scene files.
fn primitive(frame: &mut Frame<'_>, key: ModelKey) -> ModelId {
    let state = &mut *frame.state;
    if let Some(id) = state.asset_cache.find(frame.assets, &key) {
        return id;
    }
    let source = match key {
        ModelKey::Plane => ModelSource::Plane,
        ModelKey::Cube => ModelSource::Cube,
        _ => ModelSource::Sphere,
    };
    let id = frame.assets.add_primitive(source);
    state.asset_cache.models.insert(key, id);
    state.assets_changed = true;
    id
}

/// `assets.obj(path)`: an OBJ file with its MTL materials and their textures.
fn obj(lua: &Lua, frame: &mut Frame<'_>, path: PathBuf) -> mlua::Result<ModelId> {
    let key = ModelKey::File(path.clone());
    if let Some(id) = frame.state.asset_cache.find(frame.assets, &key) {
        return Ok(id);
    }
    let loaded = untimed(lua, || load_obj(&path)).map_err(|e| mlua::Error::runtime(e.to_string()))?;
    let state = &mut *frame.state;
    let assets = &mut *frame.assets;
    state.warnings.extend(loaded.warnings.iter().cloned());
    let id = assets.add_obj(&path, loaded, &mut |assets, t, space| {
        Some(untimed(lua, || {
            state.asset_cache.texture(assets, &mut state.warnings, t, space == ColorSpace::Linear)
        }))
    });
    state.asset_cache.models.insert(key, id);
    state.assets_changed = true;
    Ok(id)
}

/// `assets.gltf(path)`: a glTF file (`.gltf` or `.glb`) as one model, its nodes' transforms
/// baked into its meshes, with its materials and textures.
fn gltf(lua: &Lua, frame: &mut Frame<'_>, path: PathBuf) -> mlua::Result<ModelId> {
    let key = ModelKey::File(path.clone());
    if let Some(id) = frame.state.asset_cache.find(frame.assets, &key) {
        return Ok(id);
    }
    let loaded =
        untimed(lua, || coal_engine::load_gltf(&path)).map_err(|e| mlua::Error::runtime(e.to_string()))?;
    frame.state.warnings.extend(loaded.warnings.iter().cloned());
    let id = coal_engine::gltf::add_gltf_model(frame.assets, &path, loaded);
    frame.state.asset_cache.models.insert(key, id);
    frame.state.assets_changed = true;
    Ok(id)
}

/// The fields `assets.material` takes, for its error message.
const MATERIAL_FIELDS: &str = "name, base_color, metallic, roughness, emissive, light_model, alpha_mode, \
    alpha_cutoff, double_sided, base_color_texture, normal_texture, metallic_roughness_texture, \
    occlusion_texture, emissive_texture";

/// `assets.material{...}`: the fields of [`MATERIAL_FIELDS`]; texture paths are relative to the
/// script. `alpha_mode` is "opaque", "mask" (with `alpha_cutoff`, 0.5 unless given) or
/// "blend"; without one, a base colour alpha below 1 blends.
fn material(lua: &Lua, frame: &mut Frame<'_>, info: &ScriptInfo, table: &Table) -> mlua::Result<MaterialId> {
    let mut m = Material { name: String::from("script material"), ..Material::default() };
    let (mut mode, mut cutoff) = (None, None);
    convert::fields(table, "material", |field, v| {
        let path = |slot: &str| -> mlua::Result<Option<PathBuf>> {
            Ok(Some(info.resolve(&convert::text(&v, &format!("material.{slot}"))?)))
        };
        match field {
            "name" => m.name = convert::text(&v, "material.name")?,
            "base_color" => m.base_color = convert::color4(&v, "material.base_color")?,
            "metallic" => m.metallic = convert::number(&v, "material.metallic")?.clamp(0.0, 1.0),
            "roughness" => m.roughness = convert::number(&v, "material.roughness")?.clamp(0.0, 1.0),
            "emissive" => m.emissive = convert::vec3(&v, "material.emissive")?.to_array(),
            "light_model" => m.light_model = light_model(&convert::text(&v, "material.light_model")?)?,
            "alpha_mode" => mode = Some(convert::text(&v, "material.alpha_mode")?),
            "alpha_cutoff" => cutoff = Some(convert::number(&v, "material.alpha_cutoff")?),
            "double_sided" => m.double_sided = convert::flag(&v, "material.double_sided")?,
            "base_color_texture" => m.base_color_texture = path(field)?,
            "normal_texture" => m.normal_texture = path(field)?,
            "metallic_roughness_texture" => m.metallic_roughness_texture = path(field)?,
            "occlusion_texture" => m.occlusion_texture = path(field)?,
            "emissive_texture" => m.emissive_texture = path(field)?,
            _ => return Err(convert::unknown("material", field, MATERIAL_FIELDS)),
        }
        Ok(())
    })?;
    m.alpha_mode = alpha_mode(mode.as_deref(), cutoff, m.base_color)?;
    let state = &mut *frame.state;
    let assets = &mut *frame.assets;
    let mut asset = MaterialAsset::new(m);
    for slot in TextureSlot::ALL {
        let path = asset.material.texture_path(slot).cloned();
        *asset.texture_mut(slot) =
            texture(lua, state, assets, &path, slot.color_space() == ColorSpace::Linear);
    }
    assets.materials.push(asset);
    state.assets_changed = true;
    Ok(MaterialId(assets.materials.len() as u32 - 1))
}

fn light_model(name: &str) -> mlua::Result<LightModel> {
    match name {
        "pbr" => Ok(LightModel::Pbr),
        "blinn_phong" => Ok(LightModel::BlinnPhong),
        other => {
            Err(mlua::Error::runtime(format!("material.light_model: '{other}' is not pbr or blinn_phong")))
        }
    }
}

fn alpha_mode(mode: Option<&str>, cutoff: Option<f32>, base_color: [f32; 4]) -> mlua::Result<AlphaMode> {
    match mode {
        None if cutoff.is_some() => Ok(AlphaMode::mask(cutoff.unwrap_or(AlphaMode::DEFAULT_CUTOFF))),
        None => Ok(AlphaMode::implied(base_color[3])),
        Some("opaque") => Ok(AlphaMode::Opaque),
        Some("mask") => Ok(AlphaMode::mask(cutoff.unwrap_or(AlphaMode::DEFAULT_CUTOFF))),
        Some("blend") => Ok(AlphaMode::Blend),
        Some(other) => {
            Err(mlua::Error::runtime(format!("material.alpha_mode: '{other}' is not opaque, mask or blend")))
        }
    }
}

/// The `assets` table.
pub(crate) fn install(lua: &Lua, slot: &Arc<FrameSlot>) -> mlua::Result<Table> {
    let t = lua.create_table()?;
    for (name, key) in [("plane", ModelKey::Plane), ("cube", ModelKey::Cube), ("sphere", ModelKey::Sphere)] {
        let slot = slot.clone();
        t.raw_set(
            name,
            lua.create_function(move |_, ()| slot.with(|f| Ok(LuaModel(primitive(f, key.clone())))))?,
        )?;
    }
    let s = slot.clone();
    t.raw_set(
        "obj",
        lua.create_function(move |lua, path: String| {
            let info = script_info(lua)?;
            s.with(|f| Ok(LuaModel(obj(lua, f, info.resolve(&path))?)))
        })?,
    )?;
    let s = slot.clone();
    t.raw_set(
        "gltf",
        lua.create_function(move |lua, path: String| {
            let info = script_info(lua)?;
            s.with(|f| Ok(LuaModel(gltf(lua, f, info.resolve(&path))?)))
        })?,
    )?;
    let s = slot.clone();
    t.raw_set(
        "material",
        lua.create_function(move |lua, table: Value| {
            let Value::Table(table) = table else {
                return Err(mlua::Error::runtime("assets.material: expected a table of material fields"));
            };
            let info = script_info(lua)?;
            s.with(|f| Ok(LuaMaterial(material(lua, f, &info, &table)?)))
        })?,
    )?;
    Ok(t)
}

/// The running script's file (set when its state was made).
pub(crate) fn script_info(lua: &Lua) -> mlua::Result<ScriptInfo> {
    lua.app_data_ref::<ScriptInfo>()
        .map(|i| i.clone())
        .ok_or_else(|| mlua::Error::runtime("this state runs no script file"))
}
