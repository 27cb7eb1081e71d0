//! [`Scene`] -> scene file, written atomically.

use super::{
    AnimationDoc, CameraDoc, EntityDoc, EnvironmentDoc, LightDoc, MaterialDoc, ModelDoc, RenderDoc, SceneDoc,
    SceneFileError, ShadowDoc, TransformDoc, SCENE_VERSION,
};
use crate::frame::ModelSource;
use crate::scene::{CameraComponent, Light, Name, Parent, Render, Scene, Transform, TrsAnimation};
use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

/// Describes `scene` as a document whose asset paths are relative to `dir`.
///
/// Fails on a model built in code (it has no file to refer to).
pub fn scene_to_doc(scene: &Scene, dir: &Path) -> Result<SceneDoc, String> {
    let mut entities: Vec<hecs::Entity> = scene.world.query::<&Transform>().iter().map(|(e, _)| e).collect();
    entities.sort_by_key(|e| e.id());
    let ids: HashMap<hecs::Entity, u32> = entities.iter().zip(0u32..).map(|(&e, i)| (e, i)).collect();
    let mut docs = Vec::with_capacity(entities.len());
    for (&entity, id) in entities.iter().zip(0u32..) {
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
                shadow: Some(ShadowDoc {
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
        });
    }
    let env = &scene.environment;
    Ok(SceneDoc {
        version: SCENE_VERSION,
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
    })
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

/// The scene as RON text for a file in `dir`.
pub fn scene_to_string(scene: &Scene, dir: &Path) -> Result<String, String> {
    let doc = scene_to_doc(scene, dir)?;
    let config = ron::ser::PrettyConfig::new().depth_limit(4).struct_names(false);
    ron::ser::to_string_pretty(&doc, config).map_err(|e| e.to_string())
}

/// Saves `scene` to `path` atomically: the text goes to a temporary file beside it, which is then
/// renamed over `path`, so the old file survives any failure.
pub fn save_scene(scene: &Scene, path: &Path) -> Result<(), SceneFileError> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let text = scene_to_string(scene, dir)
        .map_err(|message| SceneFileError::Invalid { path: path.to_owned(), message })?;
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    let io = |source| SceneFileError::Io { path: path.to_owned(), source };
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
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
