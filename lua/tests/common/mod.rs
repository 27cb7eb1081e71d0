//! Helpers shared by the script tests: scratch folders for script files and shorthands for
//! building a scene from a script.

#![allow(dead_code)]

use coal_engine::scene::Scene;
use coal_lua::{build_scene_from_script_with, Input, ScriptError, ScriptHost, ScriptLimits, ScriptUpdate};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, SystemTime};

/// A folder of script files, removed when dropped.
pub struct Scripts {
    pub dir: PathBuf,
}

impl Scripts {
    pub fn new(test: &str) -> Scripts {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("coal-lua-{test}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch folder");
        Scripts { dir }
    }

    /// Writes `name` with `source`.
    pub fn write(&self, name: &str, source: &str) -> PathBuf {
        let path = self.dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).expect("script folder");
        }
        std::fs::write(&path, source).expect("script file");
        path
    }

    /// Rewrites `name` and moves its modification time forward, so the change is seen however
    /// coarse the file system's clock is (the tests must not depend on timing).
    pub fn change(&self, name: &str, source: &str) -> PathBuf {
        let path = self.write(name, source);
        let file = std::fs::File::options().write(true).open(&path).expect("script file");
        static BUMP: AtomicUsize = AtomicUsize::new(1);
        let later = SystemTime::now() + Duration::from_secs(10 * BUMP.fetch_add(1, Ordering::Relaxed) as u64);
        file.set_modified(later).expect("set the modification time");
        path
    }
}

impl Drop for Scripts {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Limits for tests: the instruction budget only, so nothing depends on how fast the machine is.
pub fn limits() -> ScriptLimits {
    ScriptLimits { time_per_call: None, ..ScriptLimits::default() }
}

/// Builds a scene from a scene script with `source`.
pub fn build(scripts: &Scripts, source: &str) -> Result<(Scene, ScriptHost), ScriptError> {
    let path = scripts.write("scene.lua", source);
    build_scene_from_script_with(&path, limits())
}

/// Builds a scene and expects success.
pub fn build_ok(scripts: &Scripts, source: &str) -> (Scene, ScriptHost) {
    match build(scripts, source) {
        Ok(built) => built,
        Err(e) => panic!("the scene script failed: {e}\n{}", e.traceback),
    }
}

/// One frame of 1/60 s with no input.
pub fn frame(scene: &mut Scene, host: &mut ScriptHost) -> ScriptUpdate {
    host.update(scene, 1.0 / 60.0, &Input::default())
}

/// One frame that must have no script errors.
pub fn frame_ok(scene: &mut Scene, host: &mut ScriptHost) -> ScriptUpdate {
    let update = frame(scene, host);
    if let Some(e) = update.errors.first() {
        panic!("script error: {e}\n{}", e.traceback);
    }
    update
}

/// The messages a host's scripts logged.
pub fn log(host: &mut ScriptHost) -> Vec<String> {
    host.take_log().into_iter().map(|l| l.message).collect()
}

/// The entity named `name`.
pub fn named(scene: &Scene, name: &str) -> hecs::Entity {
    let mut query = scene.world.query::<&coal_engine::scene::Name>();
    let found = query.iter().find(|(_, n)| n.0 == name).map(|(e, _)| e);
    found.unwrap_or_else(|| panic!("no entity named {name}"))
}

/// The path as the host reports it (canonical).
pub fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned())
}
