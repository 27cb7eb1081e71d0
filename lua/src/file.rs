//! One script file: its sandboxed state, the compiled current version, and the instances of it
//! the host runs (one per entity, or one for a scene script).
//!
//! The file is compiled once per version as a function of its environment (`local _ENV = ...`
//! is prepended on the first line, so line numbers stay the same), and each instance runs it
//! with its own globals table: that table is the instance's state, and it survives reloads.

use crate::api::handles::entity_value;
use crate::context::{FrameSlot, ScriptInfo};
use crate::error::{Phase, ScriptError};
use crate::limits::ScriptLimits;
use crate::plain::PlainValue;
use crate::sandbox::{new_sandbox, Sandbox};
use crate::staging::EntityMap;
use hecs::Entity;
use mlua::{Function, IntoLuaMulti, Table, Value};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::SystemTime;

/// What the file is to the host.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum FileKind {
    /// Builds the scene at its top level; one instance, bound to no entity.
    Scene,
    /// Attached to entities through [`crate::Script`] components.
    Entities,
}

/// What identifies a version of the file on disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Stamp {
    modified: Option<SystemTime>,
    len: u64,
}

fn stamp_of(path: &Path) -> std::io::Result<Stamp> {
    let meta = std::fs::metadata(path)?;
    Ok(Stamp { modified: meta.modified().ok(), len: meta.len() })
}

/// One run of the file for one entity (or for the scene).
struct Instance {
    entity: Option<Entity>,
    env: Table,
    /// The component path it was made for, compared by pointer first (cheap every frame).
    script: Option<Arc<Path>>,
    started: bool,
    /// Stopped by an error: it waits for the file to change.
    stopped: bool,
    /// The host's frame stamp when its component was last seen.
    seen: u64,
}

/// A script file and its instances.
pub(crate) struct ScriptFile {
    pub info: ScriptInfo,
    pub kind: FileKind,
    sandbox: Sandbox,
    chunk: Option<Function>,
    stamp: Option<Stamp>,
    /// The last change could not be read; reported once per change.
    missing: bool,
    instances: Vec<Instance>,
    by_entity: EntityMap<usize>,
    /// Where the next [`ScriptFile::touch`] looks first.
    cursor: usize,
    /// `envs[i]` is instance `i`'s globals while it runs, `false` while it is stopped or not
    /// started: what the Lua-side driver loops over.
    envs: Table,
}

/// Lua source made ready to compile as a function of its environment.
fn prepare(source: &str) -> String {
    let source = source.strip_prefix('\u{feff}').unwrap_or(source);
    // A shebang line is not Lua: comment it out, keeping the line count.
    let comment = if source.starts_with('#') { "--" } else { "" };
    format!("local _ENV = ...; {comment}{source}")
}

impl ScriptFile {
    /// Creates the state for the file at `path` and compiles it. A file that fails to load is
    /// still returned (with the error), so it is retried when it changes.
    pub fn open(
        path: PathBuf,
        chunk: String,
        kind: FileKind,
        limits: &ScriptLimits,
        slot: &Arc<FrameSlot>,
    ) -> Result<(ScriptFile, Option<ScriptError>), ScriptError> {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let info = ScriptInfo { path: path.clone(), dir, chunk };
        let sandbox = new_sandbox(limits, slot.clone(), info.clone())
            .map_err(|e| ScriptError::from_lua(path.clone(), &info.chunk, Phase::Load, &e, false))?;
        let envs = sandbox
            .lua
            .create_table()
            .map_err(|e| ScriptError::from_lua(path.clone(), &info.chunk, Phase::Load, &e, false))?;
        let mut file = ScriptFile {
            info,
            kind,
            sandbox,
            chunk: None,
            stamp: None,
            missing: false,
            instances: Vec::new(),
            by_entity: EntityMap::default(),
            cursor: 0,
            envs,
        };
        let error = file.load(Phase::Load).err();
        Ok((file, error))
    }

    fn error(&self, phase: Phase, error: &mlua::Error) -> ScriptError {
        ScriptError::from_lua(
            self.info.path.clone(),
            &self.info.chunk,
            phase,
            error,
            self.sandbox.budget.spent(),
        )
    }

    /// Reads and compiles the file; the current version is replaced only on success.
    fn load(&mut self, phase: Phase) -> Result<(), ScriptError> {
        let stamp = stamp_of(&self.info.path).ok();
        let source = std::fs::read_to_string(&self.info.path);
        self.stamp = stamp;
        // A file that cannot be read is reported here; polling stays quiet until it can be.
        self.missing = source.is_err();
        let source = source.map_err(|e| ScriptError::io(self.info.path.clone(), phase, &e))?;
        self.sandbox.budget.reset();
        let chunk = self
            .sandbox
            .lua
            .load(prepare(&source))
            .set_name(format!("@{}", self.info.chunk))
            .set_mode(mlua::ChunkMode::Text)
            .into_function()
            .map_err(|e| self.error(phase, &e))?;
        self.chunk = Some(chunk);
        Ok(())
    }

    /// One protected call with a fresh budget.
    fn call<R: mlua::FromLuaMulti>(
        &self,
        f: &Function,
        args: impl IntoLuaMulti,
        phase: Phase,
        entity: Option<Entity>,
    ) -> Result<R, ScriptError> {
        self.sandbox.budget.reset();
        f.call(args).map_err(|e| self.error(phase, &e).on(entity))
    }

    /// Calls the instance's global function `name` if it defines one.
    fn call_hook(&self, i: usize, name: &str, phase: Phase) -> Result<(), ScriptError> {
        let instance = &self.instances[i];
        let hook = instance.env.raw_get::<Value>(name).map_err(|e| self.error(phase, &e))?;
        match hook {
            Value::Nil => Ok(()),
            Value::Function(f) => self.call(&f, (), phase, instance.entity),
            other => Err(ScriptError {
                message: format!("'{name}' is a {}, not a function", other.type_name()),
                ..self.error(phase, &mlua::Error::runtime("")).on(instance.entity)
            }),
        }
    }

    /// Checks the file on disk; a changed file is recompiled and every instance re-runs it
    /// in its own globals (kept), then `on_reload()` if it defines one. A broken new version
    /// is reported and the previous one keeps running.
    pub fn poll(&mut self, errors: &mut Vec<ScriptError>) -> bool {
        let now = stamp_of(&self.info.path);
        match now {
            Ok(now) if Some(now) == self.stamp => return false,
            Err(e) => {
                if !self.missing {
                    self.missing = true;
                    errors.push(ScriptError::io(self.info.path.clone(), Phase::Reload, &e));
                }
                return false;
            }
            Ok(_) => self.missing = false,
        }
        if let Err(e) = self.load(Phase::Reload) {
            errors.push(e);
            return false;
        }
        tracing::info!(target: "coal_lua", script = %self.info.chunk, "reloaded");
        if self.kind == FileKind::Entities {
            for i in 0..self.instances.len() {
                if !self.instances[i].started {
                    // Not run yet: it starts with the new version, like any new instance.
                    self.instances[i].stopped = false;
                    continue;
                }
                let result = self
                    .run_top_level(i, Phase::Reload)
                    .and_then(|()| self.call_hook(i, "on_reload", Phase::Reload));
                self.set_running(i, result.is_ok());
                errors.extend(result.err());
            }
        }
        true
    }

    /// Re-runs a scene script's top level (the host replays its spawns, see `SpawnLog`).
    pub fn rerun_scene(&mut self) -> Result<(), ScriptError> {
        let result =
            self.run_top_level(0, Phase::Reload).and_then(|()| self.call_hook(0, "on_reload", Phase::Reload));
        self.set_running(0, result.is_ok());
        result
    }

    fn run_top_level(&self, i: usize, phase: Phase) -> Result<(), ScriptError> {
        let chunk = self.chunk.as_ref().expect("run_top_level needs a compiled version");
        let instance = &self.instances[i];
        self.call(chunk, instance.env.clone(), phase, instance.entity)
    }

    fn set_running(&mut self, i: usize, running: bool) {
        let instance = &mut self.instances[i];
        instance.stopped = !running;
        let env = if running { Value::Table(instance.env.clone()) } else { Value::Boolean(false) };
        // Cannot fail: a raw set of an array slot that exists, or of the next one.
        let _ = self.envs.raw_set(i + 1, env);
    }

    /// Starts a pass of [`ScriptFile::touch`] over the world's script components.
    pub fn begin_sync(&mut self) {
        self.cursor = 0;
    }

    /// Marks `entity`'s instance seen this frame, adding one if it has none.
    pub fn touch(
        &mut self,
        entity: Entity,
        script: &Arc<Path>,
        params: &PlainValue,
        stamp: u64,
    ) -> Result<(), ScriptError> {
        // Instances were added in query order, and the world's order rarely changes between
        // frames: the next instance is almost always the one, which saves the map lookup.
        let next = self.instances.get(self.cursor).filter(|i| i.entity == Some(entity)).map(|_| self.cursor);
        if let Some(i) = next.or_else(|| self.by_entity.get(&entity).copied()) {
            self.cursor = i + 1;
            let instance = &mut self.instances[i];
            instance.seen = stamp;
            if !instance.script.as_ref().is_some_and(|s| Arc::ptr_eq(s, script)) {
                instance.script = Some(script.clone());
            }
            return Ok(());
        }
        let lua = &self.sandbox.lua;
        let env = (|| {
            let handle = entity_value(entity);
            let params = params.to_lua(lua)?;
            self.sandbox.budget.reset();
            self.sandbox.new_env.call::<Table>((handle, params))
        })()
        .map_err(|e| self.error(Phase::Start, &e).on(Some(entity)))?;
        self.add_instance(Some(entity), env, Some(script.clone()), stamp);
        self.cursor = self.instances.len();
        Ok(())
    }

    fn add_instance(&mut self, entity: Option<Entity>, env: Table, script: Option<Arc<Path>>, seen: u64) {
        let i = self.instances.len();
        self.instances.push(Instance { entity, env, script, started: false, stopped: false, seen });
        if let Some(e) = entity {
            self.by_entity.insert(e, i);
        }
        let _ = self.envs.raw_set(i + 1, false);
    }

    /// Drops the instances whose entity or component was not seen this frame.
    pub fn sweep(&mut self, stamp: u64) {
        let mut i = 0;
        while i < self.instances.len() {
            if self.instances[i].seen == stamp || self.kind == FileKind::Scene {
                i += 1;
                continue;
            }
            let last = self.instances.len() - 1;
            let gone = self.instances.swap_remove(i);
            if let Some(e) = gone.entity {
                self.by_entity.remove(&e);
            }
            if i != last {
                if let Some(e) = self.instances[i].entity {
                    self.by_entity.insert(e, i);
                }
                let moved: Value = self.envs.raw_get(last + 1).unwrap_or(Value::Boolean(false));
                let _ = self.envs.raw_set(i + 1, moved);
            }
            let _ = self.envs.raw_set(last + 1, Value::Nil);
        }
    }

    /// Runs a scene script's top level and `start()`: it builds the scene.
    pub fn build(&mut self) -> Result<(), ScriptError> {
        if self.chunk.is_none() {
            return Err(self.error(Phase::Build, &mlua::Error::runtime("the script did not load")));
        }
        let env = self
            .sandbox
            .new_env
            .call::<Table>((Value::Nil, Value::Nil))
            .map_err(|e| self.error(Phase::Build, &e))?;
        self.add_instance(None, env, None, 0);
        self.run_top_level(0, Phase::Build)?;
        self.call_hook(0, "start", Phase::Build)?;
        self.instances[0].started = true;
        self.set_running(0, true);
        Ok(())
    }

    /// Starts new instances (top level, then `start()`), then runs every running instance's
    /// `update(dt)` in one driver call; a failing instance is stopped and the rest go on.
    pub fn run(&mut self, dt: f32, errors: &mut Vec<ScriptError>) {
        if self.chunk.is_some() {
            for i in 0..self.instances.len() {
                let instance = &self.instances[i];
                if instance.started || instance.stopped {
                    continue;
                }
                let result = self
                    .run_top_level(i, Phase::Start)
                    .and_then(|()| self.call_hook(i, "start", Phase::Start));
                self.instances[i].started = true;
                self.set_running(i, result.is_ok());
                errors.extend(result.err());
            }
        }
        let last = self.instances.len();
        let mut first = 1;
        while first <= last {
            self.sandbox.budget.reset();
            let result = self.sandbox.driver.call::<()>((self.envs.clone(), first, last, dt));
            let Err(e) = result else { break };
            let failed = self.sandbox.calls.raw_get::<usize>(1).unwrap_or(0);
            let _ = self.sandbox.calls.raw_set(1, 0);
            if failed == 0 || failed > last {
                // Not inside an instance: the driver itself failed (out of memory).
                errors.push(self.error(Phase::Update, &e));
                break;
            }
            let i = failed - 1;
            errors.push(self.error(Phase::Update, &e).on(self.instances[i].entity));
            self.set_running(i, false);
            first = failed + 1;
        }
    }

    /// Instances of this file.
    pub fn instance_count(&self) -> usize {
        self.instances.len()
    }

    /// Bytes the state uses.
    pub fn used_memory(&self) -> usize {
        self.sandbox.lua.used_memory()
    }
}
