//! Live reload's file watching: a `notify` watcher on the folders of the files the editor cares
//! about (the shader folder, the open scene, its textures and models), events coalesced for
//! [`QUIET`] on a thread of their own, and the winit event loop woken once per batch. Nothing
//! polls: an idle editor with nothing changing on disk stays asleep.

use notify::{RecursiveMode, Watcher};
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long a file must stay quiet before its change is delivered: editors save through a
/// temporary file and a rename, or a truncate and several writes, and only the end counts.
pub const QUIET: Duration = Duration::from_millis(100);

/// What the watcher looks for: whole folders of shader sources, and single files.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Interest {
    /// The shader folder: any shader source under it (directly) counts.
    pub shader_dir: Option<PathBuf>,
    /// Files watched one by one (the scene, its textures and models).
    pub files: BTreeSet<PathBuf>,
}

impl Interest {
    /// Whether a change to `path` (as the watcher reports it: a watched folder joined with a
    /// file name) matters.
    pub fn wants(&self, path: &Path) -> bool {
        let in_shader_dir = self.shader_dir.as_deref().is_some_and(|d| path.parent() == Some(d));
        let name = path.file_name().map(|n| n.to_string_lossy()).unwrap_or_default();
        (in_shader_dir && coal_vk::ShaderLibrary::is_source_name(&name)) || self.files.contains(path)
    }

    /// The folders to watch: a file's folder rather than the file, since a save by rename
    /// replaces the file a watch on it would follow.
    fn folders(&self) -> BTreeSet<PathBuf> {
        let parents = self.files.iter().filter_map(|f| f.parent().map(Path::to_path_buf));
        self.shader_dir.iter().cloned().chain(parents).collect()
    }
}

/// The same path as the watcher will report it: its folder made canonical (symbolic links and
/// `..` resolved), the file name kept. A folder that does not exist keeps the path as given.
pub fn watched_form(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    match (absolute.parent().and_then(|p| p.canonicalize().ok()), absolute.file_name()) {
        (Some(dir), Some(name)) => dir.join(name),
        _ => absolute,
    }
}

/// Coalesces changes: a path is due once no event has touched it for [`QUIET`].
#[derive(Debug, Default)]
pub struct Debounce {
    last: HashMap<PathBuf, Instant>,
}

impl Debounce {
    /// A change to `path` seen at `now`.
    pub fn touch(&mut self, path: PathBuf, now: Instant) {
        self.last.insert(path, now);
    }

    /// When the earliest pending path will be due (`None`: nothing pending).
    pub fn deadline(&self) -> Option<Instant> {
        self.last.values().min().map(|t| *t + QUIET)
    }

    /// The paths quiet since [`QUIET`] at `now`, taken out, sorted.
    pub fn take_due(&mut self, now: Instant) -> Vec<PathBuf> {
        let mut due: Vec<PathBuf> =
            self.last.iter().filter(|(_, t)| now >= **t + QUIET).map(|(p, _)| p.clone()).collect();
        due.sort();
        for p in &due {
            self.last.remove(p);
        }
        due
    }
}

/// Watches the files of an [`Interest`] and calls `wake` (from its own thread) when a batch of
/// changes is ready for [`FileWatch::take`].
pub struct FileWatch {
    watcher: notify::RecommendedWatcher,
    interest: Arc<Mutex<Interest>>,
    watched: BTreeSet<PathBuf>,
    ready: Arc<Mutex<BTreeSet<PathBuf>>>,
}

impl FileWatch {
    /// Starts the watcher and its debounce thread; `wake` wakes the event loop.
    pub fn new(wake: impl Fn() + Send + 'static) -> notify::Result<FileWatch> {
        let interest = Arc::new(Mutex::new(Interest::default()));
        let ready = Arc::new(Mutex::new(BTreeSet::new()));
        let (tx, rx) = std::sync::mpsc::channel::<PathBuf>();
        let filter = interest.clone();
        let watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
            let Ok(event) = event else { return };
            // Access events (a file opened or read) change nothing; ours would loop otherwise.
            if matches!(event.kind, notify::EventKind::Access(_)) {
                return;
            }
            let interest = filter.lock().unwrap_or_else(|e| e.into_inner());
            for path in event.paths.into_iter().filter(|p| interest.wants(p)) {
                let _ = tx.send(path);
            }
        })?;
        let out = ready.clone();
        std::thread::Builder::new()
            .name("file watch debounce".into())
            .spawn(move || debounce_loop(&rx, &out, &wake))
            .map_err(|e| notify::Error::generic(&format!("cannot start the debounce thread: {e}")))?;
        Ok(FileWatch { watcher, interest, watched: BTreeSet::new(), ready })
    }

    /// Watches what `interest` names (folders that cannot be watched are skipped and named in
    /// the returned warnings) and stops watching folders it no longer needs.
    pub fn set_interest(&mut self, interest: Interest) -> Vec<String> {
        let folders = interest.folders();
        *self.interest.lock().unwrap_or_else(|e| e.into_inner()) = interest;
        let mut warnings = Vec::new();
        for gone in self.watched.difference(&folders) {
            let _ = self.watcher.unwatch(gone);
        }
        let mut watched = BTreeSet::new();
        for dir in folders {
            if self.watched.contains(&dir) || self.watcher.watch(&dir, RecursiveMode::NonRecursive).is_ok() {
                watched.insert(dir);
            } else {
                warnings.push(format!("{}: cannot watch this folder for changes", dir.display()));
            }
        }
        self.watched = watched;
        warnings
    }

    /// The changed files delivered since the last call, taken out.
    pub fn take(&self) -> BTreeSet<PathBuf> {
        std::mem::take(&mut *self.ready.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

/// Waits for events (blocking, no timeout while nothing is pending), and hands each path over
/// once it has been quiet for [`QUIET`]; ends when the watcher is dropped.
fn debounce_loop(rx: &Receiver<PathBuf>, ready: &Mutex<BTreeSet<PathBuf>>, wake: &dyn Fn()) {
    let mut debounce = Debounce::default();
    loop {
        let received = match debounce.deadline() {
            None => rx.recv().map_err(|_| RecvTimeoutError::Disconnected),
            Some(at) => rx.recv_timeout(at.saturating_duration_since(Instant::now())),
        };
        match received {
            Ok(path) => debounce.touch(path, Instant::now()),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => return,
        }
        let due = debounce.take_due(Instant::now());
        if !due.is_empty() {
            ready.lock().unwrap_or_else(|e| e.into_inner()).extend(due);
            wake();
        }
    }
}

/// Sends `changed` to a channel: for tests that watch without an event loop.
pub fn wake_channel() -> (impl Fn() + Send + 'static, Receiver<()>) {
    let (tx, rx): (Sender<()>, Receiver<()>) = std::sync::mpsc::channel();
    (
        move || {
            let _ = tx.send(());
        },
        rx,
    )
}

/// How many reloads the editor did, for the console's summary and the `--report` file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReloadCounts {
    /// Shader reloads that rebuilt pipelines.
    pub shaders: u32,
    /// Shader reloads that failed to compile (the old pipelines stayed).
    pub failed: u32,
    /// Pipelines rebuilt in all.
    pub pipelines: u32,
    /// Scene files reloaded from disk.
    pub scenes: u32,
    /// Texture and model files reloaded.
    pub assets: u32,
    /// Reloads of a scene, texture or model file that failed (the old state stayed).
    pub asset_failures: u32,
    /// Changes to the scene file ignored because its text is the editor's own (its saves).
    pub ignored: u32,
}

impl ReloadCounts {
    /// The counts as a JSON object.
    pub fn to_json(&self) -> String {
        format!(
            "{{\"shaders\":{},\"failed\":{},\"pipelines\":{},\"scenes\":{},\"assets\":{},\"asset_failures\":{},\"ignored\":{}}}",
            self.shaders, self.failed, self.pipelines, self.scenes, self.assets, self.asset_failures, self.ignored
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_burst_of_events_is_one_change_after_the_quiet_time() {
        let (mut d, t0) = (Debounce::default(), Instant::now());
        let p = PathBuf::from("/s/tonemap.frag");
        d.touch(p.clone(), t0);
        d.touch(p.clone(), t0 + Duration::from_millis(60));
        assert!(d.take_due(t0 + Duration::from_millis(120)).is_empty(), "still settling");
        assert_eq!(d.deadline(), Some(t0 + Duration::from_millis(60) + QUIET));
        assert_eq!(d.take_due(t0 + Duration::from_millis(160)), vec![p]);
        assert_eq!(d.deadline(), None, "nothing pending: the thread blocks without a timeout");
    }

    #[test]
    fn interest_takes_shader_sources_of_the_folder_and_named_files_only() {
        let interest = Interest {
            shader_dir: Some(PathBuf::from("/s")),
            files: [PathBuf::from("/scenes/a.scene.ron")].into(),
        };
        assert!(interest.wants(Path::new("/s/tonemap.frag")));
        assert!(interest.wants(Path::new("/s/color.glsl")));
        assert!(!interest.wants(Path::new("/s/tonemap.frag.swp")), "an editor's swap file");
        assert!(!interest.wants(Path::new("/s/sub/x.frag")));
        assert!(interest.wants(Path::new("/scenes/a.scene.ron")));
        assert!(!interest.wants(Path::new("/scenes/a.scene.ron.bak")), "the save's backup");
        assert!(!interest.wants(Path::new("/scenes/b.scene.ron")));
    }

    #[test]
    fn a_file_saved_by_rename_is_delivered_and_wakes() {
        let dir = std::env::temp_dir().join(format!("coal-live-reload-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let file = watched_form(&dir.join("a.png"));
        std::fs::write(&file, b"one").unwrap();
        let (wake, woken) = wake_channel();
        let mut watch = FileWatch::new(wake).unwrap();
        let warnings = watch.set_interest(Interest { shader_dir: None, files: [file.clone()].into() });
        assert!(warnings.is_empty(), "{warnings:?}");
        // A save as editors do it: a temporary file renamed over the old one, and noise beside.
        std::fs::write(dir.join("a.png.tmp"), b"two").unwrap();
        std::fs::rename(dir.join("a.png.tmp"), &file).unwrap();
        std::fs::write(dir.join("other.txt"), b"x").unwrap();
        woken.recv_timeout(Duration::from_secs(20)).expect("woken for the change");
        assert_eq!(watch.take(), [file].into(), "the noise beside it is not delivered");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
