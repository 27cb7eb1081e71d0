//! Live reload in the window: the watcher starts with the first frame, follows the open scene's
//! files, and each batch of changes goes where it belongs: the renderer's shaders (rebuilt
//! between frames; the old pipelines retire once the frames in flight are done), the scene
//! file, its textures and models.

use super::{FilesChanged, Host};
use crate::console::Level;
use crate::live_reload::{watched_form, FileWatch, Interest};
use coal_vk::ShaderError;
use std::path::{Path, PathBuf};

impl Host {
    /// Tells the watcher the shader folder and the open scene's files when they changed (the
    /// watcher starts on the first call; without one the editor simply does not reload).
    pub(super) fn update_watch(&mut self) {
        if let Some(proxy) = self.proxy.take() {
            match FileWatch::new(move || {
                let _ = proxy.send_event(FilesChanged);
            }) {
                Ok(watch) => self.watch = Some(watch),
                Err(e) => self.editor.state.console.push(
                    Level::Warn,
                    format!("Live reload is off: cannot watch files ({e})"),
                    None,
                ),
            }
        }
        let state = &self.editor.state;
        let key = (state.scene_generation, state.doc.assets_version, state.doc.path.clone());
        let (Some(watch), Some(gpu)) = (self.watch.as_mut(), self.gpu.as_ref()) else { return };
        if self.watched.as_ref() == Some(&key) {
            return;
        }
        let interest = Interest {
            shader_dir: gpu.renderer.shaders.source_dir().map(watched_dir),
            files: crate::scene_reload::watched_files(&state.doc).iter().map(|p| watched_form(p)).collect(),
        };
        for warning in watch.set_interest(interest) {
            self.editor.state.console.push(Level::Warn, warning, None);
        }
        self.watched = Some(key);
    }

    /// The watcher's batch: shaders first (one reload for all of them), then each other file.
    pub(super) fn files_changed(&mut self) {
        let Some(watch) = &self.watch else { return };
        let changed = watch.take();
        if changed.is_empty() {
            return;
        }
        let shader_dir = self.gpu.as_ref().and_then(|g| g.renderer.shaders.source_dir().map(watched_dir));
        let (shaders, files): (Vec<PathBuf>, Vec<PathBuf>) =
            changed.into_iter().partition(|p| shader_dir.is_some() && p.parent() == shader_dir.as_deref());
        if !shaders.is_empty() {
            self.reload_shaders(&shaders);
        }
        for file in files {
            self.editor.state.file_changed(&file);
        }
        // A reload is a reason to draw: the idle editor shows the result at once.
        self.changed();
    }

    /// Recompiles what the changed shader files reach and rebuilds those pipelines; a compile
    /// error goes to the console as `file:line: message` and the old pipelines stay.
    fn reload_shaders(&mut self, files: &[PathBuf]) {
        let Some(gpu) = self.gpu.as_mut() else { return };
        let Some(dir) = gpu.renderer.shaders.source_dir().map(Path::to_path_buf) else { return };
        let state = &mut self.editor.state;
        let names =
            files.iter().filter_map(|f| f.file_name()).map(|n| n.to_string_lossy()).collect::<Vec<_>>();
        match gpu.renderer.reload_shaders() {
            Ok(r) if !r.errors.is_empty() => {
                state.reloads.failed += 1;
                for e in &r.errors {
                    state.console.push(Level::Error, shader_error_line(&dir, e), None);
                }
                state.console.push(
                    Level::Warn,
                    format!("Shaders not reloaded ({}): the running pipelines stay", names.join(", ")),
                    None,
                );
            }
            Ok(r) if r.changed.is_empty() => state.console.push(
                Level::Info,
                format!("{}: as the running pipelines were built; nothing to rebuild", names.join(", ")),
                None,
            ),
            Ok(r) => {
                state.reloads.shaders += 1;
                state.reloads.pipelines += r.pipelines as u32;
                let text = format!(
                    "Reloaded shaders ({}): {} variant(s) compiled, {} pipeline(s) rebuilt",
                    r.changed.join(", "),
                    r.recompiled.len(),
                    r.pipelines
                );
                state.console.push(Level::Info, text, None);
                for name in r.at_next_start {
                    let text = format!("{name} feeds data made once: the change shows at the next start");
                    state.console.push(Level::Warn, text, None);
                }
            }
            Err(e) => {
                state.reloads.failed += 1;
                state.console.push(Level::Error, format!("Shader reload failed: {e}"), None);
            }
        }
    }
}

/// The folder as the watcher reports paths in it.
fn watched_dir(dir: &Path) -> PathBuf {
    dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf())
}

/// `file:line: message` for the console: the file under the shader folder, and the compiler's
/// first error without its own location prefix.
pub(crate) fn shader_error_line(dir: &Path, e: &ShaderError) -> String {
    let file = if e.file.is_absolute() { e.file.clone() } else { dir.join(&e.file) };
    let first = e.message.lines().find(|l| l.contains(": error:")).or_else(|| e.message.lines().next());
    let message = first.map_or("", |l| l.split_once(": error:").map_or(l, |(_, m)| m)).trim();
    match e.line {
        Some(line) => format!("{}:{line}: {message}", file.display()),
        None => format!("{}: {message}", file.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shader_error_reads_file_line_message() {
        let e = ShaderError {
            file: "tonemap.frag".into(),
            line: Some(10),
            message: "tonemap.frag:10: error: 'x' : undeclared identifier\n1 error generated.".into(),
        };
        assert_eq!(shader_error_line(Path::new("/s"), &e), "/s/tonemap.frag:10: 'x' : undeclared identifier");
        let gone = ShaderError {
            file: "/s/sky.frag".into(),
            line: None,
            message: "stream did not contain valid UTF-8".into(),
        };
        assert_eq!(
            shader_error_line(Path::new("/s"), &gone),
            "/s/sky.frag: stream did not contain valid UTF-8"
        );
    }
}
