//! The script host: builds scenes from scene scripts, runs every attached script each frame,
//! reloads changed files, and reports what failed.

use crate::context::{Frame, FrameSlot, HostState};
use crate::error::ScriptError;
use crate::file::{FileKind, ScriptFile};
use crate::input::Input;
use crate::limits::ScriptLimits;
pub use crate::script::Script;
use crate::script_log::SpawnLog;
pub use crate::script_log::{LogLevel, LogLine};
use coal_engine::scene::commands::{SceneCommands, UpdateReport};
use coal_engine::scene::Scene;
use hecs::Entity;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What one [`ScriptHost::update`] did.
#[derive(Debug, Default)]
pub struct ScriptUpdate {
    /// Every script error of this frame (already logged); each failing script was stopped.
    pub errors: Vec<ScriptError>,
    /// The scene update that applied the scripts' edits.
    pub report: UpdateReport,
    /// Scripts added models or materials: a renderer must upload the scene's assets again.
    pub assets_changed: bool,
}

/// Runs a scene's scripts. Each script file gets its own sandboxed Lua state; see the crate
/// docs for what scripts may do.
pub struct ScriptHost {
    limits: ScriptLimits,
    slot: Arc<FrameSlot>,
    state: HostState,
    scene_script: Option<ScriptFile>,
    /// The entities the scene script's top level spawned, with their names.
    scene_spawns: Vec<(Entity, Option<String>)>,
    files: Vec<ScriptFile>,
    by_path: HashMap<Arc<Path>, usize>,
    /// Folder that chunk names are relative to (the scene script's).
    root: Option<PathBuf>,
    stamp: u64,
}

impl Default for ScriptHost {
    fn default() -> Self {
        ScriptHost::new(ScriptLimits::default())
    }
}

/// Builds a scene from a scene script (its top level spawns the entities) with the default
/// limits; the host then runs the scene's scripts each frame.
pub fn build_scene_from_script(path: &Path) -> Result<(Scene, ScriptHost), ScriptError> {
    build_scene_from_script_with(path, ScriptLimits::default())
}

/// [`build_scene_from_script`] with other limits.
pub fn build_scene_from_script_with(
    path: &Path,
    limits: ScriptLimits,
) -> Result<(Scene, ScriptHost), ScriptError> {
    let mut scene = Scene::default();
    let mut host = ScriptHost::new(limits);
    host.run_scene_script(&mut scene, path)?;
    Ok((scene, host))
}

impl ScriptHost {
    /// A host with no scripts yet.
    pub fn new(limits: ScriptLimits) -> ScriptHost {
        ScriptHost {
            limits,
            slot: Arc::new(FrameSlot::default()),
            state: HostState::default(),
            scene_script: None,
            scene_spawns: Vec::new(),
            files: Vec::new(),
            by_path: HashMap::new(),
            root: None,
            stamp: 0,
        }
    }

    /// The limits every script state runs under.
    pub fn limits(&self) -> &ScriptLimits {
        &self.limits
    }

    /// Runs the scene script at `path` on `scene`: its top level and `start()` build the scene,
    /// its `update(dt)` (if any) then runs every frame before the entity scripts. The edits are
    /// applied and transforms propagated before this returns. On an error nothing it spawned
    /// is kept.
    pub fn run_scene_script(&mut self, scene: &mut Scene, path: &Path) -> Result<(), ScriptError> {
        let path = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
        self.root = path.parent().map(Path::to_path_buf);
        let chunk = chunk_name(self.root.as_deref(), &path);
        let (mut file, error) = ScriptFile::open(path, chunk, FileKind::Scene, &self.limits, &self.slot)?;
        if let Some(error) = error {
            error.log();
            return Err(error);
        }
        let ScriptHost { slot, state, .. } = self;
        state.spawn_log = Some(SpawnLog::default());
        let Scene { world, assets, environment } = scene;
        let mut frame = Frame { world, assets, environment, state };
        let result = slot.enter(&mut frame, || file.build());
        let log = self.state.spawn_log.take().unwrap_or_default();
        if let Err(error) = result {
            self.state.staging.discard(&self.state.commands);
            self.state.commands.apply(&mut scene.world);
            error.log();
            return Err(error);
        }
        self.scene_spawns = log.spawned;
        self.state.staging.flush(&self.state.commands);
        scene.update_with(0.0, &self.state.commands, |_, _| {});
        self.state.assets_changed = false;
        self.scene_script = Some(file);
        Ok(())
    }

    /// Runs this frame's scripts: reloads changed files, starts new script components, then
    /// the scene script's and every entity script's `update(dt)`. Their edits are queued in
    /// [`ScriptHost::commands`], not applied: pass that to [`Scene::update_with`] (as
    /// [`ScriptHost::update`] does) so they land at the end of the update.
    pub fn run_scripts(&mut self, scene: &mut Scene, dt: f32, input: &Input) -> Vec<ScriptError> {
        let mut errors = Vec::new();
        let ScriptHost { limits, slot, state, scene_script, scene_spawns, files, by_path, root, stamp } =
            self;
        *stamp += 1;
        let dt = if dt.is_finite() { dt } else { 0.0 };
        state.clock.dt = dt;
        state.clock.elapsed += dt as f64;
        state.clock.frame += 1;
        state.input.clone_from(input);
        let world: &hecs::World = &scene.world;
        let Scene { assets, environment, .. } = scene;
        let mut frame = Frame { world, assets, environment, state };
        let stamp = *stamp;
        slot.enter(&mut frame, || {
            if let Some(file) = scene_script.as_mut() {
                if file.poll(&mut errors) {
                    let previous = std::mem::take(scene_spawns);
                    *scene_spawns = rerun_scene(slot, file, previous, &mut errors);
                }
            }
            for file in files.iter_mut() {
                file.poll(&mut errors);
            }
            sync(world, files, by_path, limits, slot, root.as_deref(), stamp, &mut errors);
            if let Some(file) = scene_script.as_mut() {
                file.run(dt, &mut errors);
            }
            for file in files.iter_mut() {
                file.run(dt, &mut errors);
            }
        });
        self.state.staging.flush(&self.state.commands);
        for error in &errors {
            error.log();
        }
        errors
    }

    /// The queue the scripts' edits wait in until the end of the update.
    pub fn commands(&self) -> &SceneCommands {
        &self.state.commands
    }

    /// One frame: [`ScriptHost::run_scripts`], then [`Scene::update_with`] (TRS animation, the
    /// scripts' edits, transform propagation).
    pub fn update(&mut self, scene: &mut Scene, dt: f32, input: &Input) -> ScriptUpdate {
        let errors = self.run_scripts(scene, dt, input);
        let report = scene.update_with(dt, &self.state.commands, |_, _| {});
        ScriptUpdate { errors, report, assets_changed: std::mem::take(&mut self.state.assets_changed) }
    }

    /// The lines scripts logged since the last call (at most 1000 are kept between calls).
    pub fn take_log(&mut self) -> Vec<LogLine> {
        std::mem::take(&mut self.state.log)
    }

    /// Problems scripts ran into that stopped nothing (a missing texture), since the last call.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.state.warnings)
    }

    /// Script instances running or waiting to start, over all files (a scene script counts one).
    pub fn instance_count(&self) -> usize {
        self.files.iter().chain(&self.scene_script).map(ScriptFile::instance_count).sum()
    }

    /// Bytes used by all script states together.
    pub fn used_memory(&self) -> usize {
        self.files.iter().chain(&self.scene_script).map(ScriptFile::used_memory).sum()
    }
}

/// Re-runs a changed scene script's top level onto the entities its previous run spawned (see
/// [`SpawnLog`]), despawning the ones it no longer spawns.
fn rerun_scene(
    slot: &FrameSlot,
    file: &mut ScriptFile,
    previous: Vec<(Entity, Option<String>)>,
    errors: &mut Vec<ScriptError>,
) -> Vec<(Entity, Option<String>)> {
    let previous = previous.into_iter().map(|(e, n)| (e, n, false)).collect();
    let _ = slot.with(|f| {
        f.state.spawn_log = Some(SpawnLog { previous, spawned: Vec::new() });
        Ok(())
    });
    let result = file.rerun_scene();
    let mut spawned = Vec::new();
    let _ = slot.with(|f| {
        let log = f.state.spawn_log.take().unwrap_or_default();
        spawned = log.spawned;
        for (e, name, used) in log.previous {
            if used {
                continue;
            }
            if result.is_ok() {
                if f.state.staging.alive(f.world, e) {
                    f.state.staging.despawn(e);
                }
            } else {
                // A run that failed halfway keeps what it did not get to.
                spawned.push((e, name));
            }
        }
        Ok(())
    });
    errors.extend(result.err());
    spawned
}

/// `by_path` value of a path whose state could not be made.
const NO_FILE: usize = usize::MAX;

/// Matches the world's script components with instances: new components get an instance (and
/// a state for a file seen for the first time), instances whose component is gone are dropped.
#[allow(clippy::too_many_arguments)]
fn sync(
    world: &hecs::World,
    files: &mut Vec<ScriptFile>,
    by_path: &mut HashMap<Arc<Path>, usize>,
    limits: &ScriptLimits,
    slot: &Arc<FrameSlot>,
    root: Option<&Path>,
    stamp: u64,
    errors: &mut Vec<ScriptError>,
) {
    for file in files.iter_mut() {
        file.begin_sync();
    }
    let mut query = world.query::<&Script>();
    // Most entities of a frame share a component path (one Arc): skip the map lookup for them.
    let mut last: Option<(Arc<Path>, usize)> = None;
    for (entity, script) in query.iter() {
        let index = match &last {
            Some((path, i)) if Arc::ptr_eq(path, &script.path) => *i,
            _ => match by_path.get(&script.path) {
                Some(&NO_FILE) => continue,
                Some(&i) => i,
                None => match open_entity_file(files, by_path, &script.path, limits, slot, root, errors) {
                    Some(i) => i,
                    None => continue,
                },
            },
        };
        last = Some((script.path.clone(), index));
        if let Err(e) = files[index].touch(entity, &script.path, &script.params, stamp) {
            errors.push(e);
        }
    }
    for file in files.iter_mut() {
        file.sweep(stamp);
    }
}

/// The file for a script path seen for the first time: the same state as another path to the
/// same file, or a new one.
fn open_entity_file(
    files: &mut Vec<ScriptFile>,
    by_path: &mut HashMap<Arc<Path>, usize>,
    path: &Arc<Path>,
    limits: &ScriptLimits,
    slot: &Arc<FrameSlot>,
    root: Option<&Path>,
    errors: &mut Vec<ScriptError>,
) -> Option<usize> {
    let canonical: Arc<Path> = std::fs::canonicalize(path).map_or_else(|_| path.clone(), Arc::from);
    if let Some(&i) = by_path.get(&canonical) {
        by_path.insert(path.clone(), i);
        return Some(i);
    }
    let chunk = chunk_name(root, &canonical);
    match ScriptFile::open(canonical.to_path_buf(), chunk, FileKind::Entities, limits, slot) {
        Ok((file, error)) => {
            errors.extend(error);
            files.push(file);
            let i = files.len() - 1;
            by_path.insert(canonical, i);
            by_path.insert(path.clone(), i);
            Some(i)
        }
        Err(e) => {
            // The state itself could not be made (a memory limit too small for the API):
            // remembered, so it is reported once rather than every frame.
            errors.push(e);
            by_path.insert(path.clone(), NO_FILE);
            None
        }
    }
}

/// The name Lua gives `path` in messages: relative to the scene script's folder where
/// possible, and short (Lua cuts longer names, which would hide the line number).
fn chunk_name(root: Option<&Path>, path: &Path) -> String {
    let relative = root.and_then(|r| path.strip_prefix(r).ok()).unwrap_or(path);
    let name = relative.to_string_lossy().into_owned();
    if name.len() <= 48 {
        name
    } else {
        path.file_name().map_or(name, |n| n.to_string_lossy().into_owned())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_host_can_move_to_the_update_thread() {
        fn send<T: Send + 'static>() {}
        send::<super::ScriptHost>();
        send::<super::Script>();
    }
}
