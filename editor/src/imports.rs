//! Model files dropped on the viewport or opened: each is read on a thread of its own (parsed,
//! its textures decoded on the editor's decode pool, [`in_decode_pool`]), so the editor keeps
//! drawing meanwhile, and lands in
//! the scene as one undo step once read. Its textures then reach the device over the next
//! frames (the renderer's upload budget), their materials showing placeholders until then.

use coal_engine::frame::{ModelId, SceneAssets};
use coal_engine::scene::Scene;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::OnceLock;

/// Runs `load` on the threads that decode what the editor loads (model and scene files): a
/// rayon pool of their own, one thread fewer than the cores (at least one). On rayon's global
/// pool a frame's own parallel work (scene extraction, display lists) queued behind the
/// decodes: a dropped 120-texture model held one frame for 0.9 s. Runs `load` here if the pool
/// could not be started.
pub fn in_decode_pool<R: Send>(load: impl FnOnce() -> R + Send) -> R {
    static POOL: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();
    let pool = POOL.get_or_init(|| {
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        let builder = rayon::ThreadPoolBuilder::new().num_threads(cores.saturating_sub(1).max(1));
        builder.thread_name(|i| format!("editor decode {i}")).build().ok()
    });
    match pool {
        Some(pool) => pool.install(load),
        None => load(),
    }
}

/// What a model file's thread read.
pub enum Loaded {
    /// A glTF file's node hierarchy spawned into a scene of its own, and the file's warnings.
    Gltf(Box<Scene>, Vec<String>),
    /// An OBJ and its textures in assets of their own, the model's id there, and the file's
    /// load warnings.
    Obj(SceneAssets, ModelId, Vec<String>),
}

/// A model file being read.
pub struct Import {
    /// The file.
    pub path: PathBuf,
    /// Where in the viewport it was dropped (`None`: opened, placed where the file says).
    pub at: Option<egui::Pos2>,
    result: Receiver<Result<Loaded, String>>,
}

impl Import {
    /// Starts reading `path` (glTF or OBJ, by extension) on a thread.
    pub fn start(path: &Path, at: Option<egui::Pos2>) -> Import {
        let (tx, rx) = std::sync::mpsc::channel();
        let file = path.to_path_buf();
        let spawned = std::thread::Builder::new().name("model import".into()).spawn(move || {
            let loaded = in_decode_pool(|| {
                if coal_engine::gltf::is_gltf_path(&file) {
                    read_gltf(&file).map(|(scene, warnings)| Loaded::Gltf(Box::new(scene), warnings))
                } else {
                    read_obj(&file).map(|(assets, model, warnings)| Loaded::Obj(assets, model, warnings))
                }
            });
            let _ = tx.send(loaded);
        });
        if let Err(e) = spawned {
            // The receiver then reports the thread as stopped, naming the file.
            tracing::error!("{}: cannot start the import thread: {e}", path.display());
        }
        Import { path: path.to_path_buf(), at, result: rx }
    }

    /// The file's contents once read, or why not.
    pub fn poll(&mut self) -> Option<Result<Loaded, String>> {
        match self.result.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                Some(Err(format!("{}: the import thread stopped", self.path.display())))
            }
        }
    }

    /// The file's name, for the status bar.
    pub fn name(&self) -> String {
        self.path.file_name().map_or_else(|| self.path.display().to_string(), |n| n.to_string_lossy().into())
    }
}

/// A glTF file's node hierarchy in a scene of its own (its models name the file, so a save
/// refers to it), with its world transforms worked out; and the file's load warnings.
pub fn read_gltf(path: &Path) -> Result<(Scene, Vec<String>), String> {
    let model = coal_engine::load_gltf(path).map_err(|e| e.to_string())?;
    let warnings = model.warnings.clone();
    let mut scene = Scene::default();
    coal_engine::gltf::spawn_gltf(&mut scene, path, model);
    scene.propagate_transforms();
    Ok((scene, warnings))
}

/// An OBJ with its textures (decoded in parallel) in assets of their own, and its load
/// warnings. A texture that does not load is left out, with a warning.
pub fn read_obj(path: &Path) -> Result<(SceneAssets, ModelId, Vec<String>), String> {
    let model = coal_engine::load_obj(path).map_err(|e| e.to_string())?;
    let mut warnings = model.warnings.clone();
    let requests: Vec<_> = model.texture_requests().into_iter().collect();
    let decoded: std::collections::HashMap<_, _> =
        requests.iter().cloned().zip(coal_engine::texture::load_textures_parallel(&requests)).collect();
    let mut assets = SceneAssets::default();
    let mut added = std::collections::HashMap::new();
    let id = assets.add_obj(path, model, &mut |assets, p, space| {
        let key = (p.to_path_buf(), space);
        *added.entry(key.clone()).or_insert_with(|| match decoded.get(&key) {
            Some(Ok(t)) => {
                assets.textures.push(t.clone().into());
                Some(assets.textures.len() - 1)
            }
            Some(Err(e)) => {
                warnings.push(format!("{e} (drawn without it)"));
                None
            }
            None => None,
        })
    });
    Ok((assets, id, warnings))
}
