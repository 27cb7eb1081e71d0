//! Scripts in scene files: a [`Script`] component to and from the attachment a scene file
//! holds (its file and its parameters, with entities named by their file ids).

use crate::plain::PlainValue;
use crate::script::Script;
use coal_engine::scene::Scene;
use coal_engine::scene_file::{ParamDoc, ScriptAttachment};
use hecs::Entity;
use std::collections::HashMap;

impl Script {
    /// What a scene file keeps of this script. Model and material handles in the parameters
    /// have no file form and are saved as `nil`; so is an entity the file does not have.
    pub fn attachment(&self, id_of: &dyn Fn(Entity) -> Option<u32>) -> ScriptAttachment {
        let params = match self.params() {
            PlainValue::Table(t) if t.is_empty() => None,
            p => Some(to_doc(p, id_of)),
        };
        ScriptAttachment { path: self.path().to_path_buf(), params }
    }

    /// The component for an attachment read from a scene file whose ids map to `entities`.
    pub fn from_attachment(a: &ScriptAttachment, entities: &HashMap<u32, Entity>) -> Script {
        let params = a.params.as_ref().map_or(PlainValue::Table(Vec::new()), |p| from_doc(p, entities));
        Script::with_params(a.path.clone(), params)
    }
}

/// Gives every entity of a loaded scene file the script the file attaches to it.
pub fn attach_scene_scripts(
    scene: &mut Scene,
    scripts: &[(Entity, ScriptAttachment)],
    entities: &HashMap<u32, Entity>,
) {
    for (entity, a) in scripts {
        let _ = scene.world.insert_one(*entity, Script::from_attachment(a, entities));
    }
}

/// The script attached to `entity` in `scene`, as a scene file keeps it.
pub fn script_attachment(
    scene: &Scene,
    entity: Entity,
    id_of: &dyn Fn(Entity) -> Option<u32>,
) -> Option<ScriptAttachment> {
    scene.world.get::<&Script>(entity).ok().map(|s| s.attachment(id_of))
}

fn to_doc(value: &PlainValue, id_of: &dyn Fn(Entity) -> Option<u32>) -> ParamDoc {
    match value {
        PlainValue::Nil | PlainValue::Model(_) | PlainValue::Material(_) => ParamDoc::Nil,
        PlainValue::Boolean(b) => ParamDoc::Bool(*b),
        PlainValue::Integer(i) => ParamDoc::Int(*i),
        PlainValue::Number(n) => ParamDoc::Number(*n),
        PlainValue::String(s) => ParamDoc::String(String::from_utf8_lossy(s).into_owned()),
        PlainValue::Entity(e) => id_of(*e).map_or(ParamDoc::Nil, ParamDoc::Entity),
        PlainValue::Table(t) => {
            ParamDoc::Table(t.iter().map(|(k, v)| (to_doc(k, id_of), to_doc(v, id_of))).collect())
        }
    }
}

fn from_doc(doc: &ParamDoc, entities: &HashMap<u32, Entity>) -> PlainValue {
    match doc {
        ParamDoc::Nil => PlainValue::Nil,
        ParamDoc::Bool(b) => PlainValue::Boolean(*b),
        ParamDoc::Int(i) => PlainValue::Integer(*i),
        ParamDoc::Number(n) => PlainValue::Number(*n),
        ParamDoc::String(s) => PlainValue::String(s.as_bytes().to_vec()),
        ParamDoc::Entity(id) => entities.get(id).map_or(PlainValue::Nil, |e| PlainValue::Entity(*e)),
        ParamDoc::Table(t) => PlainValue::Table(
            t.iter()
                // A nil key cannot be set in a Lua table.
                .filter(|(k, _)| *k != ParamDoc::Nil)
                .map(|(k, v)| (from_doc(k, entities), from_doc(v, entities)))
                .collect(),
        ),
    }
}
