//! The scenes the command line renders: scene files (the shipped demo by default) and a single
//! model, auto-framed with a default sun.

use crate::CliError;
use coal_engine::frame::{FrameScene, MaterialAsset, MaterialId, MeshId, ModelSource};
use coal_engine::glam::{Quat, Vec3};
use coal_engine::scene::{Environment, Light, LightKind, Scene, Transform};
use coal_engine::scene_file::{load_scene_file, load_scene_str, LoadProgress};
use coal_engine::{Camera, MeshData};
use std::path::{Path, PathBuf};

/// A scene ready to update, extract and draw.
pub struct LoadedScene {
    /// Entities, assets and environment.
    pub scene: Scene,
    /// Used instead of the scene's camera when set (auto-framed models).
    pub camera: Option<Camera>,
    /// Problems that did not stop loading (missing textures, dropped triangles).
    pub warnings: Vec<String>,
    /// The Lua scripts driving the scene, when it was built by one (`--script`).
    pub scripts: Option<coal_lua::ScriptHost>,
    /// The input the scripts see this frame (the viewer fills it; headless frames have none).
    pub input: coal_lua::Input,
    /// The render settings the scene file keeps (`--set` keys and values).
    pub settings: std::collections::BTreeMap<String, String>,
}

impl LoadedScene {
    /// A scene with nothing in it (a placeholder while the real one is on another thread).
    pub fn empty() -> LoadedScene {
        LoadedScene::new(Scene::default(), None, Vec::new())
    }

    /// A scene with no scripts.
    pub fn new(scene: Scene, camera: Option<Camera>, warnings: Vec<String>) -> LoadedScene {
        LoadedScene {
            scene,
            camera,
            warnings,
            scripts: None,
            input: coal_lua::Input::default(),
            settings: Default::default(),
        }
    }

    /// Runs the scripts' `update(dt)` (reloading changed script files), then advances
    /// animations by `dt` seconds, applies every queued change and propagates transforms. A
    /// failing script is logged and stopped; the others and the frame go on.
    pub fn update(&mut self, dt: f32) {
        match self.scripts.as_mut() {
            Some(host) => {
                // Errors were logged by the host as they happened; warnings (a missing texture
                // a script asked for) are logged here.
                let _ = host.update(&mut self.scene, dt, &self.input);
                for w in host.take_warnings() {
                    tracing::warn!("{w}");
                }
            }
            None => {
                self.scene.update(dt);
            }
        }
    }

    /// The frame to draw at this aspect ratio.
    pub fn frame(&self, aspect: f32) -> FrameScene {
        let mut frame = self.scene.extract(aspect);
        if let Some(camera) = self.camera {
            frame.camera = camera;
        }
        frame
    }
}

/// The project's `assets/` folder: `COAL_ASSETS` if set, else the one in the source tree.
pub fn assets_dir() -> PathBuf {
    std::env::var_os("COAL_ASSETS").map(PathBuf::from).unwrap_or_else(|| {
        // This crate sits one folder below the workspace root; `parent` rather than `..` keeps
        // the paths printed and stored (recent files, scene paths) what they were.
        let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
        crate_dir.parent().unwrap_or(crate_dir).join("assets")
    })
}

/// The shipped demo scene file.
pub fn demo_scene_path() -> PathBuf {
    assets_dir().join("demo.scene.ron")
}

const FOV_Y: f32 = 0.8;

/// Loads a scene file and propagates its transforms.
/// Scripts the file attaches to entities run in the update loop.
pub fn scene_file(path: &Path, progress: &(dyn Fn(&LoadProgress) + Sync)) -> Result<LoadedScene, CliError> {
    let file = load_scene_file(path, progress).map_err(|e| CliError::Input(e.to_string()))?;
    let mut scene = file.scene;
    coal_lua::attach_scene_scripts(&mut scene, &file.scripts, &file.entities);
    let mut loaded = LoadedScene::new(scene, None, file.warnings);
    if !file.scripts.is_empty() {
        loaded.scripts = Some(coal_lua::ScriptHost::new(Default::default()));
    }
    loaded.settings = file.settings;
    loaded.update(0.0);
    Ok(loaded)
}

/// The built-in demo: Keenan Crane's Spot on a ground plane with boxes and four lights.
pub fn demo_scene() -> Result<LoadedScene, CliError> {
    scene_file(&demo_scene_path(), &|_| {})
}

/// The sun: from above, over the viewer's left shoulder, whichever way `view_dir` looks.
fn key_light_direction(view_dir: Vec3) -> Vec3 {
    let forward = Vec3::new(view_dir.x, 0.0, view_dir.z).normalize_or(Vec3::NEG_Z);
    let right = forward.cross(Vec3::Y);
    (forward * 0.5 + right * 0.6 - Vec3::Y).normalize()
}

/// A light entity's rotation that makes it shine along `direction` (lights shine along -Z).
fn aim(direction: Vec3) -> Transform {
    Transform { rotation: Quat::from_rotation_arc(Vec3::NEG_Z, direction.normalize()), ..Transform::IDENTITY }
}

/// One model (OBJ, or glTF by its `.gltf`/`.glb` extension), seen from its front-left and above
/// (from -Z: Spot and the tinyobjloader models face that way), lit by a default sun. A glTF's
/// nodes become entities under their parents; its own lights replace the sun and its first
/// camera the framing. A glTF is seen from its front (+Z), where glTF says assets face.
pub fn model_scene(path: &Path) -> Result<LoadedScene, CliError> {
    let absolute = std::env::current_dir().map(|d| d.join(path)).unwrap_or_else(|_| path.to_owned());
    if coal_engine::gltf::is_gltf_path(path) {
        return gltf_scene(path, &absolute);
    }
    // The model goes through the scene-file loader, so it gets the same parallel texture
    // loading, fallbacks and error messages as a scene file.
    let doc = format!(
        "(version: 1, entities: [(id: 0, render: Some((model: Obj({:?}))))])",
        absolute.to_string_lossy()
    );
    let (mut scene, warnings) =
        load_scene_str(&doc, path, Path::new("/"), &|_| {}).map_err(|e| CliError::Input(e.to_string()))?;
    spawn_default_sun(&mut scene, MODEL_VIEW_DIR);
    scene.update(0.0);
    let bounds = scene.extract(1.0).bounds();
    Ok(LoadedScene::new(scene, Some(Camera::framing(&bounds, FOV_Y, MODEL_VIEW_DIR)), warnings))
}

/// Where an auto-framed model is seen from.
const MODEL_VIEW_DIR: Vec3 = Vec3::new(0.5, -0.35, 1.0);

/// Where an auto-framed glTF is seen from: its front-right and above (glTF: "the front of an
/// asset faces +Z").
const GLTF_VIEW_DIR: Vec3 = Vec3::new(-0.5, -0.35, -1.0);

/// The sun of a model shown on its own, seen along `view_dir`: from above, over the viewer's
/// left shoulder.
fn spawn_default_sun(scene: &mut Scene, view_dir: Vec3) {
    scene.spawn_light(
        Light {
            kind: LightKind::Directional,
            color: Vec3::new(1.0, 0.96, 0.9),
            intensity: 3.0,
            ..Light::default()
        },
        aim(key_light_direction(view_dir)),
    );
}

/// A glTF file's node hierarchy as entities (see [`model_scene`]); `absolute` is its path as
/// the model's source, so a scene saved from it finds it again.
fn gltf_scene(path: &Path, absolute: &Path) -> Result<LoadedScene, CliError> {
    let model = coal_engine::load_gltf(path).map_err(|e| CliError::Input(e.to_string()))?;
    let warnings = model.warnings.clone();
    let has_lights = model.nodes.iter().any(|n| n.light.is_some());
    let has_camera = model.nodes.iter().any(|n| n.camera.is_some());
    // An empty scene document gives the scene-file defaults (ambient, background).
    let (mut scene, _) = load_scene_str("(version: 1, entities: [])", path, Path::new("/"), &|_| {})
        .map_err(|e| CliError::Input(e.to_string()))?;
    coal_engine::gltf::spawn_gltf(&mut scene, absolute, model);
    if !has_lights {
        spawn_default_sun(&mut scene, GLTF_VIEW_DIR);
    }
    scene.update(0.0);
    let camera = (!has_camera).then(|| Camera::framing(&scene.extract(1.0).bounds(), FOV_Y, GLTF_VIEW_DIR));
    Ok(LoadedScene::new(scene, camera, warnings))
}

/// One mesh with the default white material at the origin, framed along `view_dir`, lit by a
/// sun travelling along `light_dir` over a dim ambient and a black background: the scene of
/// lighting tests and start-up benchmarks.
pub fn single_mesh_scene(mesh: MeshData, view_dir: Vec3, light_dir: Vec3) -> LoadedScene {
    let mut scene = Scene {
        environment: Environment {
            sky_ambient: Vec3::splat(0.05),
            ground_ambient: Vec3::splat(0.05),
            background: Vec3::ZERO,
            skybox: None,
        },
        ..Scene::default()
    };
    let aabb = mesh.aabb;
    scene.assets.meshes.push(mesh.into());
    scene.assets.materials.push(MaterialAsset::default());
    let model = scene.assets.add_model("mesh", vec![(MeshId(0), MaterialId(0))], ModelSource::Generated);
    scene.spawn_model(model, Transform::IDENTITY);
    scene.spawn_light(
        Light { kind: LightKind::Directional, intensity: 3.0, ..Light::default() },
        aim(light_dir),
    );
    scene.update(0.0);
    LoadedScene::new(scene, Some(Camera::framing(&aabb, FOV_Y, view_dir)), Vec::new())
}

/// Builds a scene by running a Lua script (`coal render --script`): its top level builds the
/// scene, and the scripts it attaches to entities run each update.
pub fn script_scene(path: &Path) -> Result<LoadedScene, CliError> {
    let (scene, mut host) =
        coal_lua::build_scene_from_script(path).map_err(|e| CliError::Input(e.to_string()))?;
    let warnings = host.take_warnings();
    let mut loaded = LoadedScene::new(scene, None, warnings);
    loaded.scripts = Some(host);
    // Propagate the built transforms, as loading a scene file does (dt 0: nothing animates).
    loaded.update(0.0);
    Ok(loaded)
}

/// The render settings of a frame: the scene file's, with every setting the command line
/// changed from its default (`--set`) over them (and the three a scene never keeps,
/// `force_passes`, `grid` and `debug`, from the command line alone).
pub fn effective_settings(
    file: &std::collections::BTreeMap<String, String>,
    command_line: &coal_engine::settings::RenderSettings,
) -> coal_engine::settings::RenderSettings {
    let mut settings = coal_engine::settings::RenderSettings::default();
    for w in coal_engine::scene_file::apply_settings(&mut settings, file) {
        tracing::warn!("scene settings: {w}");
    }
    let overrides = coal_engine::scene_file::settings_map(command_line);
    let _ = coal_engine::scene_file::apply_settings(&mut settings, &overrides);
    settings.force_passes = command_line.force_passes;
    settings.grid = command_line.grid;
    settings.debug = command_line.debug;
    settings
}
