//! Saves that keep the file: an edit changes only its own lines.

use super::*;
use crate::scene::{Light, Name, Render, Transform};
use std::path::{Path, PathBuf};

fn assets_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("coal-save-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A shipped scene copied into a folder of its own, with links to the asset folders it names.
fn copy_of(name: &str, test: &str) -> (PathBuf, String) {
    let dir = temp_dir(test);
    let text = std::fs::read_to_string(assets_dir().join(name)).expect("shipped scene");
    for sub in ["spot", "hard", "scripts"] {
        std::os::unix::fs::symlink(assets_dir().join(sub), dir.join(sub)).expect("link");
    }
    let path = dir.join(name);
    std::fs::write(&path, &text).unwrap();
    (path, text)
}

fn load(path: &Path) -> LoadedScene {
    load_scene_file(path, &|_| {}).expect("loads")
}

/// Lines of `b` that are not matched to lines of `a` by a longest common subsequence, and
/// the number of lines of `a` left out: a line diff's two sides.
fn line_diff(a: &str, b: &str) -> (Vec<String>, usize) {
    let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    let mut lcs = vec![vec![0u32; b.len() + 1]; a.len() + 1];
    for i in (0..a.len()).rev() {
        for j in (0..b.len()).rev() {
            lcs[i][j] = if a[i] == b[j] { lcs[i + 1][j + 1] + 1 } else { lcs[i + 1][j].max(lcs[i][j + 1]) };
        }
    }
    let (mut i, mut j, mut added, mut removed) = (0, 0, Vec::new(), 0);
    while i < a.len() || j < b.len() {
        if i < a.len() && j < b.len() && a[i] == b[j] {
            i += 1;
            j += 1;
        } else if j < b.len() && (i == a.len() || lcs[i][j + 1] >= lcs[i + 1][j]) {
            added.push(b[j].to_string());
            j += 1;
        } else {
            removed += 1;
            i += 1;
        }
    }
    (added, removed)
}

fn save(loaded: &LoadedScene, path: &Path) -> String {
    save_scene_file(&loaded.scene, path, Some(&loaded.source), &SaveExtras::default()).expect("saves");
    std::fs::read_to_string(path).unwrap()
}

fn entity_named(scene: &crate::scene::Scene, name: &str) -> hecs::Entity {
    scene.world.query::<&Name>().iter().find(|(_, n)| n.0 == name).map(|(e, _)| e).expect("entity")
}

#[test]
fn saving_an_unchanged_scene_leaves_the_file_byte_for_byte_identical() {
    for name in ["demo.scene.ron", "hard_cases.scene.ron"] {
        let (path, text) = copy_of(name, &format!("unchanged-{name}"));
        let loaded = load(&path);
        assert_eq!(save(&loaded, &path), text, "{name}");
        assert!(!path.with_extension("ron.bak").exists(), "an unchanged save writes nothing");
    }
}

#[test]
fn one_edit_changes_only_its_own_line_and_the_version() {
    let (path, text) = copy_of("demo.scene.ron", "one-edit");
    let loaded = load(&path);
    let warm = entity_named(&loaded.scene, "Warm lamp");
    loaded.scene.world.get::<&mut Light>(warm).unwrap().intensity = 15.0;
    let saved = save(&loaded, &path);
    let (added, removed) = line_diff(&text, &saved);
    assert_eq!(added.len(), 2, "{added:#?}");
    assert_eq!(removed, 2);
    assert!(added.iter().any(|l| l.trim() == format!("version: {SCENE_VERSION},")), "{added:?}");
    assert!(added.iter().any(|l| l.contains("intensity: 15.0") && l.contains("kind: Point")), "{added:?}");
    // The header comment and the other entities' formatting are the file's own.
    assert!(saved.starts_with("// Coal's built-in demo scene"));
    let again = load(&path);
    let warm = entity_named(&again.scene, "Warm lamp");
    assert_eq!(again.scene.world.get::<&Light>(warm).unwrap().intensity, 15.0);
}

#[test]
fn a_duplicated_entity_adds_only_its_own_lines() {
    let (path, text) = copy_of("demo.scene.ron", "duplicate");
    let mut loaded = load(&path);
    let crate_ = entity_named(&loaded.scene, "Crate");
    let (t, r) = {
        let e = loaded.scene.world.entity(crate_).unwrap();
        (*e.get::<&Transform>().unwrap(), *e.get::<&Render>().unwrap())
    };
    loaded.scene.world.spawn((t, r, Name("Crate copy".into())));
    let saved = save(&loaded, &path);
    let (added, removed) = line_diff(&text, &saved);
    assert_eq!(removed, 1, "only the version line changes: {added:#?}");
    let entity_lines: Vec<&String> = added.iter().filter(|l| !l.contains("version:")).collect();
    assert!(entity_lines.len() <= 7, "{entity_lines:#?}");
    assert!(entity_lines.iter().any(|l| l.contains("\"Crate copy\"")));
    let again = load(&path);
    assert_eq!(again.scene.world.len(), loaded.scene.world.len());
    // Ids are kept: the copy got a new one, the others theirs.
    let copy = entity_named(&again.scene, "Crate copy");
    let max = again.source.ids.values().max().copied();
    assert_eq!(again.source.id_of(copy), max);
}

#[test]
fn a_deleted_entity_removes_only_its_own_lines() {
    let (path, text) = copy_of("demo.scene.ron", "delete");
    let mut loaded = load(&path);
    let crate_ = entity_named(&loaded.scene, "Crate");
    loaded.scene.world.despawn(crate_).unwrap();
    let saved = save(&loaded, &path);
    let (added, removed) = line_diff(&text, &saved);
    assert_eq!(added.len(), 1, "the version line: {added:#?}");
    assert!((5..=7).contains(&removed), "{removed} lines removed");
    assert!(!saved.contains("Crate"));
}

#[test]
fn a_field_at_its_default_is_removed_and_a_new_one_inserted_in_the_struct() {
    let (path, _) = copy_of("demo.scene.ron", "fields");
    let loaded = load(&path);
    let ground = entity_named(&loaded.scene, "Ground");
    loaded.scene.world.get::<&mut Render>(ground).unwrap().casts_shadows = true;
    loaded.scene.world.get::<&mut Render>(ground).unwrap().visible = false;
    let saved = save(&loaded, &path);
    let again = load(&path);
    let r = *again.scene.world.get::<&Render>(entity_named(&again.scene, "Ground")).unwrap();
    assert!(r.casts_shadows && !r.visible, "{saved}");
    assert!(!saved.contains("casts_shadows: false"));
}

#[test]
fn comments_and_a_byte_order_mark_survive_an_edit() {
    let dir = temp_dir("bom");
    let path = dir.join("s.scene.ron");
    let text = "\u{feff}// my scene\n(\n    version: 1, // old\n    entities: [\n        // the box\n        (id: 7, name: Some(\"Box\"), transform: (translation: (1.50, 0, 0))), // seven\n    ],\n)\n";
    std::fs::write(&path, text).unwrap();
    let loaded = load(&path);
    let e = entity_named(&loaded.scene, "Box");
    loaded.scene.world.get::<&mut Transform>(e).unwrap().translation.y = 2.0;
    let saved = save(&loaded, &path);
    assert!(saved.starts_with("\u{feff}// my scene\n"), "{saved}");
    assert!(saved.contains("// the box") && saved.contains("// seven") && saved.contains("// old"));
    assert!(saved.contains("(1.50, 2.0, 0)"), "only the changed number is rewritten: {saved}");
    assert!(saved.contains("id: 7"));
    assert_eq!(
        load(&path)
            .scene
            .world
            .get::<&Transform>(entity_named(&load(&path).scene, "Box"))
            .unwrap()
            .translation
            .y,
        2.0
    );
}

#[test]
fn a_version_one_file_loads_and_a_newer_version_is_refused_by_number() {
    let dir = temp_dir("versions");
    let path = dir.join("v.scene.ron");
    std::fs::write(&path, "(version: 1, entities: [(id: 0)])").unwrap();
    assert_eq!(load(&path).scene.world.len(), 1);
    std::fs::write(&path, "(version: 3, entities: [])").unwrap();
    let e = load_scene_file(&path, &|_| {}).err().expect("refused").to_string();
    assert!(e.contains("version 3") && e.contains("newer") && e.contains("v.scene.ron"), "{e}");
}

#[test]
fn scripts_and_render_settings_are_saved_and_loaded() {
    let dir = temp_dir("v2");
    let path = dir.join("s.scene.ron");
    std::fs::write(&path, "(version: 1, entities: [(id: 0, name: Some(\"A\")), (id: 1, name: Some(\"B\"))])")
        .unwrap();
    let loaded = load(&path);
    let (a, b) = (entity_named(&loaded.scene, "A"), entity_named(&loaded.scene, "B"));
    let mut settings = crate::settings::RenderSettings::default();
    settings.set("bloom=off").unwrap();
    settings.set("shadow_filter=pcss").unwrap();
    let script = |e: hecs::Entity, id: &dyn Fn(hecs::Entity) -> Option<u32>| {
        (e == a).then(|| ScriptAttachment {
            path: dir.join("scripts/spin.lua"),
            params: Some(ParamDoc::Table(vec![
                (ParamDoc::String("speed".into()), ParamDoc::Number(1.5)),
                (ParamDoc::String("target".into()), ParamDoc::Entity(id(b).unwrap())),
            ])),
        })
    };
    let extras = SaveExtras { settings: Some(&settings), script: &script };
    save_scene_file(&loaded.scene, &path, Some(&loaded.source), &extras).unwrap();
    let again = load(&path);
    assert_eq!(again.settings.get("bloom").map(String::as_str), Some("off"));
    assert_eq!(again.settings.get("shadow_filter").map(String::as_str), Some("pcss"));
    assert_eq!(again.scripts.len(), 1);
    let (e, s) = &again.scripts[0];
    assert_eq!(*e, entity_named(&again.scene, "A"));
    assert_eq!(s.path, dir.join("scripts/spin.lua"));
    let Some(ParamDoc::Table(t)) = &s.params else { panic!("{s:?}") };
    assert_eq!(t[1].1, ParamDoc::Entity(1));
    assert_eq!(again.entities[&1], entity_named(&again.scene, "B"));
    // Saving what was loaded changes nothing.
    let text = std::fs::read_to_string(&path).unwrap();
    let script_again = |e: hecs::Entity, _: &dyn Fn(hecs::Entity) -> Option<u32>| {
        again.scripts.iter().find(|(x, _)| *x == e).map(|(_, s)| s.clone())
    };
    let mut settings_again = crate::settings::RenderSettings::default();
    apply_settings(&mut settings_again, &again.settings);
    let extras = SaveExtras { settings: Some(&settings_again), script: &script_again };
    save_scene_file(&again.scene, &path, Some(&again.source), &extras).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
}

#[test]
fn a_new_file_is_written_in_the_shipped_style_and_loads_back() {
    let loaded = load(&copy_of("demo.scene.ron", "new-file").0);
    let dir = temp_dir("new-file-out");
    let text = scene_to_string(&loaded.scene, &dir).unwrap();
    assert!(text.contains("\n    entities: [\n        (\n            id: 0,\n"), "{text}");
    let path = dir.join("n.scene.ron");
    std::fs::write(&path, &text).unwrap();
    assert_eq!(load(&path).scene.world.len(), loaded.scene.world.len());
}

/// Saves `text` as a file of its own, unchanged, and returns what the save left in it.
fn saved_unchanged(test: &str, text: &str) -> String {
    let path = temp_dir(test).join("s.scene.ron");
    std::fs::write(&path, text).unwrap();
    save(&load(&path), &path)
}

#[test]
fn an_empty_entity_list_written_over_lines_saves_unchanged() {
    let text = "// Numericer_cone_degreesny pass.\n(\n    version: 1,\n    entities: [\n           ],\n)\n";
    assert_eq!(saved_unchanged("fuzz-empty", text), text);
}

#[test]
fn unicode_blanks_between_values_save_unchanged() {
    let text = "(\u{b}\u{b}\n    version: 1,\u{85}\u{2028}\n    entities: [\n        (\n            id: 0,\n                ),\n],\n)\n";
    assert_eq!(saved_unchanged("fuzz-blanks", text), text);
}

/// Writes `text`, loads it, moves every entity to `x` and saves: (the file, the saved text).
fn saved_with_every_x(test: &str, text: &str, x: f32) -> (PathBuf, String) {
    let path = temp_dir(test).join("s.scene.ron");
    std::fs::write(&path, text).unwrap();
    let loaded = load(&path);
    for (_, t) in loaded.scene.world.query::<&mut crate::scene::Transform>().iter() {
        t.translation.x = x;
    }
    let saved = save(&loaded, &path);
    (path, saved)
}

#[test]
fn ids_spelled_in_hex_octal_binary_or_with_separators_match_their_entities() {
    // Found by the fuzzer: `id: 0x2` was not matched to entity 2, which was appended again.
    let entity =
        |id: &str, x: f32| format!("        (id: {id}, transform: (translation: ({x:.1}, 0.0, 0.0))),\n");
    let ids = ["0x2", "0o3", "0b100", "1_0", "+7", "-0"];
    let body: String = ids.iter().map(|id| entity(id, 1.0)).collect();
    let text = format!("(\n    version: 2,\n    entities: [\n{body}    ],\n)\n");
    assert_eq!(saved_unchanged("ron-ints", &text), text);
    // An edit of entity 0x2 rewrites its value in place, nothing is appended.
    let (_, saved) = saved_with_every_x("ron-ints-edit", &text, 5.0);
    assert_eq!(saved.lines().count(), text.lines().count(), "{saved}");
    for id in ids {
        assert!(saved.contains(&format!("(id: {id}, transform: (translation: (5.0,")), "{id}: {saved}");
    }
}

#[test]
fn a_field_is_inserted_after_a_comma_that_stands_on_its_own_line() {
    // Found by the fuzzer: with the comma after a line break, the new field went before it and
    // the file had two commas in a row.
    for separator in ["\n,", " /* note */ ,", "\n// note\n,"] {
        let text =
            format!("(\n    version: 2,\n    entities: [\n        (\n            id: 0{separator})],\n)\n");
        let (path, saved) = saved_with_every_x("comma-line", &text, 1.0);
        let again = load(&path);
        let xs: Vec<f32> = again
            .scene
            .world
            .query::<&crate::scene::Transform>()
            .iter()
            .map(|(_, t)| t.translation.x)
            .collect();
        assert_eq!(xs, [1.0], "{separator:?}:\n{saved}");
    }
}

#[test]
fn raw_identifier_field_names_save_unchanged() {
    // Found by the fuzzer: `r#id` was not read as the entity's id, so the entity was appended again.
    let text = "(\n    version: 2,\n    entities: [\n        (r#id: 0, r#name: Some(\"A\")),\n        (id: 1),\n    ],\n)\n";
    assert_eq!(saved_unchanged("raw-ident", text), text);
}
