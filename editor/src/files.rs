//! Files the editor keeps: where its settings live, recent scenes, the autosave recovery file,
//! and scene loading on a background thread with progress.

use crate::document::Document;
use coal_engine::scene_file::{
    load_scene_file, load_scene_source, LoadProgress, LoadedScene, SceneFileError,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::Arc;

/// The editor's settings folder: `COAL_CONFIG_DIR`, else `$XDG_CONFIG_HOME/coal`, else
/// `~/.config/coal`.
pub fn config_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("COAL_CONFIG_DIR").filter(|d| !d.is_empty()) {
        return PathBuf::from(dir);
    }
    if let Some(dir) = std::env::var_os("XDG_CONFIG_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(dir).join("coal");
    }
    std::env::var_os("HOME").map_or_else(|| PathBuf::from(".coal"), |h| PathBuf::from(h).join(".config/coal"))
}

/// Where the editor keeps what it writes on its own (the autosave recovery file):
/// `COAL_DATA_DIR`, else `$XDG_DATA_HOME/coal`, else `~/.local/share/coal`.
pub fn data_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("COAL_DATA_DIR").filter(|d| !d.is_empty()) {
        return PathBuf::from(dir);
    }
    if let Some(dir) = std::env::var_os("XDG_DATA_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(dir).join("coal");
    }
    std::env::var_os("HOME")
        .map_or_else(|| PathBuf::from(".coal"), |h| PathBuf::from(h).join(".local/share/coal"))
}

/// The project's shipped assets folder (the demo scene's), which the editor never writes.
pub fn shipped_assets_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

/// Whether the editor must open `path` as a template instead of editing it: a file among the
/// project's shipped assets, a read-only file, or one in a folder it cannot write to.
pub fn opens_as_template(path: &Path) -> bool {
    let canonical = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    if canonical(path).starts_with(canonical(&shipped_assets_dir())) {
        return true;
    }
    let read_only = |p: &Path| std::fs::metadata(p).is_ok_and(|m| m.permissions().readonly());
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    read_only(path) || read_only(dir)
}

/// Where Save As proposes to write a template's copy: the working folder unless that is
/// itself read-only or shipped, else the data folder.
pub fn template_save_path(template: &Path) -> PathBuf {
    let name = template.file_name().map_or_else(|| "untitled.scene.ron".into(), |n| n.to_os_string());
    let cwd = std::env::current_dir().unwrap_or_default();
    let candidate = cwd.join(&name);
    if opens_as_template(&candidate) {
        data_dir().join(name)
    } else {
        candidate
    }
}

/// `PREFIX-<unix seconds>.EXT` in the working directory.
pub fn timestamped(prefix: &str, ext: &str) -> PathBuf {
    let secs =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_millis());
    PathBuf::from(format!("{prefix}-{secs}.{ext}"))
}

/// Scene files (`*.scene.ron`) under `root`, two folders deep, sorted.
pub fn scene_files(root: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> =
        walk(root, 2).into_iter().filter(|p| p.to_string_lossy().ends_with(".scene.ron")).collect();
    out.sort();
    out
}

/// Files under `root` up to `depth` folders deep (hidden ones skipped), sorted.
pub fn walk(root: &Path, depth: usize) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(root) else { return out };
    let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.')) {
            continue;
        }
        if p.is_dir() {
            if depth > 0 {
                out.extend(walk(&p, depth - 1));
            }
        } else {
            out.push(p);
        }
    }
    out
}

/// Recently opened or saved scenes, newest first, kept in the config folder.
#[derive(Clone, Debug, Default)]
pub struct Recent {
    /// The paths.
    pub paths: Vec<PathBuf>,
    /// Where the list is saved (None: not saved, as in tests).
    pub file: Option<PathBuf>,
}

impl Recent {
    /// The list saved in `file` (empty when there is none).
    pub fn load(file: PathBuf) -> Recent {
        let paths = std::fs::read_to_string(&file)
            .map(|s| s.lines().filter(|l| !l.is_empty()).map(PathBuf::from).collect())
            .unwrap_or_default();
        Recent { paths, file: Some(file) }
    }

    /// Puts `path` first (at most 10 kept) and saves the list.
    pub fn add(&mut self, path: &Path) {
        let path = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        self.paths.retain(|p| *p != path);
        self.paths.insert(0, path);
        self.paths.truncate(10);
        if let Some(file) = &self.file {
            let text: String = self.paths.iter().map(|p| format!("{}\n", p.display())).collect();
            let _ = write_atomic(file, text.as_bytes());
        }
    }
}

/// Writes `bytes` to a temporary file beside `path`, flushes it to disk and renames it over
/// `path` (creating the folder first): a kill at any moment leaves the old file or the new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    coal_engine::scene_file::write_file_atomic(path, bytes, false)
}

/// The recovery file's header: the folder its asset paths are relative to and the scene file
/// it is a copy of, as RON comments, so that the file is one atomic write.
const BASE_LINE: &str = "// coal recovery base: ";
const FILE_LINE: &str = "// coal recovery of: ";

/// Writes the document to the recovery file (asset paths relative to its scene's folder),
/// with its scripts and the editor's render settings.
pub fn write_recovery(
    recovery: &Path,
    doc: &Document,
    settings: &coal_engine::settings::RenderSettings,
) -> Result<(), String> {
    let original = doc.path.as_ref().or(doc.template.as_ref());
    let base = original
        .and_then(|p| p.parent())
        .filter(|d| !d.as_os_str().is_empty())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| std::env::current_dir().unwrap_or_default());
    let script = |e: hecs::Entity, id: &dyn Fn(hecs::Entity) -> Option<u32>| {
        coal_lua::script_attachment(&doc.scene, e, id)
    };
    let extras = coal_engine::scene_file::SaveExtras { settings: Some(settings), script: &script };
    let text = coal_engine::scene_file::scene_file_text(&doc.scene, &base, None, &extras)?;
    let header = format!(
        "{BASE_LINE}{}\n{FILE_LINE}{}\n",
        base.display(),
        doc.path.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
    );
    write_atomic(recovery, (header + &text).as_bytes()).map_err(|e| format!("{}: {e}", recovery.display()))
}

/// Loads a recovery file as an unsaved document of the scene it was a copy of, with its
/// scripts attached; also returns the scene's render settings.
pub fn read_recovery(
    recovery: &Path,
) -> Result<(Document, std::collections::BTreeMap<String, String>), String> {
    let restored = read_recovery_copy(recovery)?;
    let _ = std::fs::remove_file(recovery);
    Ok(restored)
}

/// [`read_recovery`] leaving the file where it is.
pub fn read_recovery_copy(
    recovery: &Path,
) -> Result<(Document, std::collections::BTreeMap<String, String>), String> {
    let text = std::fs::read_to_string(recovery).map_err(|e| format!("{}: {e}", recovery.display()))?;
    let header = |prefix: &str| {
        text.lines().take(2).find_map(|l| l.strip_prefix(prefix)).filter(|l| !l.is_empty()).map(PathBuf::from)
    };
    let base = header(BASE_LINE).unwrap_or_else(|| PathBuf::from("."));
    let original = header(FILE_LINE);
    let loaded = load_scene_source(text.clone(), recovery, &base, &|_| {})
        .map_err(|e| format!("cannot restore: {e}"))?;
    let settings = loaded.settings.clone();
    let mut doc = document_of(loaded, original);
    // The recovery file's text is not the original file's: the next save writes it anew.
    doc.source = None;
    doc.mark_unsaved();
    Ok((doc, settings))
}

/// A document for a loaded scene file: transforms propagated, scripts attached.
pub fn document_of(loaded: LoadedScene, path: Option<PathBuf>) -> Document {
    let LoadedScene { mut scene, source, scripts, entities, .. } = loaded;
    coal_lua::attach_scene_scripts(&mut scene, &scripts, &entities);
    scene.propagate_transforms();
    let mut doc = Document::new(scene, path);
    doc.source = Some(source);
    doc
}

/// Removes the recovery file (a clean exit).
pub fn remove_recovery(recovery: &Path) {
    let _ = std::fs::remove_file(recovery);
}

type LoadResult = Result<LoadedScene, SceneFileError>;

/// A scene file loading on its own thread.
pub struct Loading {
    /// The file.
    pub path: PathBuf,
    done: Arc<AtomicU64>,
    total: Arc<AtomicU64>,
    result: Receiver<LoadResult>,
}

impl Loading {
    /// Starts loading `path`.
    pub fn start(path: PathBuf) -> Loading {
        let (tx, rx) = std::sync::mpsc::channel();
        let done = Arc::new(AtomicU64::new(0));
        let total = Arc::new(AtomicU64::new(0));
        let (d, t, p) = (done.clone(), total.clone(), path.clone());
        std::thread::Builder::new()
            .name("scene loader".into())
            .spawn(move || {
                let progress = |lp: &LoadProgress| {
                    d.store(lp.bytes_done, Ordering::Relaxed);
                    t.store(lp.bytes_total.max(1), Ordering::Relaxed);
                };
                let _ = tx.send(crate::imports::in_decode_pool(|| load_scene_file(&p, &progress)));
            })
            .expect("spawning the scene loader thread");
        Loading { path, done, total, result: rx }
    }

    /// The finished result, once there is one.
    pub fn poll(&mut self) -> Option<LoadResult> {
        match self.result.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err(SceneFileError::Invalid {
                path: self.path.clone(),
                message: "the loader thread stopped".into(),
            })),
        }
    }

    /// Fraction of the asset bytes loaded.
    pub fn fraction(&self) -> f32 {
        let total = self.total.load(Ordering::Relaxed);
        if total == 0 {
            0.0
        } else {
            self.done.load(Ordering::Relaxed) as f32 / total as f32
        }
    }

    /// The progress bar's text.
    pub fn text(&self) -> String {
        let name = self.path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        format!("Loading {name}: {:.0}%", self.fraction() * 100.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("coal-files-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn recent_files_are_newest_first_without_duplicates_and_survive_a_restart() {
        let dir = temp("recent");
        let list = dir.join("recent.txt");
        let mut recent = Recent::load(list.clone());
        assert!(recent.paths.is_empty());
        for name in ["a", "b", "a", "c"] {
            recent.add(&dir.join(name));
        }
        let again = Recent::load(list);
        let names: Vec<_> =
            again.paths.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
        assert_eq!(names, ["c", "a", "b"]);
        for i in 0..20 {
            recent.add(&dir.join(format!("f{i}")));
        }
        assert_eq!(recent.paths.len(), 10);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn atomic_writes_replace_whole_files_and_leave_no_temporary() {
        let dir = temp("atomic");
        let path = dir.join("sub/file.ron");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "second");
        assert_eq!(walk(&dir, 3), vec![path]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn scene_files_are_found_under_the_project_folder() {
        let dir = temp("scenes");
        std::fs::create_dir_all(dir.join("levels/.hidden")).unwrap();
        for f in ["a.scene.ron", "levels/b.scene.ron", "levels/.hidden/c.scene.ron", "model.obj"] {
            std::fs::write(dir.join(f), "").unwrap();
        }
        let found = scene_files(&dir);
        assert_eq!(found, vec![dir.join("a.scene.ron"), dir.join("levels/b.scene.ron")]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_broken_recovery_file_is_an_error_naming_it_not_a_panic() {
        let dir = temp("recovery");
        let path = dir.join("recovery.scene.ron");
        std::fs::write(&path, "(version: 1, entities: [ oops").unwrap();
        let err = read_recovery(&path).err().expect("a broken file is refused");
        assert!(err.contains("recovery.scene.ron"), "{err}");
        assert!(read_recovery(&dir.join("missing.ron")).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
