//! The editor's commands on the whole selection, one undo step each: duplicate, delete, and
//! copy, cut and paste through the system clipboard as scene-file text (so they work between
//! two editor windows).

use super::{EditorState, Request};
use crate::console::Level;
use coal_engine::math::Aabb;
use egui::Pos2;
use glam::Vec3;

impl EditorState {
    /// Duplicates the selected entities with their children (one step) and selects the copies.
    pub fn duplicate_selection(&mut self) {
        let roots = self.doc.selection.roots(&self.doc.scene.world);
        if roots.is_empty() {
            return;
        }
        let result = self.doc.duplicate_all(&roots).map(|_| ());
        self.report(result, "Duplicate");
    }

    /// Deletes the selected entities with their children (one step).
    pub fn delete_selection(&mut self) {
        let roots = self.doc.selection.roots(&self.doc.scene.world);
        if roots.is_empty() {
            return;
        }
        let result = self.doc.delete_all(&roots);
        self.report(result, "Delete");
    }
}

impl EditorState {
    /// Puts the selected entities with their children on the clipboard as scene-file text.
    pub fn copy_selection(&mut self, ctx: &egui::Context) -> bool {
        let roots = self.doc.selection.roots(&self.doc.scene.world);
        if roots.is_empty() {
            return false;
        }
        match crate::clipboard::copy_text(&self.doc, &roots) {
            Ok(text) => {
                ctx.copy_text(text);
                let what = match roots.as_slice() {
                    [e] => self.doc.display_name(*e),
                    _ => format!("{} entities", roots.len()),
                };
                self.console.push(Level::Info, format!("Copied {what}"), None);
                true
            }
            Err(e) => {
                self.console.push(Level::Warn, format!("Copy: {e}"), None);
                false
            }
        }
    }

    /// Copies the selection, then deletes it (one step).
    pub fn cut_selection(&mut self, ctx: &egui::Context) {
        if self.copy_selection(ctx) {
            self.delete_selection();
        }
    }

    /// Pastes the entities of `text` (a copy's scene-file text) as one step and selects them.
    /// At `at` in the viewport they rest on the surface under it (or stand in front of the
    /// camera); elsewhere they keep the place they were copied from.
    pub fn paste(&mut self, text: &str, at: Option<Pos2>) {
        match crate::clipboard::read(&mut self.doc, text) {
            Ok(pasted) => self.insert_pasted(pasted, at, "Paste"),
            Err(e) => self.console.push(Level::Error, format!("Paste: {e}"), None),
        }
    }

    /// Adds a glTF file's node hierarchy, one undo step, resting on the surface under `at` (a
    /// viewport position), or where the file places it with the view framing it. The file is
    /// read on a thread of its own: the hierarchy lands once it is read.
    pub fn add_gltf(&mut self, path: &std::path::Path, at: Option<Pos2>) {
        self.start_import(path, at);
    }

    /// Starts reading a model file (glTF or OBJ) to add at `at` once read.
    pub(crate) fn start_import(&mut self, path: &std::path::Path, at: Option<Pos2>) {
        let path = crate::clipboard::absolute(path);
        self.console.push(Level::Info, format!("Importing {}", path.display()), None);
        self.imports.push(crate::imports::Import::start(&path, at));
    }

    /// Adds every model file whose thread has read it.
    pub(crate) fn poll_imports(&mut self) {
        let mut i = 0;
        while i < self.imports.len() {
            match self.imports[i].poll() {
                None => i += 1,
                Some(result) => {
                    let import = self.imports.remove(i);
                    self.land_import(&import, result);
                }
            }
        }
    }

    /// Adds what `import`'s thread read, as one undo step.
    fn land_import(
        &mut self,
        import: &crate::imports::Import,
        result: Result<crate::imports::Loaded, String>,
    ) {
        use crate::imports::Loaded;
        match result {
            Ok(Loaded::Gltf(scene, warnings)) => {
                for w in warnings {
                    self.console.push(Level::Warn, w, None);
                }
                match crate::clipboard::gltf_states(&mut self.doc, *scene, &import.path) {
                    Ok(pasted) => {
                        if import.at.is_none() && !pasted.bounds.is_empty() {
                            self.camera.focus(&pasted.bounds);
                        }
                        self.insert_pasted(pasted, import.at, "Add");
                    }
                    Err(e) => self.console.push(Level::Error, e, None),
                }
            }
            Ok(Loaded::Obj(mut assets, model, warnings)) => {
                for w in warnings {
                    self.console.push(Level::Warn, w, None);
                }
                let model = crate::clipboard::import_model(&mut assets, &mut self.doc.scene.assets, model);
                self.doc.assets_version += 1;
                let at = import.at.unwrap_or_else(|| self.viewport_rect.center());
                super::viewport::spawn_obj(self, at, &import.path, model);
            }
            Err(e) => self.console.push(Level::Error, e, None),
        }
    }

    /// Inserts what a paste or an import read, as one step named `verb` and what it adds.
    fn insert_pasted(&mut self, mut pasted: crate::clipboard::Pasted, at: Option<Pos2>, verb: &str) {
        let roots: Vec<usize> =
            (0..pasted.states.len()).filter(|&i| pasted.states[i].1.parent.is_none()).collect();
        if let Some(pos) = at {
            let anchor = if pasted.bounds.is_empty() {
                roots
                    .first()
                    .and_then(|&i| pasted.states[i].1.transform)
                    .map_or(Vec3::ZERO, |t| t.translation)
            } else {
                pasted.bounds.center()
            };
            let local = Aabb { min: pasted.bounds.min - anchor, max: pasted.bounds.max - anchor };
            let rect = self.viewport_rect;
            if let Some(to) = super::placement::drop_translation(self, rect, pos, &local) {
                for &i in &roots {
                    if let Some(t) = pasted.states[i].1.transform.as_mut() {
                        t.translation += to - anchor;
                    }
                }
            }
        }
        let label = match roots.as_slice() {
            [i] => format!("{verb} {}", pasted.states[*i].1.display_name(pasted.states[*i].0)),
            _ => format!("{verb} {} entities", roots.len()),
        };
        let count = pasted.states.len();
        let result = self.doc.insert_copies(&label, pasted.states).map(|_| ());
        if result.is_ok() {
            self.console.push(Level::Info, format!("{label} ({count} with children)"), None);
        }
        self.report(result, verb);
    }

    /// Copy, cut and paste from this frame's input (Ctrl+C, Ctrl+X, Ctrl+V), unless a text field
    /// has the keys.
    pub(crate) fn clipboard_keys(&mut self, ctx: &egui::Context) {
        if ctx.text_edit_focused() {
            return;
        }
        let events: Vec<egui::Event> = ctx.input(|i| {
            let wanted =
                |e: &&egui::Event| matches!(e, egui::Event::Copy | egui::Event::Cut | egui::Event::Paste(_));
            i.events.iter().filter(wanted).cloned().collect()
        });
        let pointer = ctx.input(|i| i.pointer.hover_pos()).filter(|p| self.viewport_rect.contains(*p));
        for e in events {
            match e {
                egui::Event::Copy => {
                    self.copy_selection(ctx);
                }
                egui::Event::Cut => self.cut_selection(ctx),
                egui::Event::Paste(text) => self.paste(&text, pointer),
                _ => {}
            }
        }
    }

    /// The Edit menu: undo and redo (named after their steps), and the selection's commands.
    pub(crate) fn edit_menu(&mut self, ui: &mut egui::Ui) {
        let undo = self.doc.undo_label().map_or("Undo".to_string(), |l| format!("Undo {l}"));
        if ui.add_enabled(self.doc.undo_len() > 0, egui::Button::new(undo)).clicked() {
            self.undo();
        }
        if ui.add_enabled(self.doc.redo_len() > 0, egui::Button::new("Redo")).clicked() {
            self.redo();
        }
        ui.separator();
        let any = !self.doc.selection.is_empty();
        let item = |ui: &mut egui::Ui, enabled: bool, text: &str, keys: &str| {
            ui.add_enabled(enabled, egui::Button::new(text).shortcut_text(keys)).clicked()
        };
        if item(ui, any, "Copy", "Ctrl+C") {
            self.copy_selection(ui.ctx());
        }
        if item(ui, any, "Cut", "Ctrl+X") {
            self.cut_selection(ui.ctx());
        }
        if item(ui, true, "Paste", "Ctrl+V") {
            self.requests.push(Request::Paste);
        }
        if item(ui, any, "Duplicate", "Ctrl+D") {
            self.duplicate_selection();
        }
        if item(ui, any, "Delete", "Del") {
            self.delete_selection();
        }
    }
}
