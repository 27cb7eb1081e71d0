//! The editor's panels driven through egui_kittest, with no window and no device: selection,
//! rename, reparent by drag, components added and removed, undo/redo, picking in the viewport,
//! a gizmo drag, and a save and load round trip.

use coal_editor::{Document, Editor};
use coal_engine::scene::{Light, Name, Parent, Transform};
use egui::{Event, Key, Modifiers, PointerButton, Pos2};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use hecs::Entity;
use std::path::{Path, PathBuf};

fn demo_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/demo.scene.ron")
}

fn editor() -> Editor {
    let (mut scene, warnings) =
        coal_engine::scene_file::load_scene(&demo_path(), &|_| {}).expect("demo scene");
    assert!(warnings.is_empty(), "{warnings:?}");
    scene.propagate_transforms();
    Editor::new(Document::new(scene, Some(demo_path())), Default::default())
}

fn harness(editor: Editor) -> Harness<'static, Editor> {
    let mut h = Harness::builder().with_size(egui::vec2(1280.0, 800.0)).build_ui_state(
        |ui, editor: &mut Editor| {
            // What the host does each frame before the UI: the update.
            editor.state.update(1.0 / 60.0);
            editor.ui(ui);
        },
        editor,
    );
    h.run_steps(3);
    h
}

fn entity(h: &Harness<'_, Editor>, name: &str) -> Entity {
    let world = &h.state().state.doc.scene.world;
    let found = world.query::<&Name>().iter().find(|(_, n)| n.0 == name).map(|(e, _)| e);
    found.unwrap_or_else(|| panic!("no entity named {name}"))
}

fn name_of(h: &Harness<'_, Editor>, e: Entity) -> Option<String> {
    h.state().state.doc.scene.world.get::<&Name>(e).ok().map(|n| n.0.clone())
}

fn pointer(h: &Harness<'_, Editor>, pos: Pos2, pressed: Option<bool>) {
    h.event(Event::PointerMoved(pos));
    if let Some(pressed) = pressed {
        h.event(Event::PointerButton {
            pos,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
    }
}

/// A press at `from`, a move in steps to `to`, a release there.
fn drag(h: &mut Harness<'_, Editor>, from: Pos2, to: Pos2) {
    pointer(h, from, None);
    h.step();
    pointer(h, from, Some(true));
    h.step();
    for i in 1..=8 {
        let t = i as f32 / 8.0;
        pointer(h, from + (to - from) * t, None);
        h.step();
    }
    pointer(h, to, Some(false));
    h.step();
    h.run_steps(2);
}

/// [`drag`] of a model file onto the viewport: the file is read on a thread of its own while
/// the frames go on, and the model lands once it is read.
fn drop_model(h: &mut Harness<'_, Editor>, from: Pos2, to: Pos2) {
    drag(h, from, to);
    for _ in 0..3000 {
        if !h.state().state.is_loading() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
        h.step();
    }
    panic!("the dropped file was not read in 30 s");
}

fn click_at(h: &mut Harness<'_, Editor>, pos: Pos2) {
    pointer(h, pos, None);
    h.step();
    pointer(h, pos, Some(true));
    h.step();
    pointer(h, pos, Some(false));
    h.step();
    h.run_steps(2);
}

#[test]
fn clicking_a_tree_row_selects_and_the_inspector_shows_its_components() {
    let mut h = harness(editor());
    h.get_by_label("Crate").click();
    h.run_steps(2);
    let crate_ = entity(&h, "Crate");
    assert_eq!(h.state().state.doc.selection.primary(), Some(crate_));
    // The inspector lists the crate's components and offers only what it lacks.
    h.get_by_label("Transform");
    h.get_by_label("Render");
    assert!(h.query_by_label("Light").is_none(), "the crate has no light component");
    h.get_by_label("Add component").click();
    h.run_steps(2);
    h.get_by_label("Light");
    assert!(h.query_by_label("Transform").is_some());
}

#[test]
fn f2_renames_and_undo_redo_round_trip_it() {
    let mut h = harness(editor());
    let crate_ = entity(&h, "Crate");
    h.get_by_label("Crate").click();
    h.run_steps(2);
    let row = h.get_by_label("Crate").rect().center();
    h.hover_at(row);
    h.step();
    h.key_press(Key::F2);
    h.run_steps(2);
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.event(Event::Text("Barrel".into()));
    h.step();
    h.key_press(Key::Enter);
    h.run_steps(3);
    assert_eq!(name_of(&h, crate_).as_deref(), Some("Barrel"));
    assert!(h.state().state.title().contains('*'), "the title marks unsaved changes");
    h.remove_cursor();
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!(name_of(&h, crate_).as_deref(), Some("Crate"));
    assert!(!h.state().state.title().contains('*'));
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run_steps(2);
    assert_eq!(name_of(&h, crate_).as_deref(), Some("Barrel"));
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.run_steps(2);
    assert_eq!(name_of(&h, crate_).as_deref(), Some("Barrel"), "Ctrl+Y redoes too");
}

#[test]
fn dragging_a_row_onto_another_reparents_keeping_the_world_transform() {
    let mut h = harness(editor());
    let (crate_, pillar) = (entity(&h, "Crate"), entity(&h, "Pillar"));
    let world_before = h.state().state.doc.world_transform(crate_).unwrap();
    let from = h.get_by_label("Crate").rect().center();
    let to = h.get_by_label("Pillar").rect().center();
    drag(&mut h, from, to);
    let doc = &h.state().state.doc;
    assert_eq!(doc.scene.world.get::<&Parent>(crate_).map(|p| p.0).ok(), Some(pillar));
    let world_after = doc.world_transform(crate_).unwrap();
    assert!(world_after.abs_diff_eq(world_before, 1e-4), "{world_before} -> {world_after}");
    assert_eq!(doc.undo_label(), Some("Reparent Crate"));

    // Pillar onto its own child: a cycle, refused with a console line, nothing changed.
    let small_box = entity(&h, "Small box");
    let steps = h.state().state.doc.undo_len();
    let from = h.get_by_label("Pillar").rect().center();
    let to = h.get_by_label("Small box").rect().center();
    drag(&mut h, from, to);
    let state = &h.state().state;
    assert_eq!(state.doc.undo_len(), steps);
    assert!(state.doc.scene.world.get::<&Parent>(pillar).is_err());
    assert_eq!(state.doc.scene.world.get::<&Parent>(small_box).map(|p| p.0).ok(), Some(pillar));
    assert!(
        state.console.entries().iter().any(|l| l.text.contains("cycle")),
        "{:?}",
        state.console.entries()
    );

    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(h.state().state.doc.scene.world.get::<&Parent>(crate_).is_err(), "undo makes it a root again");
}

#[test]
fn components_are_added_and_removed_in_the_inspector_and_undone() {
    let mut h = harness(editor());
    let crate_ = entity(&h, "Crate");
    h.get_by_label("Crate").click();
    h.run_steps(2);
    h.get_by_label("Add component").click();
    h.run_steps(2);
    h.get_by_label("Light").click();
    h.run_steps(3);
    assert!(h.state().state.doc.scene.world.get::<&Light>(crate_).is_ok());
    // Sections: Transform, Render, Light; the last Remove is the light's.
    let removes = h.get_all_by_label("Remove").count();
    assert_eq!(removes, 3);
    h.get_all_by_label("Remove").last().unwrap().click();
    h.run_steps(3);
    assert!(h.state().state.doc.scene.world.get::<&Light>(crate_).is_err());
    assert!(h.state().state.doc.scene.world.get::<&Transform>(crate_).is_ok());
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(h.state().state.doc.scene.world.get::<&Light>(crate_).is_ok(), "undo the removal");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(h.state().state.doc.scene.world.get::<&Light>(crate_).is_err(), "undo the addition");
}

/// Where `name`'s world bounds centre appears in the viewport (screen points).
fn on_screen(h: &Harness<'_, Editor>, name: &str) -> Pos2 {
    let state = &h.state().state;
    let e = entity(h, name);
    let b = state.doc.scene.world.get::<&coal_engine::scene::WorldBounds>(e).unwrap().0;
    let rect = state.viewport_rect;
    let clip =
        state.camera.camera().view_projection(rect.aspect_ratio()) * ((b.min + b.max) * 0.5).extend(1.0);
    let ndc = clip.truncate() / clip.w;
    Pos2::new(
        rect.min.x + (ndc.x * 0.5 + 0.5) * rect.width(),
        rect.min.y + (ndc.y * 0.5 + 0.5) * rect.height(),
    )
}

#[test]
fn a_click_in_the_viewport_picks_and_a_click_on_nothing_deselects() {
    let mut h = harness(editor());
    let rect = h.state().state.viewport_rect;
    assert!(rect.width() > 100.0 && rect.height() > 100.0, "{rect:?}");
    for name in ["Crate", "Spot", "Pillar"] {
        let pos = on_screen(&h, name);
        assert!(rect.contains(pos), "{name} at {pos:?} is outside the viewport {rect:?}");
        click_at(&mut h, pos);
        assert_eq!(
            h.state().state.doc.selection.primary(),
            Some(entity(&h, name)),
            "click on {name} at {pos:?}"
        );
    }
    // The top-left corner of the viewport shows the sky.
    click_at(&mut h, rect.min + egui::vec2(6.0, 6.0));
    assert_eq!(h.state().state.doc.selection.primary(), None);
}

#[test]
fn a_gizmo_drag_moves_the_selection_in_one_undo_step() {
    let mut h = harness(editor());
    let crate_ = entity(&h, "Crate");
    h.state_mut().state.doc.selection.set(Some(crate_));
    h.run_steps(2);
    let before = h.state().state.doc.world_transform(crate_).unwrap().w_axis.truncate();
    // The translate gizmo's centre handle (at the entity's origin) moves in the view plane.
    let state = &h.state().state;
    let rect = state.viewport_rect;
    let clip = state.camera.camera().view_projection(rect.aspect_ratio()) * before.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let centre = Pos2::new(
        rect.min.x + (ndc.x * 0.5 + 0.5) * rect.width(),
        rect.min.y + (ndc.y * 0.5 + 0.5) * rect.height(),
    );
    let steps = h.state().state.doc.undo_len();
    drag(&mut h, centre, centre + egui::vec2(60.0, 0.0));
    let after = h.state().state.doc.world_transform(crate_).unwrap().w_axis.truncate();
    assert!((after - before).length() > 0.05, "the crate moved: {before} -> {after}");
    assert_eq!(h.state().state.doc.undo_len(), steps + 1, "one drag, one step");
    assert_eq!(h.state().state.doc.selection.primary(), Some(crate_), "dragging the gizmo does not pick");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    let back = h.state().state.doc.world_transform(crate_).unwrap().w_axis.truncate();
    assert!((back - before).length() < 1e-5, "{before} -> {back}");
}

#[test]
fn save_as_then_open_round_trips_the_scene() {
    let dir = std::env::temp_dir().join(format!("coal-kittest-save-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The demo's assets are referred to relative to the scene file, so it is copied with them.
    let mut e = editor();
    e.state.doc.path = None;
    e.state.assets_root = dir.clone();
    let mut h = harness(e);
    let crate_ = entity(&h, "Crate");
    h.state_mut().state.doc.rename(crate_, "Saved crate").unwrap();
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    h.get_by_label("Save").click();
    h.run_steps(3);
    let saved = dir.join("untitled.scene.ron");
    assert!(saved.exists(), "{:?}", h.state().state.console.entries());
    assert!(!h.state().state.doc.dirty());
    assert_eq!(h.state().state.doc.path.as_deref(), Some(saved.as_path()));

    // A change, then Open: the prompt about the unsaved change, Discard, and the file loads.
    h.state_mut().state.doc.rename(crate_, "Not saved").unwrap();
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.run();
    h.get_by_label("Open").click();
    // Modals fade in: buttons take clicks once the animation settles.
    h.run();
    assert!(h.query_by_label("Unsaved changes").is_some(), "Open asks about the unsaved change");
    h.get_by_label("Discard").click();
    for _ in 0..600 {
        h.step();
        if !h.state().state.is_loading() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    h.run_steps(2);
    let state = &h.state().state;
    assert!(!state.is_loading());
    assert!(!state.doc.dirty(), "{:?}", state.console.entries());
    let names: Vec<String> =
        state.doc.scene.world.query::<&Name>().iter().map(|(_, n)| n.0.clone()).collect();
    assert!(names.contains(&"Saved crate".to_string()), "{names:?}");
    assert!(!names.contains(&"Not saved".to_string()));
    assert_eq!(names.len(), 10);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn play_runs_the_animation_pause_freezes_step_advances_and_stop_restores() {
    let mut e = editor();
    let crate_ = {
        let world = &e.state.doc.scene.world;
        world.query::<&Name>().iter().find(|(_, n)| n.0 == "Crate").map(|(e, _)| e).unwrap()
    };
    let spin = coal_engine::scene::TrsAnimation {
        translation_rate: glam::Vec3::new(1.0, 0.0, 0.0),
        ..Default::default()
    };
    let mut s = e.state.doc.state(crate_).unwrap();
    s.animation = Some(spin);
    e.state.doc.set_state(crate_, s, "Animate", None).unwrap();
    let mut h = harness(e);
    let x = |h: &Harness<'_, Editor>| h.state().state.doc.world_transform(crate_).unwrap().w_axis.x;
    let start = x(&h);
    h.run_steps(5);
    assert_eq!(x(&h), start, "stopped: the update does not run");
    h.get_by_label("Play").click();
    h.run_steps(10);
    let playing = x(&h);
    assert!(playing > start + 0.05, "playing moves it: {start} -> {playing}");
    h.get_by_label("Pause").click();
    h.run_steps(2);
    let paused = x(&h);
    h.run_steps(10);
    assert_eq!(x(&h), paused, "paused: frozen");
    h.get_by_label("Step").click();
    h.run_steps(2);
    let stepped = x(&h);
    assert!(
        (stepped - paused - 1.0 / 60.0).abs() < 1e-4,
        "one step is one 60th of a second: {paused} -> {stepped}"
    );
    let undo_steps = h.state().state.doc.undo_len();
    h.get_by_label("Stop").click();
    h.run_steps(2);
    assert_eq!(x(&h), start, "Stop restores the scene as it was when Play was pressed");
    assert_eq!(h.state().state.doc.undo_len(), undo_steps, "play mode's changes are not edits");
    // Undo in play mode leaves play mode first, then undoes the last edit (the animation).
    h.get_by_label("Play").click();
    h.run_steps(5);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!(h.state().state.play, coal_editor::PlayState::Stopped);
    assert_eq!(x(&h), start);
    assert!(h.state().state.doc.scene.world.get::<&coal_engine::scene::TrsAnimation>(crate_).is_err());
}

#[test]
fn a_recovery_file_is_offered_and_restores_the_unsaved_scene() {
    let dir = std::env::temp_dir().join(format!("coal-kittest-recover-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let recovery = dir.join("recovery.scene.ron");
    // A session that crashed with an unsaved rename left this behind.
    let mut e = editor();
    let crate_ = {
        let world = &e.state.doc.scene.world;
        world.query::<&Name>().iter().find(|(_, n)| n.0 == "Crate").map(|(e, _)| e).unwrap()
    };
    e.state.doc.rename(crate_, "Unsaved crate").unwrap();
    coal_editor::files::write_recovery(&recovery, &e.state.doc, &e.state.settings).unwrap();

    let mut e = editor();
    e.state.offer_recovery(recovery.clone());
    let mut h = harness(e);
    h.run();
    h.get_by_label("Restore").click();
    h.run_steps(3);
    let state = &h.state().state;
    let names: Vec<String> =
        state.doc.scene.world.query::<&Name>().iter().map(|(_, n)| n.0.clone()).collect();
    assert!(names.contains(&"Unsaved crate".to_string()), "{names:?} {:?}", state.console.entries());
    assert!(state.doc.dirty(), "restored changes are still unsaved");
    assert_eq!(state.doc.path.as_deref(), Some(demo_path().as_path()), "saving goes to the original file");
    assert!(!recovery.exists(), "the recovery file is consumed");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_obj_dragged_from_the_assets_panel_rests_on_the_surface_under_the_cursor() {
    let mut e = editor();
    // The assets panel shares its leaf with the scene tree: bring it to the front.
    e.show_tab(coal_editor::Tab::Assets);
    let mut h = harness(e);
    let count = h.state().state.doc.scene.world.len();
    let from = h.get_by_label_contains("spot_triangulated.obj").rect().center();
    let to = on_screen(&h, "Ground") + egui::vec2(0.0, 60.0);
    drop_model(&mut h, from, to);
    let state = &h.state().state;
    assert_eq!(state.doc.scene.world.len(), count + 1, "{:?}", state.console.entries());
    let spawned = state.doc.selection.primary().expect("the new entity is selected");
    assert_eq!(state.doc.state(spawned).unwrap().name.as_deref(), Some("spot_triangulated"));
    let p = state.doc.world_transform(spawned).unwrap().w_axis.truncate();
    assert!(p.is_finite());
    // Its bounds' lowest point is on the ground (y = 0): resting on it, not sunk into it.
    let render = state.doc.state(spawned).unwrap().render.unwrap();
    let bounds = state.doc.scene.assets.models[render.model.0 as usize].aabb;
    assert!(bounds.min.y < -0.05, "the model reaches below its origin (the case that used to sink)");
    assert!((p.y + bounds.min.y).abs() < 1e-3, "resting on the ground: origin {p}, bounds {bounds:?}");
    assert_eq!(state.doc.undo_label(), Some("Add spot_triangulated"));
}

#[test]
fn an_obj_dropped_over_nothing_goes_in_front_of_the_camera() {
    let mut e = editor();
    e.show_tab(coal_editor::Tab::Assets);
    let mut h = harness(e);
    let from = h.get_by_label_contains("spot_triangulated.obj").rect().center();
    // The top of the viewport shows the sky above the ground.
    let rect = h.state().state.viewport_rect;
    let to = rect.center_top() + egui::vec2(0.0, 8.0);
    drop_model(&mut h, from, to);
    let state = &h.state().state;
    let spawned = state.doc.selection.primary().expect("the new entity is selected");
    let p = state.doc.world_transform(spawned).unwrap().w_axis.truncate();
    let eye = state.camera.camera().eye;
    // Along the cursor's ray, which starts on the near plane (0.1 in front of the eye).
    assert!((p.distance(eye) - 5.0).abs() < 0.2, "5 units in front of the camera: {p} from {eye}");
}

#[test]
fn render_settings_and_fullscreen_toggle_from_the_ui() {
    let mut e = editor();
    e.show_tab(coal_editor::Tab::RenderSettings);
    let mut h = harness(e);
    assert!(h.state().state.settings.bloom);
    h.get_by_label("Bloom").click();
    h.run_steps(2);
    assert!(!h.state().state.settings.bloom);
    h.key_press(Key::F11);
    h.run_steps(2);
    assert!(h.state().state.fullscreen);
    assert!(h.query_by_label("Create empty").is_none(), "F11 hides the panels");
    h.key_press(Key::F11);
    h.run_steps(2);
    assert!(h.query_by_label("Create empty").is_some());
}

#[test]
fn a_script_error_in_the_console_selects_its_entity_when_clicked() {
    let mut e = editor();
    let spot = {
        let world = &e.state.doc.scene.world;
        world.query::<&Name>().iter().find(|(_, n)| n.0 == "Spot").map(|(e, _)| e).unwrap()
    };
    e.state.console.push(
        coal_editor::console::Level::Error,
        "walk.lua:3: attempt to call a nil value".into(),
        Some(spot),
    );
    e.show_tab(coal_editor::Tab::Console);
    let mut h = harness(e);
    // The status bar repeats the last line; the console's line is the one above it.
    let line = h
        .get_all_by_label_contains("walk.lua:3")
        .min_by(|a, b| a.rect().min.y.total_cmp(&b.rect().min.y))
        .unwrap();
    line.click();
    h.run_steps(2);
    assert_eq!(h.state().state.doc.selection.primary(), Some(spot));
}

#[test]
fn the_camera_orbits_with_the_right_button_zooms_with_the_wheel_and_frames_the_selection() {
    let mut h = harness(editor());
    let rect = h.state().state.viewport_rect;
    let start = h.state().state.camera;
    let centre = rect.center();
    // Right drag: orbit.
    h.event(Event::PointerMoved(centre));
    h.step();
    h.event(Event::PointerButton {
        pos: centre,
        button: PointerButton::Secondary,
        pressed: true,
        modifiers: Modifiers::NONE,
    });
    h.step();
    for i in 1..=5 {
        h.event(Event::PointerMoved(centre + egui::vec2(10.0 * i as f32, 0.0)));
        h.step();
    }
    h.event(Event::PointerButton {
        pos: centre + egui::vec2(50.0, 0.0),
        button: PointerButton::Secondary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    h.run_steps(2);
    let orbited = h.state().state.camera;
    assert!((orbited.orbit.yaw - start.orbit.yaw).abs() > 0.1, "{start:?} -> {orbited:?}");
    assert_eq!(h.state().state.doc.selection.primary(), None, "a right drag does not pick");
    // The wheel: zoom in.
    h.event(Event::MouseWheel {
        unit: egui::MouseWheelUnit::Line,
        delta: egui::vec2(0.0, 3.0),
        modifiers: Modifiers::NONE,
        phase: egui::TouchPhase::Move,
    });
    h.run_steps(10);
    assert!(h.state().state.camera.orbit.distance < orbited.orbit.distance);
    // F frames the selection: the orbit target moves to its bounds' centre.
    let crate_ = entity(&h, "Crate");
    h.state_mut().state.doc.selection.set(Some(crate_));
    h.key_press(Key::F);
    h.run_steps(2);
    let b = h.state().state.doc.scene.world.get::<&coal_engine::scene::WorldBounds>(crate_).unwrap().0;
    let target = h.state().state.camera.orbit.target;
    assert!((target - (b.min + b.max) * 0.5).length() < 1e-4, "{target}");
    assert!(h.state().state.camera.camera().view_projection(1.5).is_finite());
}

#[test]
fn quitting_with_unsaved_changes_asks_first() {
    let mut h = harness(editor());
    let crate_ = entity(&h, "Crate");
    h.state_mut().state.doc.rename(crate_, "Changed").unwrap();
    h.key_press_modifiers(Modifiers::COMMAND, Key::Q);
    h.run();
    assert!(h.state().state.requests.is_empty(), "no quit before the user answers");
    assert!(h.query_by_label("Unsaved changes").is_some());
    h.get_by_label("Cancel").click();
    h.run();
    assert!(h.state().state.requests.is_empty());
    h.key_press_modifiers(Modifiers::COMMAND, Key::Q);
    h.run();
    h.get_by_label("Discard").click();
    h.run_steps(2);
    assert_eq!(h.state().state.requests, vec![coal_editor::ui::Request::Quit]);
}

#[test]
fn unsaved_changes_are_autosaved_to_the_recovery_file() {
    let dir = std::env::temp_dir().join(format!("coal-kittest-autosave-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let recovery = dir.join("recovery.scene.ron");
    let mut e = editor();
    e.state.recovery_path = Some(recovery.clone());
    e.state.autosave_interval = 0.0;
    let mut h = harness(e);
    h.run_steps(3);
    assert!(!recovery.exists(), "nothing to save while there are no changes");
    let crate_ = entity(&h, "Crate");
    h.state_mut().state.doc.rename(crate_, "Autosaved crate").unwrap();
    h.run_steps(3);
    let text = std::fs::read_to_string(&recovery).expect("the recovery file");
    assert!(text.contains("Autosaved crate"));
    assert!(h.state().state.doc.dirty(), "an autosave is not a save");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn scripts_see_the_keys_held_in_the_editor() {
    let mut h = harness(editor());
    h.key_down(Key::W);
    h.step();
    assert!(h.state().state.input.keys_down.contains(&"w".to_string()), "{:?}", h.state().state.input);
    assert!(h.state().state.input.keys_pressed.contains(&"w".to_string()));
    h.step();
    assert!(h.state().state.input.keys_pressed.is_empty(), "pressed only in the frame it went down");
    h.key_up(Key::W);
    h.step();
    assert!(h.state().state.input.keys_released.contains(&"w".to_string()));
    assert!(h.state().state.input.keys_down.is_empty());
}

#[test]
fn a_hundred_thousand_deep_chain_lists_in_the_tree_laying_out_only_the_rows_on_screen() {
    const DEPTH: usize = 100_000;
    let mut scene = coal_engine::scene::Scene::default();
    let mut last: Option<Entity> = None;
    for i in 0..DEPTH {
        let e = scene.spawn_node(Transform::IDENTITY, last).unwrap();
        let name = match i {
            0 => "Root".to_string(),
            _ if i == DEPTH - 1 => "Deepest".to_string(),
            _ => format!("Link {i}"),
        };
        let _ = scene.world.insert_one(e, Name(name));
        last = Some(e);
    }
    scene.propagate_transforms();
    let mut h = harness(Editor::new(Document::new(scene, None), Default::default()));
    // Nested collapsing scopes, one per level, would have overflowed the test thread's stack.
    assert!(h.query_by_label("Root").is_some());
    assert!(h.query_by_label("Link 3").is_some());
    assert!(h.query_by_label("Deepest").is_none(), "rows far below the panel are not laid out");
    h.get_by_label("Link 3").click();
    h.run_steps(2);
    assert_eq!(h.state().state.doc.selection.primary(), Some(entity(&h, "Link 3")));
}

fn selected(h: &Harness<'_, Editor>) -> Vec<Option<String>> {
    h.state().state.doc.selection.entities().iter().map(|&e| name_of(h, e)).collect()
}

#[test]
fn ctrl_and_shift_clicks_in_the_tree_select_several_and_the_inspector_edits_them_together() {
    let mut h = harness(editor());
    h.get_by_label("Crate").click();
    h.run_steps(2);
    h.get_by_label("Pillar").click_modifiers(Modifiers::COMMAND);
    h.run_steps(2);
    assert_eq!(selected(&h), [Some("Crate".into()), Some("Pillar".into())]);
    assert_eq!(
        h.state().state.doc.selection.primary(),
        Some(entity(&h, "Pillar")),
        "the last pick is active"
    );
    h.get_by_label("Crate").click_modifiers(Modifiers::COMMAND);
    h.run_steps(2);
    assert_eq!(selected(&h), [Some("Pillar".into())], "Ctrl-click takes a selected one out");
    // Shift selects the rows from the active one to the clicked one: Pillar, its child, Sun.
    h.get_by_label("Sun").click_modifiers(Modifiers::SHIFT);
    h.run_steps(2);
    assert_eq!(selected(&h), [Some("Pillar".into()), Some("Small box".into()), Some("Sun".into())]);

    // Two lamps: a drag on the intensity field sets it in both, one step; their ranges stay.
    h.get_by_label("Warm lamp").click();
    h.run_steps(2);
    h.get_by_label("Cool lamp").click_modifiers(Modifiers::COMMAND);
    h.run_steps(2);
    let (warm, cool) = (entity(&h, "Warm lamp"), entity(&h, "Cool lamp"));
    let light = |h: &Harness<'_, Editor>, e| *h.state().state.doc.scene.world.get::<&Light>(e).unwrap();
    let ranges = (light(&h, warm).range, light(&h, cool).range);
    let field = h.state().state.frame.widgets.iter().find(|(k, _)| *k == "light.intensity").map(|w| w.1);
    let field = field.expect("the intensity field is on screen");
    let steps = h.state().state.doc.undo_len();
    drag(&mut h, field, field + egui::vec2(60.0, 0.0));
    let (w, c) = (light(&h, warm), light(&h, cool));
    assert_eq!(w.intensity, c.intensity, "the edit reached both lamps");
    assert_eq!((w.range, c.range), ranges, "what was not touched stays as it was");
    assert_eq!(h.state().state.doc.undo_len(), steps + 1);
    assert_eq!(h.state().state.doc.undo_label(), Some("Intensity of 2 entities"));
}

#[test]
fn pasting_text_that_is_not_a_scene_file_changes_nothing_and_says_why() {
    let mut h = harness(editor());
    let (entities, steps) = (h.state().state.doc.scene.world.len(), h.state().state.doc.undo_len());
    for text in ["hello", "(version: 2, entities: [(id: 0, parent: Some(0)", "\u{0}\u{ffff}"] {
        h.event(Event::Paste(text.to_string()));
        h.run_steps(2);
    }
    let state = &h.state().state;
    assert_eq!((state.doc.scene.world.len(), state.doc.undo_len()), (entities, steps));
    let errors = state.console.entries().iter().filter(|l| l.text.starts_with("Paste: ")).count();
    assert_eq!(errors, 3, "one error line per refused paste");
}

#[test]
fn a_gltf_dragged_into_the_viewport_arrives_as_its_hierarchy_in_one_step_and_saves_by_reference() {
    let dir = std::env::temp_dir().join(format!("coal-panels-gltf-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/gltf/masked.gltf");
    std::fs::copy(&data, dir.join("masked.gltf")).unwrap();
    let scene_path = dir.join("floor.scene.ron");
    let text =
        "(version: 1, entities: [(id: 0, name: Some(\"Ground\"), transform: (scale: (20.0, 1.0, 20.0)), \
                render: Some((model: Plane)))])";
    std::fs::write(&scene_path, text).unwrap();
    let (mut scene, _) = coal_engine::scene_file::load_scene(&scene_path, &|_| {}).unwrap();
    scene.propagate_transforms();
    let mut e = Editor::new(Document::new(scene, Some(scene_path.clone())), Default::default());
    e.show_tab(coal_editor::Tab::Assets);
    let mut h = harness(e);
    let from = h.get_by_label_contains("masked.gltf").rect().center();
    let to = h.state().state.viewport_rect.center() + egui::vec2(0.0, 80.0);
    drop_model(&mut h, from, to);
    let state = &h.state().state;
    // Five nodes: fence, pane, ground quad, sun and camera, under no common root.
    assert_eq!(state.doc.scene.world.len(), 6, "{:?}", state.console.entries());
    assert_eq!(state.doc.undo_label(), Some("Add 5 entities"));
    let fence = entity(&h, "fence");
    let render = h.state().state.doc.state(fence).unwrap().render.expect("the fence draws");
    let model = &h.state().state.doc.scene.assets.models[render.model.0 as usize];
    assert!(matches!(&model.source, coal_engine::frame::ModelSource::GltfPart { .. }), "{:?}", model.source);
    assert!(h.state().state.doc.world_transform(fence).unwrap().is_finite());
    let saved = dir.join("saved.scene.ron");
    h.state_mut().state.save_as(saved.clone());
    let text = std::fs::read_to_string(&saved).expect("saved");
    assert!(text.contains("GltfMesh(\"masked.gltf\", \"fence\")"), "{text}");
    // One undo takes the whole hierarchy away.
    h.state_mut().state.doc.undo();
    assert_eq!(h.state().state.doc.scene.world.len(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_broken_model_dropped_in_the_viewport_says_why_and_changes_nothing() {
    let dir = std::env::temp_dir().join(format!("coal-panels-broken-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/gltf/truncated.glb");
    std::fs::copy(&data, dir.join("truncated.glb")).unwrap();
    let mut e = Editor::new(Document::new(coal_engine::scene::Scene::default(), None), Default::default());
    e.state.assets_root = dir.clone();
    e.show_tab(coal_editor::Tab::Assets);
    let mut h = harness(e);
    let from = h.get_by_label_contains("truncated.glb").rect().center();
    let to = h.state().state.viewport_rect.center();
    drop_model(&mut h, from, to);
    let state = &h.state().state;
    assert_eq!((state.doc.scene.world.len(), state.doc.undo_len()), (0, 0));
    let error = state
        .console
        .entries()
        .iter()
        .find(|l| l.text.contains("truncated.glb") && l.level == coal_editor::console::Level::Error);
    assert!(error.is_some(), "the console names the file: {:?}", state.console.entries());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_model_still_being_read_when_another_scene_opens_does_not_land_in_it() {
    let mut h = harness(editor());
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/gltf/masked.gltf");
    h.state_mut().state.add_gltf(&model, None);
    assert!(h.state().state.is_loading(), "the file is read on a thread of its own");
    h.state_mut().state.new_scene();
    for _ in 0..20 {
        std::thread::sleep(std::time::Duration::from_millis(10));
        h.step();
    }
    let state = &h.state().state;
    assert!(!state.is_loading());
    assert_eq!(state.doc.scene.world.len(), 0, "the new scene stays empty");
    assert!(
        state.console.entries().iter().any(|l| l.text.contains("not added")),
        "{:?}",
        state.console.entries()
    );
}
