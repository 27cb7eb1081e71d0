//! Copy and paste as scene-file text: what the system clipboard carries between editor windows
//! (and what a user can paste into a scene file by hand, or from one). A copy is a scene file of
//! the copied entities and their descendants, each copied root placed where it is in the world
//! and asset paths made absolute; a paste reads one back and brings the models and materials it
//! uses into the scene's assets.

use crate::document::{Document, EntityState};
use coal_engine::frame::{MaterialAsset, MaterialId, ModelId, ModelSource, SceneAssets};
use coal_engine::math::Aabb;
use coal_engine::scene::{Scene, WorldBounds};
use hecs::Entity;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The first line of a copy, so a paste can tell the user what the clipboard holds.
pub const HEADER: &str = "// Coal entities, copied as scene-file text\n";

/// Entities read from the clipboard, ready for [`Document::insert_copies`].
pub struct Pasted {
    /// The entities' states (parents first), parents among them by their own handles; the
    /// models and materials they use are already in the document's assets.
    pub states: Vec<(Entity, EntityState)>,
    /// The world bounds of what draws, in the copy's own placement (empty when nothing draws).
    pub bounds: Aabb,
}

/// The scene-file text of `roots` and their descendants.
pub fn copy_text(doc: &Document, roots: &[Entity]) -> Result<String, String> {
    let states = doc.states_of(roots);
    if states.is_empty() {
        return Err("nothing selected to copy".into());
    }
    let mut copy = Scene { assets: shallow_assets(&doc.scene.assets), ..Scene::default() };
    let copied: std::collections::HashSet<Entity> = states.iter().map(|(e, _)| *e).collect();
    for (e, mut s) in states {
        // A root whose parent stays behind keeps its place in the world, not under the parent.
        if s.parent.is_some_and(|p| !copied.contains(&p)) {
            s.parent = None;
            if let Some(t) = doc.world_transform(e).and_then(|w| coal_engine::scene::hierarchy::decompose(&w))
            {
                s.transform = Some(t);
            }
        }
        s.restore(&mut copy.world, e);
    }
    let script = |e: Entity, id: &dyn Fn(Entity) -> Option<u32>| coal_lua::script_attachment(&copy, e, id);
    let extras = coal_engine::scene_file::SaveExtras { settings: None, script: &script };
    // A relative folder keeps absolute paths as they are: the text means the same in any window.
    let text = coal_engine::scene_file::scene_file_text(&copy, Path::new(""), None, &extras)?;
    Ok(format!("{HEADER}{text}"))
}

/// The models (their sources absolute) and materials of `assets`, without the meshes and
/// textures a scene file does not carry.
fn shallow_assets(assets: &SceneAssets) -> SceneAssets {
    let mut models = assets.models.clone();
    for m in &mut models {
        if let ModelSource::File(p) = &m.source {
            m.source = ModelSource::File(absolute(p));
        }
    }
    let mut materials = assets.materials.clone();
    for m in &mut materials {
        let t = &mut m.material;
        for p in [
            &mut t.base_color_texture,
            &mut t.normal_texture,
            &mut t.roughness_texture,
            &mut t.metallic_texture,
        ]
        .into_iter()
        .flatten()
        {
            *p = absolute(p);
        }
    }
    SceneAssets { models, materials, ..SceneAssets::default() }
}

/// The absolute form of `p` (links resolved where the file exists).
pub(crate) fn absolute(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf()))
}

/// Reads `text` as entities to paste into `doc`, bringing their models and materials into its
/// assets. Text that is not a scene file is refused with the parser's message.
pub fn read(doc: &mut Document, text: &str) -> Result<Pasted, String> {
    let loaded = coal_engine::scene_file::load_scene_source(
        text.to_string(),
        Path::new("clipboard"),
        Path::new(""),
        &|_| {},
    )
    .map_err(|e| format!("the clipboard holds no Coal entities: {e}"))?;
    states_from(doc, crate::files::document_of(loaded, None))
        .map_err(|_| "the clipboard's scene text holds no entities".to_string())
}

/// A glTF file's node hierarchy as states to insert (see [`Pasted`]), its models (each node's
/// mesh by reference, so the scene saves them) and materials imported into `doc`'s assets;
/// with the file's load warnings. Reads the file on this thread: the editor's drops and opens
/// read it on one of its own ([`crate::imports`]) and call [`gltf_states`].
pub fn read_gltf(doc: &mut Document, path: &Path) -> Result<(Pasted, Vec<String>), String> {
    let path = absolute(path);
    let (scene, warnings) = crate::imports::read_gltf(&path)?;
    Ok((gltf_states(doc, scene, &path)?, warnings))
}

/// The entities of `scene`, a glTF file's hierarchy read by [`crate::imports::read_gltf`], as
/// states to insert into `doc`, their models and materials imported into its assets.
pub fn gltf_states(doc: &mut Document, scene: Scene, path: &Path) -> Result<Pasted, String> {
    states_from(doc, Document::new(scene, None))
        .map_err(|_| format!("{}: the file's scene has no nodes", path.display()))
}

/// Brings model `id` of `from` (its meshes, materials and textures) into `into`, or finds the
/// one `into` already has from the same file; its id there.
pub fn import_model(from: &mut SceneAssets, into: &mut SceneAssets, id: ModelId) -> ModelId {
    Import { from, into, models: HashMap::new() }.model(id)
}

/// Every entity of `source` as states for `doc`, with the assets they use imported; `Err` when
/// it has none.
fn states_from(doc: &mut Document, mut source: Document) -> Result<Pasted, ()> {
    let roots: Vec<Entity> = {
        let world = &source.scene.world;
        let mut r: Vec<Entity> =
            world.iter().map(|e| e.entity()).filter(|&e| source.scene.parent(e).is_none()).collect();
        r.sort_by_key(|e| e.id());
        r
    };
    let mut states = source.states_of(&roots);
    if states.is_empty() {
        return Err(());
    }
    let mut bounds = Aabb::EMPTY;
    for (e, _) in &states {
        if let Ok(b) = source.scene.world.get::<&WorldBounds>(*e) {
            bounds = bounds.union(&b.0);
        }
    }
    let mut import =
        Import { from: &mut source.scene.assets, into: &mut doc.scene.assets, models: HashMap::new() };
    for (_, s) in &mut states {
        if let Some(r) = s.render.as_mut() {
            r.model = import.model(r.model);
            r.material_override = r.material_override.map(|m| import.material(m));
        }
    }
    doc.assets_version += 1;
    Ok(Pasted { states, bounds })
}

/// Brings models and materials of one scene's assets into another's, reusing a model from the
/// same file or primitive, so a paste of the same crate twice draws one mesh.
struct Import<'a> {
    from: &'a mut SceneAssets,
    into: &'a mut SceneAssets,
    models: HashMap<u32, ModelId>,
}

impl Import<'_> {
    fn model(&mut self, id: ModelId) -> ModelId {
        if let Some(m) = self.models.get(&id.0) {
            return *m;
        }
        let Some(model) = self.from.models.get(id.0 as usize).cloned() else { return ModelId(0) };
        let same = |m: &&coal_engine::frame::Model| match (&m.source, &model.source) {
            (ModelSource::File(a), ModelSource::File(b)) => absolute(a) == absolute(b),
            (ModelSource::GltfPart { file: a, part: pa }, ModelSource::GltfPart { file: b, part: pb }) => {
                absolute(a) == absolute(b) && pa == pb
            }
            (ModelSource::Generated, _) => false,
            (a, b) => a == b,
        };
        let found = self.into.models.iter().position(|m| same(&m)).map(|i| ModelId(i as u32));
        let imported = found.unwrap_or_else(|| {
            let parts = model
                .parts
                .iter()
                .filter_map(|&(mesh, material)| {
                    let mesh_data = self.from.meshes.get(mesh.0 as usize)?.clone();
                    self.into.meshes.push(mesh_data);
                    Some((
                        coal_engine::frame::MeshId(self.into.meshes.len() as u32 - 1),
                        self.material(material),
                    ))
                })
                .collect();
            self.into.add_model(model.name.clone(), parts, model.source.clone())
        });
        self.models.insert(id.0, imported);
        imported
    }

    fn material(&mut self, id: MaterialId) -> MaterialId {
        let mut m: MaterialAsset = self.from.materials.get(id.0 as usize).cloned().unwrap_or_default();
        for slot in coal_engine::frame::TextureSlot::ALL {
            let slot = m.texture_mut(slot);
            *slot = slot.and_then(|t| {
                let texture = self.from.textures.get(t)?.clone();
                self.into.textures.push(texture);
                Some(self.into.textures.len() - 1)
            });
        }
        self.into.materials.push(m);
        MaterialId(self.into.materials.len() as u32 - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coal_engine::scene::{Render, Transform};
    use glam::Vec3;

    fn doc_with_a_crate() -> (Document, Entity, Entity) {
        let mut d = Document::new(Scene::default(), None);
        let cube = d.scene.assets.add_primitive(ModelSource::Cube);
        let at = |x| Some(Transform::from_translation(Vec3::new(x, 0.0, 0.0)));
        let parent = d.spawn(
            "Add",
            EntityState { name: Some("Shelf".into()), transform: at(10.0), ..Default::default() },
        );
        let parent = parent.unwrap();
        let state = EntityState {
            name: Some("Crate".into()),
            transform: at(1.0),
            parent: Some(parent),
            render: Some(Render::new(cube)),
            ..Default::default()
        };
        let crate_ = d.spawn("Add", state).unwrap();
        let lid = EntityState {
            name: Some("Lid".into()),
            transform: at(0.5),
            parent: Some(crate_),
            ..Default::default()
        };
        d.spawn("Add", lid).unwrap();
        d.scene.propagate_transforms();
        (d, parent, crate_)
    }

    #[test]
    fn a_copy_pastes_into_another_scene_with_its_child_its_model_and_its_place_in_the_world() {
        let (from, _, crate_) = doc_with_a_crate();
        let text = copy_text(&from, &[crate_]).unwrap();
        assert!(text.starts_with(HEADER), "{text}");
        let mut into = Document::new(Scene::default(), None);
        let pasted = read(&mut into, &text).unwrap();
        assert_eq!(pasted.states.len(), 2, "the crate and its lid");
        let names: Vec<String> = pasted.states.iter().map(|(e, s)| s.display_name(*e)).collect();
        assert_eq!(names, ["Crate", "Lid"]);
        let root = &pasted.states[0].1;
        assert_eq!(root.parent, None, "its parent stayed behind");
        assert_eq!(
            root.transform.unwrap().translation,
            Vec3::new(11.0, 0.0, 0.0),
            "where it was in the world"
        );
        assert_eq!(into.scene.assets.models.len(), 1, "the cube came along");
        assert!(!pasted.bounds.is_empty());
        let steps = into.undo_len();
        let selection = into.insert_copies("Paste Crate", pasted.states).unwrap();
        assert_eq!((into.undo_len(), into.scene.world.len(), selection.len()), (steps + 1, 2, 1));

        // Pasting twice reuses the model.
        let again = read(&mut into, &text).unwrap();
        into.insert_copies("Paste Crate", again.states).unwrap();
        assert_eq!(into.scene.assets.models.len(), 1);
    }

    #[test]
    fn text_that_is_not_a_scene_file_is_refused_with_the_parsers_message() {
        let mut into = Document::new(Scene::default(), None);
        for text in ["hello", "", "(version: 1, entities: [(id: 0, parent: Some(7))", "\u{0}\u{1}binary"] {
            let err = read(&mut into, text).err().unwrap_or_else(|| panic!("{text:?} was pasted"));
            assert!(err.contains("clipboard"), "{err}");
        }
        assert_eq!(into.scene.world.len(), 0);
    }

    #[test]
    fn a_pasted_parent_loop_or_a_missing_model_never_reaches_the_scene_broken() {
        let mut into = Document::new(Scene::default(), None);
        let looped = "(version: 2, entities: [(id: 0, parent: Some(1)), (id: 1, parent: Some(0))])";
        if let Ok(p) = read(&mut into, looped) {
            into.insert_copies("Paste", p.states).unwrap();
            for e in into.scene.world.iter().map(|e| e.entity()).collect::<Vec<_>>() {
                assert!(into.world_transform(e).is_some_and(|m| m.is_finite()), "a finite place for {e:?}");
            }
        }
        let missing = "(version: 2, entities: [(id: 0, render: Some((model: Obj(\"/no/such.obj\"))))])";
        match read(&mut into, missing) {
            Err(e) => assert!(e.contains("such.obj"), "{e}"),
            Ok(p) => assert!(p.states.iter().all(|(_, s)| s
                .render
                .is_none_or(|r| (r.model.0 as usize) < into.scene.assets.models.len()))),
        }
    }
}
