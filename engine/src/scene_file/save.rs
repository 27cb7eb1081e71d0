//! [`Scene`] -> scene file: the text it was loaded from edited where the scene changed (or a
//! new file in the shipped files' style), written atomically with a `.bak` of the old file.

use super::source::{SaveExtras, SceneSource};
use super::{
    AlphaModeDoc, AnimationDoc, CameraDoc, EntityDoc, EnvironmentDoc, LightDoc, MaterialDoc, ModelDoc,
    RenderDoc, SceneDoc, SceneFileError, ScriptDoc, ShadowDoc, TransformDoc, SCENE_VERSION,
};
use crate::frame::{GltfPart, ModelSource};
use crate::light::ShadowSettings;
use crate::scene::{CameraComponent, Light, Name, Parent, Render, Scene, Transform, TrsAnimation};
use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

/// Describes `scene` as a document whose asset paths are relative to `dir`.
///
/// Fails on a model built in code (it has no file to refer to).
pub fn scene_to_doc(scene: &Scene, dir: &Path) -> Result<SceneDoc, String> {
    scene_to_doc_with(scene, dir, &HashMap::new(), &SaveExtras::default()).map(|(doc, _)| doc)
}

/// Describes `scene` keeping the file ids in `known`; entities without one get ids above the
/// largest, in entity order. Returns the document and every entity's id.
pub(crate) fn scene_to_doc_with(
    scene: &Scene,
    dir: &Path,
    known: &HashMap<hecs::Entity, u32>,
    extras: &SaveExtras,
) -> Result<(SceneDoc, HashMap<hecs::Entity, u32>), String> {
    let mut entities: Vec<hecs::Entity> = scene.world.query::<&Transform>().iter().map(|(e, _)| e).collect();
    entities.sort_by_key(|e| e.id());
    let mut next = known.values().max().map_or(0, |m| m + 1);
    let mut ids: HashMap<hecs::Entity, u32> = HashMap::with_capacity(entities.len());
    for &e in &entities {
        let id = known.get(&e).copied().unwrap_or_else(|| {
            next += 1;
            next - 1
        });
        ids.insert(e, id);
    }
    entities.sort_by_key(|e| ids[e]);
    let id_of = |e: hecs::Entity| ids.get(&e).copied();
    let mut docs = Vec::with_capacity(entities.len());
    for &entity in &entities {
        let id = ids[&entity];
        let e = scene.world.entity(entity).map_err(|_| format!("entity {entity:?} vanished"))?;
        let Some(t) = e.get::<&Transform>().map(|t| *t) else { continue };
        let parent = e.get::<&Parent>().and_then(|p| ids.get(&p.0).copied());
        let render = match e.get::<&Render>().map(|r| *r) {
            Some(r) => Some(render_doc(scene, &r, dir)?),
            None => None,
        };
        docs.push(EntityDoc {
            id,
            name: e.get::<&Name>().map(|n| n.0.clone()),
            parent,
            transform: TransformDoc {
                translation: t.translation.into(),
                rotation: t.rotation.to_array(),
                scale: t.scale.into(),
            },
            animation: e.get::<&TrsAnimation>().map(|a| AnimationDoc {
                translation_rate: a.translation_rate.into(),
                rotation_rate: a.rotation_rate.into(),
                scale_rate: a.scale_rate.into(),
            }),
            render,
            light: e.get::<&Light>().map(|l| LightDoc {
                kind: l.kind.into(),
                color: l.color.into(),
                intensity: l.intensity,
                range: l.range,
                inner_cone_degrees: l.inner_cone.to_degrees(),
                outer_cone_degrees: l.outer_cone.to_degrees(),
                casts_shadows: l.casts_shadows,
                shadow: (l.shadow != ShadowSettings::default()).then(|| ShadowDoc {
                    resolution: l.shadow.resolution,
                    constant_bias: l.shadow.constant_bias,
                    slope_bias: l.shadow.slope_bias,
                    normal_offset: l.shadow.normal_offset,
                    filter: l.shadow.filter.into(),
                    cull_front_faces: l.shadow.cull_front_faces,
                    source_size: Some(l.shadow.source_size),
                }),
            }),
            camera: e.get::<&CameraComponent>().map(|c| CameraDoc {
                fov_y_degrees: c.fov_y.to_degrees(),
                near: c.near,
                active: c.active,
            }),
            script: (extras.script)(entity, &id_of)
                .map(|s| ScriptDoc { path: relative_path(&s.path, dir), params: s.params }),
        });
    }
    let env = &scene.environment;
    let doc = SceneDoc {
        version: SCENE_VERSION,
        settings: extras.settings.map(super::settings_map).unwrap_or_default(),
        environment: EnvironmentDoc {
            sky_ambient: env.sky_ambient.into(),
            ground_ambient: env.ground_ambient.into(),
            background: env.background.into(),
            skybox: env.skybox.as_ref().map(|s| match s {
                crate::skybox::SkyboxSource::Equirect(p) => super::SkyboxDoc::Equirect(relative_path(p, dir)),
                crate::skybox::SkyboxSource::Cube(faces) => {
                    super::SkyboxDoc::Cube(faces.iter().map(|p| relative_path(p, dir)).collect())
                }
            }),
        },
        entities: docs,
    };
    Ok((doc, ids))
}

fn render_doc(scene: &Scene, r: &Render, dir: &Path) -> Result<RenderDoc, String> {
    let model = scene
        .assets
        .models
        .get(r.model.0 as usize)
        .ok_or_else(|| format!("model {:?} does not exist", r.model))?;
    let model_doc = match &model.source {
        ModelSource::Plane => ModelDoc::Plane,
        ModelSource::Cube => ModelDoc::Cube,
        ModelSource::Sphere => ModelDoc::Sphere,
        ModelSource::File(p) if crate::gltf::is_gltf_path(p) => ModelDoc::Gltf(relative_path(p, dir)),
        ModelSource::GltfPart { file, part: GltfPart::Mesh(key) } => {
            ModelDoc::GltfMesh(relative_path(file, dir), key.clone())
        }
        ModelSource::GltfPart { file, part: GltfPart::Node(key) } => {
            ModelDoc::GltfNode(relative_path(file, dir), key.clone())
        }
        ModelSource::File(p) => ModelDoc::Obj(relative_path(p, dir)),
        ModelSource::Generated => {
            return Err(format!("model '{}' was built in code and has no file", model.name))
        }
    };
    let material = r.material_override.and_then(|m| scene.assets.materials.get(m.0 as usize)).map(|m| {
        let m = &m.material;
        MaterialDoc {
            base_color: m.base_color,
            metallic: m.metallic,
            roughness: m.roughness,
            emissive: m.emissive,
            light_model: m.light_model.into(),
            base_color_texture: m.base_color_texture.as_ref().map(|p| relative_path(p, dir)),
            normal_texture: m.normal_texture.as_ref().map(|p| relative_path(p, dir)),
            metallic_roughness_texture: m.metallic_roughness_texture.as_ref().map(|p| relative_path(p, dir)),
            occlusion_texture: m.occlusion_texture.as_ref().map(|p| relative_path(p, dir)),
            emissive_texture: m.emissive_texture.as_ref().map(|p| relative_path(p, dir)),
            alpha_mode: AlphaModeDoc::saved(m.alpha_mode, m.base_color),
            double_sided: m.double_sided,
        }
    });
    Ok(RenderDoc {
        model: model_doc,
        material,
        casts_shadows: r.casts_shadows,
        receives_shadows: r.receives_shadows,
        visible: r.visible,
    })
}

/// The scene as RON text for a new file in `dir`.
pub fn scene_to_string(scene: &Scene, dir: &Path) -> Result<String, String> {
    super::patch::pretty_document(&scene_to_doc(scene, dir)?)
}

/// The text a save of `scene` writes into `dir`: `source`'s text edited where the scene
/// differs from it, or a new file. Also returns the document and every entity's file id.
pub(crate) fn scene_text(
    scene: &Scene,
    dir: &Path,
    source: Option<&SceneSource>,
    extras: &SaveExtras,
) -> Result<(String, SceneDoc, HashMap<hecs::Entity, u32>), String> {
    let empty = HashMap::new();
    let (doc, ids) = scene_to_doc_with(scene, dir, source.map_or(&empty, |s| &s.ids), extras)?;
    let text = match source {
        Some(s) => super::patch::patch_document(&s.text, &s.baseline, &doc).or_else(|e| {
            tracing::warn!("cannot edit the scene file in place ({e}); writing it anew");
            super::patch::pretty_document(&doc)
        })?,
        None => super::patch::pretty_document(&doc)?,
    };
    Ok((text, doc, ids))
}

/// The text [`save_scene_file`] would write for `scene` into a file in `dir`.
pub fn scene_file_text(
    scene: &Scene,
    dir: &Path,
    source: Option<&SceneSource>,
    extras: &SaveExtras,
) -> Result<String, String> {
    scene_text(scene, dir, source, extras).map(|(text, _, _)| text)
}

/// Saves `scene` to `path` atomically (see [`write_file_atomic`]).
pub fn save_scene(scene: &Scene, path: &Path) -> Result<(), SceneFileError> {
    save_scene_file(scene, path, None, &SaveExtras::default()).map(|_| ())
}

/// Saves `scene` to `path`, editing `source` (the file as loaded or last saved) so that only
/// the lines of what changed differ, with `extras` (scripts, settings). An unchanged scene
/// leaves the file untouched. Returns the source for the next save.
pub fn save_scene_file(
    scene: &Scene,
    path: &Path,
    source: Option<&SceneSource>,
    extras: &SaveExtras,
) -> Result<SceneSource, SceneFileError> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let (text, baseline, ids) = scene_text(scene, dir, source, extras)
        .map_err(|message| SceneFileError::Invalid { path: path.to_owned(), message })?;
    if std::fs::read(path).ok().as_deref() != Some(text.as_bytes()) {
        write_file_atomic(path, text.as_bytes(), true)
            .map_err(|source| SceneFileError::Io { path: path.to_owned(), source })?;
    }
    Ok(SceneSource { text, baseline, ids })
}

/// Writes `bytes` to `path` so that a crash or a kill at any moment leaves either the old file
/// or the new one: a temporary file beside it is written and flushed to the disk, renamed over
/// `path`, and the folder flushed. With `backup`, the old file is first kept as `path.bak`
/// (the same way).
pub fn write_file_atomic(path: &Path, bytes: &[u8], backup: bool) -> std::io::Result<()> {
    use std::io::Write;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if backup {
        if let Ok(old) = std::fs::read(path) {
            let mut bak = path.as_os_str().to_owned();
            bak.push(".bak");
            write_file_atomic(Path::new(&bak), &old, false)?;
        }
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    let written = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written?;
    // The rename is durable only once the folder is on disk too (not possible on every system).
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// `path` relative to `dir` when both are relative or both absolute (lexically, with `..`);
/// otherwise `path` as it is. Always with `/` separators so files travel between systems.
pub(crate) fn relative_path(path: &Path, dir: &Path) -> String {
    let normal = |p: &Path| -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for c in p.components() {
            match c {
                Component::CurDir => {}
                Component::ParentDir if out.last().is_some_and(|l| l != "..") => {
                    out.pop();
                }
                other => out.push(other.as_os_str().to_string_lossy().into_owned()),
            }
        }
        out
    };
    if path.is_absolute() != dir.is_absolute() {
        return path.to_string_lossy().replace('\\', "/");
    }
    let (p, d) = (normal(path), normal(dir));
    let common = p.iter().zip(&d).take_while(|(a, b)| a == b).count();
    let mut parts: Vec<String> = std::iter::repeat_n("..".to_string(), d.len() - common).collect();
    parts.extend(p[common..].iter().cloned());
    let joined = parts.join("/");
    if joined.is_empty() {
        PathBuf::from(".").to_string_lossy().into_owned()
    } else {
        joined
    }
}
