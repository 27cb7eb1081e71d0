//! The open scene's files changed on disk: the scene file reloads at once when there are no
//! unsaved edits and asks when there are (never losing edits silently; the editor's own saves
//! are recognised by their content and ignored), and its textures and models load again in
//! place, keeping the old ones when the new file is broken.

use crate::console::Level;
use crate::document::Document;
use crate::files::Loading;
use crate::live_reload::watched_form;
use crate::ui::{EditorState, Modal, PlayState};
use std::path::{Path, PathBuf};

/// A reload of the scene file under way.
#[derive(Debug)]
pub(crate) struct Reloading {
    /// The selection's names (the primary last), selected again once the file has loaded.
    selected: Vec<String>,
    /// The file changed again while it loaded: what loaded may be out of date.
    changed_again: bool,
}

/// The scene file `doc` was opened from (its template's when it opened as one).
fn scene_file(doc: &Document) -> Option<&Path> {
    doc.path.as_deref().or(doc.template.as_deref())
}

/// The files live reload watches for `doc`: its scene file, and its textures and models.
pub fn watched_files(doc: &Document) -> Vec<PathBuf> {
    scene_file(doc).map(Path::to_path_buf).into_iter().chain(doc.scene.assets.source_files()).collect()
}

/// `text` without a UTF-8 byte-order mark.
fn without_bom(text: &[u8]) -> &[u8] {
    text.strip_prefix(b"\xef\xbb\xbf").unwrap_or(text)
}

impl EditorState {
    /// `path` changed on disk (as the watcher reports it: see [`watched_form`]).
    pub fn file_changed(&mut self, path: &Path) {
        if scene_file(&self.doc).is_some_and(|p| watched_form(p) == path) {
            self.scene_file_changed();
            return;
        }
        let files = self.doc.scene.assets.source_files();
        if let Some(file) = files.into_iter().find(|f| watched_form(f) == path) {
            self.asset_file_changed(&file);
        }
    }

    /// The open scene's file changed: reloaded when nothing would be lost, asked about when
    /// there are unsaved edits (or play mode runs); ignored when its text is what the editor
    /// loaded or last saved (our own save).
    pub fn scene_file_changed(&mut self) {
        let Some(path) = scene_file(&self.doc).map(Path::to_path_buf) else { return };
        let Ok(bytes) = std::fs::read(&path) else {
            let text =
                format!("{}: gone or unreadable on disk; the open scene stays as it is", path.display());
            self.console.push(Level::Warn, text, None);
            return;
        };
        let ours = self.doc.source.as_ref().map(|s| without_bom(s.text().as_bytes()));
        if ours == Some(without_bom(&bytes)) {
            // What the editor loaded or saved itself: its own save's rename, or a touch.
            self.reloads.ignored += 1;
            return;
        }
        if let Some(reloading) = &mut self.reloading {
            reloading.changed_again = true;
            return;
        }
        if self.is_loading() {
            // A scene being opened replaces this one anyway.
            return;
        }
        match &self.modal {
            None if !self.unsaved() && self.play == PlayState::Stopped => self.reload_scene(path),
            None | Some(Modal::ReloadScene(_)) => self.modal = Some(Modal::ReloadScene(path)),
            Some(_) => {
                let text = format!("{} changed on disk: open it again to see the change", path.display());
                self.console.push(Level::Warn, text, None);
            }
        }
    }

    /// Loads the scene file again (on the loader thread), keeping the editor camera and the
    /// selection by name; a file that does not load leaves the open scene as it was.
    pub fn reload_scene(&mut self, path: PathBuf) {
        self.stop();
        self.console.push(Level::Info, format!("{} changed on disk: reloading", path.display()), None);
        let world = &self.doc.scene.world;
        let name = |e: &hecs::Entity| world.get::<&coal_engine::scene::Name>(*e).ok().map(|n| n.0.clone());
        let selected = self.doc.selection.entities().iter().filter_map(name).collect();
        self.reloading = Some(Reloading { selected, changed_again: false });
        self.loading = Some(Loading::start(path));
    }

    /// After a reload's load finished: the selection back by name, or the failure reported.
    pub(crate) fn reload_finished(&mut self, reload: Reloading, error: Option<String>) {
        match error {
            None => {
                self.reloads.scenes += 1;
                let world = &self.doc.scene.world;
                let named = |name: &String| {
                    let mut names = world.query::<&coal_engine::scene::Name>();
                    names.iter().find(|(_, n)| n.0 == *name).map(|(e, _)| e)
                };
                let found: Vec<hecs::Entity> = reload.selected.iter().filter_map(named).collect();
                self.doc.selection = crate::selection::Selection::of(found);
            }
            Some(e) => {
                self.reloads.asset_failures += 1;
                let text = format!("Reload failed: {e}; the open scene stays as it was");
                self.console.push(Level::Error, text, None);
            }
        }
        if reload.changed_again {
            self.scene_file_changed();
        }
    }

    /// A texture or model file of the scene changed: loaded again in place (the renderer
    /// uploads the assets again), or the old one kept with an error naming the file.
    fn asset_file_changed(&mut self, file: &Path) {
        match self.doc.scene.assets.reload_file(file) {
            Ok(reloaded) => {
                for w in reloaded.warnings {
                    self.console.push(Level::Warn, w, None);
                }
                if reloaded.models > 0 {
                    self.doc.scene.propagate_transforms();
                    self.bvh = Default::default();
                }
                self.doc.assets_version += 1;
                self.reloads.assets += 1;
                self.console.push(Level::Info, format!("Reloaded {}", file.display()), None);
            }
            Err(e) => {
                self.reloads.asset_failures += 1;
                self.console.push(Level::Error, format!("{e}; keeping the version loaded before"), None);
            }
        }
    }

    /// The prompt for a scene file that changed under unsaved edits; true once answered.
    pub(crate) fn reload_prompt(&mut self, ctx: &egui::Context, path: &Path) -> bool {
        let mut choice = None;
        let widgets = &mut self.frame.widgets;
        egui::Modal::new(egui::Id::new("reload scene")).show(ctx, |ui| {
            ui.heading("The scene changed on disk");
            ui.label(format!(
                "{} was changed by another program, and you have unsaved edits.",
                path.display()
            ));
            ui.horizontal(|ui| {
                let reload = ui.button("Reload and lose edits");
                let keep = ui.button("Keep mine");
                widgets.push(("reload.discard_edits", reload.rect.center()));
                widgets.push(("reload.keep_edits", keep.rect.center()));
                if reload.clicked() {
                    choice = Some(true);
                }
                if keep.clicked() {
                    choice = Some(false);
                }
            });
        });
        match choice {
            Some(true) => {
                self.doc.mark_saved();
                self.reload_scene(path.to_path_buf());
            }
            Some(false) => {
                let text = format!("Kept your edits; saving will overwrite {}", path.display());
                self.console.push(Level::Info, text, None);
            }
            None => {}
        }
        choice.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Editor;

    fn scene_text(x: f32) -> String {
        format!("(version: 1, entities: [(id: 0, name: Some(\"Box\"), transform: (translation: ({x:.1}, 0.0, 0.0)), render: Some((model: Cube)))])\n")
    }

    /// An editor on a scene file of its own in a fresh folder, with Box selected.
    fn editor_on_a_file(name: &str) -> (Editor, PathBuf) {
        let dir = std::env::temp_dir().join(format!("coal-scene-reload-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("s.scene.ron");
        std::fs::write(&path, scene_text(0.0)).unwrap();
        let loaded = coal_engine::scene_file::load_scene_file(&path, &|_| {}).unwrap();
        let mut editor =
            Editor::new(crate::files::document_of(loaded, Some(path.clone())), Default::default());
        assert!(editor.state.select_by_name("Box"));
        (editor, path)
    }

    fn wait_for_load(state: &mut EditorState) {
        for _ in 0..2000 {
            state.poll_loading();
            if !state.is_loading() {
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        panic!("the reload did not finish");
    }

    #[test]
    fn an_unchanged_text_is_our_own_save_and_a_clean_document_reloads_keeping_the_selection() {
        let (mut editor, path) = editor_on_a_file("clean");
        let state = &mut editor.state;
        state.file_changed(&watched_form(&path));
        assert_eq!((state.reloads.ignored, state.is_loading()), (1, false), "the text is ours");

        std::fs::write(&path, scene_text(2.0)).unwrap();
        state.file_changed(&watched_form(&path));
        assert!(state.is_loading() && state.modal.is_none(), "nothing to lose: reloads at once");
        wait_for_load(state);
        assert_eq!(state.reloads.scenes, 1);
        let selected = state.doc.selection.primary().expect("the selection comes back by name");
        let x = state.doc.scene.world.get::<&coal_engine::scene::Transform>(selected).unwrap().translation.x;
        assert_eq!(x, 2.0);

        // Half a file: an error naming it, and the scene stays.
        std::fs::write(&path, &scene_text(3.0)[..30]).unwrap();
        state.file_changed(&watched_form(&path));
        wait_for_load(state);
        assert_eq!((state.reloads.scenes, state.reloads.asset_failures), (1, 1));
        let last = state.console.entries().last().unwrap();
        assert!(last.level == Level::Error && last.text.contains("s.scene.ron"), "{last:?}");
        assert_eq!(state.doc.scene.world.len(), 1);
    }

    #[test]
    fn a_change_under_unsaved_edits_asks_and_never_loads_by_itself() {
        let (mut editor, path) = editor_on_a_file("dirty");
        let state = &mut editor.state;
        let selected = state.doc.selection.primary().unwrap();
        state.doc.rename(selected, "Mine").unwrap();
        std::fs::write(&path, scene_text(2.0)).unwrap();
        state.file_changed(&watched_form(&path));
        assert_eq!(state.modal, Some(Modal::ReloadScene(path.clone())));
        assert!(!state.is_loading(), "the edits are not lost until the user says so");
        assert!(state.unsaved());
    }
}
