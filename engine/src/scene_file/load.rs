//! Scene file -> [`Scene`]: parse, resolve and load every asset once (in parallel), then spawn.

use super::source::{LoadedScene, SaveExtras, SceneSource, ScriptAttachment};
use super::{
    AlphaModeDoc, EntityDoc, MaterialDoc, ModelDoc, SceneDoc, SceneFileError, OLDEST_SCENE_VERSION,
    SCENE_VERSION,
};
use crate::frame::GltfPart;
use crate::frame::{MaterialAsset, MaterialId, ModelId, ModelSource, SceneAssets, TextureFile};
use crate::gltf::{load_gltf, GltfAssets, GltfModel};
use crate::material::{AlphaMode, Material};
use crate::obj::{load_obj, ObjModel};
use crate::scene::{
    CameraComponent, Environment, Light, Name, Parent, Render, Scene, ShadowSettings, Transform,
    TrsAnimation, WorldTransform,
};
use crate::skybox::{load_skybox, SkyboxSource};
use crate::texture::{fallback_texture, load_texture, ColorSpace, TextureData};
use crate::AssetError;
use glam::{Quat, Vec3};
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// How far loading has got, reported after each asset file.
#[derive(Clone, Debug)]
pub struct LoadProgress {
    /// Asset files finished (loaded or failed).
    pub files_done: usize,
    /// Asset files the scene refers to.
    pub files_total: usize,
    /// Bytes of the finished files.
    pub bytes_done: u64,
    /// Bytes of all files.
    pub bytes_total: u64,
    /// The file just finished.
    pub file: PathBuf,
}

/// Loads a scene file; `progress` is called (from loader threads) after each asset file.
/// Returns the scene and the warnings of assets that loaded with problems (missing textures).
pub fn load_scene(
    path: &Path,
    progress: &(dyn Fn(&LoadProgress) + Sync),
) -> Result<(Scene, Vec<String>), SceneFileError> {
    load_scene_file(path, progress).map(|l| (l.scene, l.warnings))
}

/// Loads a scene file with everything it holds beyond the world (scripts, settings) and what a
/// save needs to edit it in place.
pub fn load_scene_file(
    path: &Path,
    progress: &(dyn Fn(&LoadProgress) + Sync),
) -> Result<LoadedScene, SceneFileError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| SceneFileError::Io { path: path.to_owned(), source })?;
    let base = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    load_scene_source(text, path, base, progress)
}

/// Parses `text` (named `path` in errors) with asset paths relative to `base`.
pub fn load_scene_str(
    text: &str,
    path: &Path,
    base: &Path,
    progress: &(dyn Fn(&LoadProgress) + Sync),
) -> Result<(Scene, Vec<String>), SceneFileError> {
    load_scene_source(text.to_string(), path, base, progress).map(|l| (l.scene, l.warnings))
}

/// [`load_scene_str`] keeping the text and everything beyond the world.
pub fn load_scene_source(
    text: String,
    path: &Path,
    base: &Path,
    progress: &(dyn Fn(&LoadProgress) + Sync),
) -> Result<LoadedScene, SceneFileError> {
    // Windows editors start UTF-8 files with a byte-order mark; it is not part of the RON.
    let body = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let doc: SceneDoc = ron::from_str(body).map_err(|e| SceneFileError::Syntax {
        path: path.to_owned(),
        line: e.position.line,
        column: e.position.col,
        message: e.code.to_string(),
    })?;
    let invalid = |message: String| SceneFileError::Invalid { path: path.to_owned(), message };
    if doc.version > SCENE_VERSION {
        return Err(invalid(format!(
            "version {} was written by a newer Coal; this build reads versions {OLDEST_SCENE_VERSION} to {SCENE_VERSION}",
            doc.version
        )));
    }
    if doc.version < OLDEST_SCENE_VERSION {
        return Err(invalid(format!(
            "version {} is not a scene file version (this build reads {OLDEST_SCENE_VERSION} to {SCENE_VERSION})",
            doc.version
        )));
    }
    check_hierarchy(&doc.entities).map_err(invalid)?;

    let mut warnings = Vec::new();
    let files = AssetFiles::collect(&doc, base);
    let loaded = files.load(progress);

    let mut assets = SceneAssets::default();
    let mut textures: HashMap<PathBuf, usize> = HashMap::new();
    for (file, color_space, texture) in loaded.textures {
        let texture = texture.unwrap_or_else(|e| {
            warnings.push(format!("{e} (using the fallback texture)"));
            fallback_texture()
        });
        assets.textures.push(texture.into());
        let index = assets.textures.len() - 1;
        // A fallback is kept by path too: fixing the file on disk reloads it.
        assets.texture_files.push(TextureFile { texture: index, path: file.clone(), color_space });
        textures.insert(file, index);
    }
    let mut models: HashMap<ModelDoc, ModelId> = HashMap::new();
    for (file, model) in loaded.objs {
        let model = model?;
        warnings.extend(model.warnings.iter().cloned());
        let id = assets.add_obj(&file, model, &mut |_, t, _| textures.get(t).copied());
        models.insert(ModelDoc::Obj(file.to_string_lossy().into_owned()), id);
    }
    for (file, model) in loaded.gltfs {
        let model = model?;
        warnings.extend(model.warnings.iter().cloned());
        let mut gltf = GltfAssets::add(&mut assets, &file, model);
        let absolute = file.to_string_lossy().into_owned();
        // Each reference to the file becomes its model once; the textures are shared.
        for doc_model in doc.entities.iter().filter_map(|e| e.render.as_ref()).map(|r| &r.model) {
            if doc_model.gltf_file().map(|f| base.join(f)) != Some(file.clone()) {
                continue;
            }
            let key = match doc_model {
                ModelDoc::Gltf(_) => ModelDoc::Gltf(absolute.clone()),
                ModelDoc::GltfMesh(_, m) => ModelDoc::GltfMesh(absolute.clone(), m.clone()),
                ModelDoc::GltfNode(_, n) => ModelDoc::GltfNode(absolute.clone(), n.clone()),
                _ => continue,
            };
            if models.contains_key(&key) {
                continue;
            }
            let id = match &key {
                ModelDoc::GltfMesh(_, m) => gltf.part(&mut assets, &GltfPart::Mesh(m.clone())),
                ModelDoc::GltfNode(_, n) => gltf.part(&mut assets, &GltfPart::Node(n.clone())),
                _ => Ok(gltf.whole(&mut assets)),
            }
            .map_err(|message| AssetError::parse(&file, None, message))?;
            models.insert(key, id);
        }
    }

    // A skybox that fails to load is a warning, like a missing texture: the scene renders
    // without it.
    let skybox = match &doc.environment.skybox {
        None => None,
        Some(super::SkyboxDoc::Equirect(p)) => Some(SkyboxSource::Equirect(base.join(p))),
        Some(super::SkyboxDoc::Cube(faces)) => {
            let faces: [PathBuf; 6] =
                faces.iter().map(|p| base.join(p)).collect::<Vec<_>>().try_into().map_err(
                    |f: Vec<PathBuf>| invalid(format!("a cube skybox needs 6 faces, not {}", f.len())),
                )?;
            Some(SkyboxSource::Cube(faces))
        }
    };
    if let Some(source) = &skybox {
        match load_skybox(source) {
            Ok(image) => assets.skybox = Some(image.into()),
            Err(e) => warnings.push(format!("{e} (no skybox)")),
        }
    }
    let mut scene = Scene {
        world: hecs::World::new(),
        assets,
        environment: Environment {
            sky_ambient: finite_vec(doc.environment.sky_ambient),
            ground_ambient: finite_vec(doc.environment.ground_ambient),
            background: finite_vec(doc.environment.background),
            skybox,
        },
    };
    let mut entities = BTreeMap::new();
    for e in &doc.entities {
        let entity = scene.world.spawn((Transform::IDENTITY, WorldTransform::default()));
        entities.insert(e.id, entity);
        let t = &e.transform;
        let rotation = Quat::from_array(t.rotation);
        let rotation = if rotation.length_squared() > 1e-12 && rotation.is_finite() {
            rotation.normalize()
        } else {
            warnings.push(format!(
                "{}: entity {}: rotation {:?} is not a rotation; using none",
                path.display(),
                e.id,
                t.rotation
            ));
            Quat::IDENTITY
        };
        let transform =
            Transform { translation: Vec3::from(t.translation), rotation, scale: Vec3::from(t.scale) };
        let _ = scene.world.insert_one(entity, transform);
        if let Some(name) = &e.name {
            let _ = scene.world.insert_one(entity, Name(name.clone()));
        }
        if let Some(a) = &e.animation {
            let _ = scene.world.insert_one(
                entity,
                TrsAnimation {
                    translation_rate: a.translation_rate.into(),
                    rotation_rate: a.rotation_rate.into(),
                    scale_rate: a.scale_rate.into(),
                },
            );
        }
        if let Some(r) = &e.render {
            let absolute = |rel: &str| base.join(rel).to_string_lossy().into_owned();
            let model = match &r.model {
                ModelDoc::Obj(rel) => models[&ModelDoc::Obj(base.join(rel).to_string_lossy().into_owned())],
                ModelDoc::Gltf(rel) => models[&ModelDoc::Gltf(absolute(rel))],
                ModelDoc::GltfMesh(rel, m) => models[&ModelDoc::GltfMesh(absolute(rel), m.clone())],
                ModelDoc::GltfNode(rel, n) => models[&ModelDoc::GltfNode(absolute(rel), n.clone())],
                builtin => *models
                    .entry(builtin.clone())
                    .or_insert_with(|| scene.assets.add_primitive(builtin_source(builtin))),
            };
            let material_override =
                r.material.as_ref().map(|m| add_material(&mut scene.assets, m, base, &textures));
            let _ = scene.world.insert_one(
                entity,
                Render {
                    model,
                    material_override,
                    casts_shadows: r.casts_shadows,
                    receives_shadows: r.receives_shadows,
                    visible: r.visible,
                },
            );
        }
        if let Some(l) = &e.light {
            let (inner, outer) = (l.inner_cone_degrees.to_radians(), l.outer_cone_degrees.to_radians());
            let _ = scene.world.insert_one(
                entity,
                Light {
                    kind: l.kind.into(),
                    color: finite_vec(l.color),
                    intensity: l.intensity,
                    range: l.range,
                    inner_cone: inner.min(outer),
                    outer_cone: outer.max(inner),
                    casts_shadows: l.casts_shadows,
                    shadow: l.shadow.as_ref().map_or_else(ShadowSettings::default, |s| ShadowSettings {
                        resolution: s.resolution,
                        // These reach vkCmdSetDepthBias and the shadow shader as they are.
                        constant_bias: finite_or(s.constant_bias, ShadowSettings::default().constant_bias),
                        slope_bias: finite_or(s.slope_bias, ShadowSettings::default().slope_bias),
                        normal_offset: finite_or(s.normal_offset, ShadowSettings::default().normal_offset),
                        filter: s.filter.into(),
                        cull_front_faces: s.cull_front_faces,
                        source_size: s
                            .source_size
                            .filter(|x| x.is_finite() && *x >= 0.0)
                            .unwrap_or(ShadowSettings::default().source_size),
                    }),
                },
            );
        }
        if let Some(c) = &e.camera {
            let _ = scene.world.insert_one(
                entity,
                CameraComponent { fov_y: c.fov_y_degrees.to_radians(), near: c.near, active: c.active },
            );
        }
    }
    for e in &doc.entities {
        if let Some(parent) = e.parent {
            let _ = scene.world.insert_one(entities[&e.id], Parent(entities[&parent]));
        }
    }
    let scripts: Vec<(hecs::Entity, ScriptAttachment)> = doc
        .entities
        .iter()
        .filter_map(|e| {
            let s = e.script.as_ref()?;
            Some((entities[&e.id], ScriptAttachment { path: base.join(&s.path), params: s.params.clone() }))
        })
        .collect();
    // Settings in the canonical spelling `settings_map` writes, so that an untouched scene
    // saves unchanged however its file spells them.
    let mut loaded_settings = crate::settings::RenderSettings::default();
    for w in super::apply_settings(&mut loaded_settings, &doc.settings) {
        warnings.push(format!("{}: {w} (ignored)", path.display()));
    }
    let settings = super::settings_map(&loaded_settings);
    let ids: HashMap<hecs::Entity, u32> = entities.iter().map(|(&id, &e)| (e, id)).collect();
    let by_entity: HashMap<hecs::Entity, &ScriptAttachment> = scripts.iter().map(|(e, s)| (*e, s)).collect();
    let script =
        |e: hecs::Entity, _: &dyn Fn(hecs::Entity) -> Option<u32>| by_entity.get(&e).map(|s| (*s).clone());
    let extras = SaveExtras { settings: Some(&loaded_settings), script: &script };
    let (mut baseline, _) = super::save::scene_to_doc_with(&scene, base, &ids, &extras)
        .map_err(|message| invalid(format!("cannot describe the loaded scene: {message}")))?;
    baseline.version = doc.version;
    let source = SceneSource { text, baseline, ids };
    Ok(LoadedScene { scene, warnings, source, settings, scripts, entities: entities.into_iter().collect() })
}

fn finite_or(x: f32, default: f32) -> f32 {
    if x.is_finite() {
        x
    } else {
        default
    }
}

fn finite_vec(v: [f32; 3]) -> Vec3 {
    let v = Vec3::from(v);
    if v.is_finite() {
        v
    } else {
        Vec3::ZERO
    }
}

/// Ids unique, parents exist, no cycles: checked before anything is spawned.
///
/// Returns the number of parent links followed, at most one per entity whatever the depth: each
/// walk up stops at the first entity an earlier walk settled, so a 100,000-deep chain costs
/// what 100,000 siblings do (walking to the root from every entity was quadratic in depth).
pub(super) fn check_hierarchy(entities: &[EntityDoc]) -> Result<usize, String> {
    let mut index = HashMap::with_capacity(entities.len());
    for (i, e) in entities.iter().enumerate() {
        if index.insert(e.id, i).is_some() {
            return Err(format!("entity id {} is used twice", e.id));
        }
    }
    let parent = entities
        .iter()
        .map(|e| match e.parent {
            None => Ok(None),
            Some(p) => index
                .get(&p)
                .map(|&i| Some(i))
                .ok_or_else(|| format!("entity {} names parent {p}, which does not exist", e.id)),
        })
        .collect::<Result<Vec<Option<usize>>, String>>()?;

    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        Unseen,
        OnPath,
        Settled,
    }
    let mut mark = vec![Mark::Unseen; entities.len()];
    let mut path = Vec::new();
    let mut steps = 0;
    for start in 0..entities.len() {
        let mut at = Some(start);
        while let Some(i) = at {
            match mark[i] {
                Mark::Settled => break,
                // Reached again before the walk ended: it is on a loop.
                Mark::OnPath => return Err(format!("entity {} is its own ancestor", entities[i].id)),
                Mark::Unseen => {
                    mark[i] = Mark::OnPath;
                    path.push(i);
                    at = parent[i];
                    steps += usize::from(at.is_some());
                }
            }
        }
        for i in path.drain(..) {
            mark[i] = Mark::Settled;
        }
    }
    Ok(steps)
}

/// Every distinct OBJ, glTF and texture file a scene refers to, resolved against the scene's
/// folder.
struct AssetFiles {
    objs: Vec<PathBuf>,
    gltfs: Vec<PathBuf>,
    textures: Vec<PathBuf>,
    /// Textures the scene's own materials use as normal maps (decoded as linear data).
    /// Textures read as data, not colour (normal, metallic-roughness, occlusion, opacity).
    linear: HashSet<PathBuf>,
}

struct LoadedFiles {
    objs: Vec<(PathBuf, Result<ObjModel, AssetError>)>,
    gltfs: Vec<(PathBuf, Result<GltfModel, AssetError>)>,
    textures: Vec<(PathBuf, ColorSpace, Result<TextureData, AssetError>)>,
}

impl AssetFiles {
    fn collect(doc: &SceneDoc, base: &Path) -> AssetFiles {
        let (mut objs, mut gltfs, mut textures) = (Vec::new(), Vec::new(), Vec::new());
        let (mut seen_objs, mut seen_textures) = (HashSet::new(), HashSet::new());
        let mut linear = HashSet::new();
        for r in doc.entities.iter().filter_map(|e| e.render.as_ref()) {
            match &r.model {
                ModelDoc::Obj(rel) if seen_objs.insert(base.join(rel)) => objs.push(base.join(rel)),
                // A glTF's images are decoded by its own loader, on the same pool.
                m if m.gltf_file().is_some_and(|rel| seen_objs.insert(base.join(rel))) => {
                    gltfs.extend(m.gltf_file().map(|rel| base.join(rel)))
                }
                _ => {}
            }
            for (rel, space) in
                r.material.iter().flat_map(MaterialDoc::textures).filter_map(|(t, s)| Some((t?, s)))
            {
                let p = base.join(rel);
                if space == ColorSpace::Linear {
                    linear.insert(p.clone());
                }
                if seen_textures.insert(p.clone()) {
                    textures.push(p);
                }
            }
        }
        AssetFiles { objs, gltfs, textures, linear }
    }

    /// Loads OBJs, then their textures and the scene's, each file once, on the rayon pool.
    fn load(&self, progress: &(dyn Fn(&LoadProgress) + Sync)) -> LoadedFiles {
        let size = |p: &PathBuf| std::fs::metadata(p).map_or(0, |m| m.len());
        let done = AtomicUsize::new(0);
        let bytes_done = AtomicU64::new(0);
        let bytes_total =
            AtomicU64::new(self.objs.iter().chain(&self.gltfs).chain(&self.textures).map(size).sum());
        let total = AtomicUsize::new(self.objs.len() + self.gltfs.len() + self.textures.len());
        let report = |file: &PathBuf| {
            let bytes = size(file);
            progress(&LoadProgress {
                files_done: done.fetch_add(1, Ordering::AcqRel) + 1,
                files_total: total.load(Ordering::Acquire),
                bytes_done: bytes_done.fetch_add(bytes, Ordering::AcqRel) + bytes,
                bytes_total: bytes_total.load(Ordering::Acquire),
                file: file.clone(),
            });
        };
        let objs: Vec<_> = self
            .objs
            .par_iter()
            // One file per task, so a big file does not leave the other threads idle.
            .with_max_len(1)
            .map(|p| {
                let model = load_obj(p);
                report(p);
                (p.clone(), model)
            })
            .collect();
        let gltfs: Vec<_> = self
            .gltfs
            .par_iter()
            .with_max_len(1)
            .map(|p| {
                let model = load_gltf(p);
                report(p);
                (p.clone(), model)
            })
            .collect();
        // OBJ materials name textures of their own: they join the same once-per-file set.
        let mut textures = self.textures.clone();
        for (_, model) in &objs {
            for m in model.iter().flat_map(|m| &m.materials) {
                for t in [&m.base_color_texture, &m.normal_texture, &m.opacity_texture].into_iter().flatten()
                {
                    if !textures.contains(t) {
                        bytes_total.fetch_add(size(t), Ordering::AcqRel);
                        total.fetch_add(1, Ordering::AcqRel);
                        textures.push(t.clone());
                    }
                }
            }
        }
        let mut linear: HashSet<PathBuf> = objs
            .iter()
            .flat_map(|(_, m)| m.iter().flat_map(|m| &m.materials))
            .flat_map(|m| m.normal_texture.iter().chain(&m.opacity_texture).cloned())
            .collect();
        linear.extend(self.linear.iter().cloned());
        let textures = textures
            .par_iter()
            .with_max_len(1)
            .map(|p| {
                let space = if linear.contains(p) { ColorSpace::Linear } else { ColorSpace::Srgb };
                let texture = load_texture(p, space);
                report(p);
                (p.clone(), space, texture)
            })
            .collect();
        LoadedFiles { objs, gltfs, textures }
    }
}

/// The model source of a built-in `ModelDoc` (`Obj` and `Gltf` never reach here).
fn builtin_source(model: &ModelDoc) -> ModelSource {
    match model {
        ModelDoc::Plane => ModelSource::Plane,
        ModelDoc::Cube => ModelSource::Cube,
        _ => ModelSource::Sphere,
    }
}

fn add_material(
    assets: &mut SceneAssets,
    doc: &MaterialDoc,
    base: &Path,
    textures: &HashMap<PathBuf, usize>,
) -> MaterialId {
    let path = |t: &Option<String>| t.as_ref().map(|t| base.join(t));
    let base_color = if doc.base_color.iter().all(|c| c.is_finite()) { doc.base_color } else { [1.0; 4] };
    let material = Material {
        name: String::from("scene material"),
        // Factors go to the GPU as they are; NaN survives `clamp`.
        base_color,
        metallic: finite_or(doc.metallic, 0.0).clamp(0.0, 1.0),
        roughness: finite_or(doc.roughness, Material::default().roughness).clamp(0.0, 1.0),
        emissive: finite_vec(doc.emissive).to_array(),
        light_model: doc.light_model.into(),
        base_color_texture: path(&doc.base_color_texture),
        normal_texture: path(&doc.normal_texture),
        metallic_roughness_texture: path(&doc.metallic_roughness_texture),
        occlusion_texture: path(&doc.occlusion_texture),
        emissive_texture: path(&doc.emissive_texture),
        alpha_mode: doc.alpha_mode.map_or_else(|| AlphaMode::implied(base_color[3]), AlphaModeDoc::mode),
        double_sided: doc.double_sided,
        ..Material::default()
    };
    let slot = |t: &Option<String>| path(t).and_then(|p| textures.get(&p).copied());
    assets.materials.push(MaterialAsset {
        base_color_texture: slot(&doc.base_color_texture),
        normal_texture: slot(&doc.normal_texture),
        metallic_roughness_texture: slot(&doc.metallic_roughness_texture),
        occlusion_texture: slot(&doc.occlusion_texture),
        emissive_texture: slot(&doc.emissive_texture),
        ..MaterialAsset::new(material)
    });
    MaterialId(assets.materials.len() as u32 - 1)
}
