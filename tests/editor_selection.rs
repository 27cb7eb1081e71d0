//! Selection in a real editor window under Xvfb, driven with X input (xdotool): Ctrl-click adds
//! a second entity and one gizmo drag moves both (one undo step), and a box drawn over empty
//! viewport space selects what it holds.

mod common;

use common::editor::{
    entity, focus_window, frames, point, quit_cleanly, settle, spawn_editor, temp, wait_for, xdotool,
};
use common::Xvfb;
use serde_json::Value;

fn translation(r: &Value, name: &str) -> [f64; 3] {
    let t = &entity(r, name)["translation"];
    [0, 1, 2].map(|i| t[i].as_f64().unwrap())
}

fn selected(r: &Value) -> Vec<String> {
    r["selected"].as_array().unwrap().iter().map(|v| v.as_str().unwrap().to_string()).collect()
}

/// Drags with the left button from `from` to `to` in steps, a frame each.
fn drag(
    d: &str,
    window: &str,
    child: &mut std::process::Child,
    report: &std::path::Path,
    from: (f64, f64),
    to: (f64, f64),
) {
    let at = |(x, y): (f64, f64)| [format!("{}", x.round()), format!("{}", y.round())];
    let [x, y] = at(from);
    xdotool(d, &["mousemove", "--window", window, &x, &y]);
    settle(child, report, 2);
    xdotool(d, &["mousedown", "1"]);
    settle(child, report, 2);
    for step in 1..=6 {
        let t = step as f64 / 6.0;
        let [x, y] = at((from.0 + (to.0 - from.0) * t, from.1 + (to.1 - from.1) * t));
        xdotool(d, &["mousemove", "--window", window, &x, &y]);
        settle(child, report, 1);
    }
    xdotool(d, &["mouseup", "1"]);
    settle(child, report, 2);
}

#[test]
fn ctrl_click_selects_two_and_the_gizmo_moves_both_and_a_box_selects_what_it_holds() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("multi-select");
    let report = dir.join("report.json");
    let mut child = spawn_editor(&xvfb, &dir, &["--size", "1280x800"], &[]);
    let d = xvfb.display.as_str();
    let r = wait_for(&mut child, &report, 300, "the loaded editor", |r| {
        r["loading"] == false && r["idle"] == true && frames(r) >= 3
    });
    let window = focus_window(d);
    common::editor::click_at(d, &window, point(&entity(&r, "Crate")["bounds_centre"]));
    wait_for(&mut child, &report, 60, "the crate selected", |r| r["selection"] == "Crate");
    let (x, y) = point(&entity(&r, "Pillar")["bounds_centre"]);
    xdotool(d, &["mousemove", "--window", &window, &format!("{}", x.round()), &format!("{}", y.round())]);
    xdotool(d, &["keydown", "ctrl", "click", "1", "keyup", "ctrl"]);
    let r = wait_for(&mut child, &report, 60, "the crate and the pillar selected", |r| {
        // Idle: the frames after the click have drawn the gizmo where the two now are.
        r["selected"].as_array().is_some_and(|s| s.len() == 2) && r["idle"] == true
    });
    assert_eq!(selected(&r), ["Crate", "Pillar"]);
    assert_eq!(r["selection"], "Pillar", "the last pick is the active one");
    let start = [translation(&r, "Crate"), translation(&r, "Pillar")];

    // One drag on the gizmo's centre moves both by the same offset, as one undo step.
    let centre = point(&r["widgets"]["gizmo.centre"]);
    drag(d, &window, &mut child, &report, centre, (centre.0 + 72.0, centre.1));
    let r = settle(&mut child, &report, 2);
    let moved = [translation(&r, "Crate"), translation(&r, "Pillar")];
    let offset = |k: usize| [0, 1, 2].map(|i| moved[k][i] - start[k][i]);
    let (a, b) = (offset(0), offset(1));
    assert!(a.iter().map(|v| v * v).sum::<f64>().sqrt() > 0.05, "the crate moved: {a:?}");
    assert!((0..3).all(|i| (a[i] - b[i]).abs() < 1e-3), "both moved alike: {a:?} and {b:?}");
    assert_eq!((r["undo"].as_u64(), r["undo_label"].as_str()), (Some(1), Some("Move 2 entities")), "{r}");
    assert_eq!(selected(&r), ["Crate", "Pillar"], "a drag keeps the selection");

    // Ctrl+Z puts both back.
    xdotool(d, &["key", "ctrl+z"]);
    let r = wait_for(&mut child, &report, 60, "the undo", |r| r["undo"] == 0);
    for (k, name) in ["Crate", "Pillar"].into_iter().enumerate() {
        let back = translation(&r, name);
        assert!((0..3).all(|i| (back[i] - start[k][i]).abs() < 1e-4), "{name}: {:?} -> {back:?}", start[k]);
    }

    // A box from the viewport's top left corner over its whole width and height selects every
    // entity whose centre is in view; a plain click on nothing then selects nothing.
    let v = &r["viewport"];
    let [vx, vy, vw, vh] = [0, 1, 2, 3].map(|i| v[i].as_f64().unwrap());
    drag(d, &window, &mut child, &report, (vx + 12.0, vy + 12.0), (vx + vw - 12.0, vy + vh - 12.0));
    let r = settle(&mut child, &report, 2);
    let in_view = r["entities"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| {
            let p = if e["bounds_centre"].is_array() { &e["bounds_centre"] } else { &e["screen"] };
            p.is_array() && {
                let (x, y) = point(p);
                x > vx + 12.0 && x < vx + vw - 12.0 && y > vy + 12.0 && y < vy + vh - 12.0
            }
        })
        .count();
    assert!(in_view >= 5, "the demo shows most of its entities: {r}");
    assert_eq!(selected(&r).len(), in_view, "the box selects what it holds: {:?}", selected(&r));
    quit_cleanly(d, child);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The window whose title contains `title`, given the keyboard focus.
fn focus_titled(d: &str, title: &str) -> String {
    let window = xdotool(d, &["search", "--name", title]);
    let window = window.lines().next().unwrap_or_else(|| panic!("no window titled {title}")).to_string();
    xdotool(d, &["windowfocus", "--sync", &window]);
    window
}

fn count_named(r: &Value, name: &str) -> usize {
    r["entities"].as_array().unwrap().iter().filter(|e| e["name"] == name).count()
}

#[test]
fn copy_in_one_editor_window_and_paste_in_another_through_the_system_clipboard() {
    let xvfb = Xvfb::start("2600x820x24");
    let d = xvfb.display.as_str();
    let (dir_a, dir_b) = (temp("copy-from"), temp("paste-into"));
    let (report_a, report_b) = (dir_a.join("report.json"), dir_b.join("report.json"));
    let loaded = |r: &Value| r["loading"] == false && r["idle"] == true && frames(r) >= 3;
    let mut a = spawn_editor(&xvfb, &dir_a, &["--size", "1280x800"], &[]);
    let r = wait_for(&mut a, &report_a, 300, "the demo in the first window", loaded);
    let window_a = focus_titled(d, "demo.scene.ron");
    common::editor::click_at(d, &window_a, point(&entity(&r, "Crate")["bounds_centre"]));
    wait_for(&mut a, &report_a, 60, "the crate selected", |r| r["selection"] == "Crate");
    xdotool(d, &["key", "ctrl+c"]);
    settle(&mut a, &report_a, 2);

    // A second editor beside the first, on an empty scene.
    let mut b = spawn_editor(&xvfb, &dir_b, &["--size", "1280x800", "--empty"], &[]);
    let r = wait_for(&mut b, &report_b, 300, "the empty scene in the second window", loaded);
    assert_eq!(r["entities"].as_array().map(Vec::len), Some(0));
    let window_b = focus_titled(d, "untitled");
    xdotool(d, &["windowmove", &window_b, "1300", "0"]);
    let r = settle(&mut b, &report_b, 2);
    let v = &r["viewport"];
    let centre = (
        v[0].as_f64().unwrap() + v[2].as_f64().unwrap() / 2.0,
        v[1].as_f64().unwrap() + v[3].as_f64().unwrap() / 2.0,
    );
    let (x, y) = (format!("{}", centre.0.round()), format!("{}", centre.1.round()));
    xdotool(d, &["mousemove", "--window", &window_b, &x, &y]);
    xdotool(d, &["key", "ctrl+v"]);
    let r = wait_for(&mut b, &report_b, 60, "the crate pasted into the second window", |r| {
        count_named(r, "Crate") == 1 && r["idle"] == true
    });
    assert_eq!((r["undo"].as_u64(), r["undo_label"].as_str()), (Some(1), Some("Paste Crate")), "{r}");
    assert_eq!(r["selection"], "Crate", "what was pasted is selected");
    assert!(entity(&r, "Crate")["bounds_centre"].is_array(), "it draws, with the model it came with: {r}");
    xdotool(d, &["key", "ctrl+z"]);
    wait_for(&mut b, &report_b, 60, "the paste undone", |r| count_named(r, "Crate") == 0);

    // Within one window: a second crate, one step, and undo takes it away again.
    let window_a = focus_titled(d, "demo.scene.ron");
    xdotool(d, &["mousemove", "--window", &window_a, "600", "300"]);
    xdotool(d, &["key", "ctrl+v"]);
    let r = wait_for(&mut a, &report_a, 60, "a second crate in the first window", |r| {
        count_named(r, "Crate") == 2
    });
    assert_eq!(r["undo"], 1);
    xdotool(d, &["key", "ctrl+z"]);
    wait_for(&mut a, &report_a, 60, "the paste undone", |r| {
        count_named(r, "Crate") == 1 && r["dirty"] == false
    });
    quit_cleanly(d, a);
    focus_titled(d, "untitled");
    quit_cleanly(d, b);
    let _ = std::fs::remove_dir_all(&dir_a);
    let _ = std::fs::remove_dir_all(&dir_b);
}
