//! What a loaded scene remembers of its file, so that a save edits that file instead of
//! rewriting it, and what a scene file holds beyond the ECS world (scripts, render settings).

use super::{ParamDoc, SceneDoc};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use hecs::Entity;
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

/// The text a scene was loaded from (or last saved as) and the document it described: a save
/// changes only the lines of what differs from it. Entities keep their file ids through it.
#[derive(Clone, Debug)]
pub struct SceneSource {
    pub(crate) text: String,
    pub(crate) baseline: SceneDoc,
    pub(crate) ids: HashMap<Entity, u32>,
}

impl SceneSource {
    /// The file id of `entity` (None for an entity the file does not have yet).
    pub fn id_of(&self, entity: Entity) -> Option<u32> {
        self.ids.get(&entity).copied()
    }

    /// The text as loaded or last saved.
    pub fn text(&self) -> &str {
        &self.text
    }
}

/// A script attached to an entity, as a scene file holds it: the file, resolved against the
/// scene's folder, and its parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptAttachment {
    /// The Lua file.
    pub path: PathBuf,
    /// Its parameters (plain data; entities by file id).
    pub params: Option<ParamDoc>,
}

/// A scene file loaded: the world and what the world does not hold.
pub struct LoadedScene {
    /// The entities, assets and environment.
    pub scene: Scene,
    /// Problems that did not stop the load (missing textures, bad settings), each naming the file.
    pub warnings: Vec<String>,
    /// What a save needs to edit the file in place.
    pub source: SceneSource,
    /// The scene's render settings (apply them with [`apply_settings`]).
    pub settings: BTreeMap<String, String>,
    /// The scripts attached to entities (coal-lua turns them into components).
    pub scripts: Vec<(Entity, ScriptAttachment)>,
    /// Each file id's entity (what `ParamDoc::Entity` refers to).
    pub entities: HashMap<u32, Entity>,
}

/// Maps an entity to its file id (None: not in the file).
pub type IdOf<'a> = &'a dyn Fn(Entity) -> Option<u32>;

/// The script attached to an entity, with entity parameters turned into file ids.
pub type ScriptOf<'a> = &'a dyn Fn(Entity, IdOf) -> Option<ScriptAttachment>;

/// What a save writes beyond the ECS world.
pub struct SaveExtras<'a> {
    /// The render settings to keep with the scene (those differing from the defaults are written).
    pub settings: Option<&'a RenderSettings>,
    /// The script attached to an entity, if any; entity parameters are turned into file ids
    /// with the function given.
    pub script: ScriptOf<'a>,
}

impl Default for SaveExtras<'_> {
    fn default() -> Self {
        SaveExtras { settings: None, script: &|_, _| None }
    }
}

/// The `--set` keys and values of `settings` that differ from the defaults (the benchmark-only
/// `force_passes` and the editor's `grid` are never kept with a scene).
pub fn settings_map(settings: &RenderSettings) -> BTreeMap<String, String> {
    let defaults = RenderSettings::default().assignments();
    let kept = |k: &str| !["force_passes", "grid", "debug"].contains(&k);
    settings
        .assignments()
        .into_iter()
        .filter(|(k, v)| kept(k) && defaults.iter().all(|(dk, dv)| dk != k || dv != v))
        .collect()
}

/// Applies a scene's settings over `settings`; returns a message for each that could not be.
pub fn apply_settings(settings: &mut RenderSettings, map: &BTreeMap<String, String>) -> Vec<String> {
    map.iter().filter_map(|(k, v)| settings.set(&format!("{k}={v}")).err().map(|e| e.to_string())).collect()
}
