//! Hot reload: a script file that changes on disk is reloaded at the next frame, keeping the
//! entity's components and the script's own globals; a broken version keeps the previous one
//! running. Changes are made visible by moving the file's modification time, never by waiting.

mod common;

use coal_engine::scene::{Light, Render, Transform};
use coal_lua::{ErrorKind, Phase};
use common::*;

fn x(scene: &coal_engine::scene::Scene, name: &str) -> f32 {
    scene.world.get::<&Transform>(named(scene, name)).unwrap().translation.x
}

const COUNT_BY_ONE: &str =
    "count = count or 0\nfunction update()\n  count = count + 1\n  entity:set_position(count, 0, 0)\nend\n";

#[test]
fn a_changed_file_is_reloaded_at_the_next_frame_and_keeps_its_state() {
    let s = Scripts::new("reload");
    s.write("counter.lua", COUNT_BY_ONE);
    let (mut scene, mut host) = build_ok(
        &s,
        "scene.spawn { name = 'A', script = 'counter.lua', light = { kind = 'point', intensity = 7 } }
         scene.spawn { name = 'B', script = 'counter.lua' }",
    );
    for _ in 0..3 {
        frame_ok(&mut scene, &mut host);
    }
    assert_eq!((x(&scene, "A"), x(&scene, "B")), (3.0, 3.0));
    s.change(
        "counter.lua",
        "count = count or 0
         function update() count = count + 10 entity:set_position(count, 0, 0) end
         function on_reload() print('reloaded at', count) end",
    );
    frame_ok(&mut scene, &mut host);
    // Each instance kept its own count and ran the new update in the very frame of the change.
    assert_eq!((x(&scene, "A"), x(&scene, "B")), (13.0, 13.0));
    assert_eq!(log(&mut host), ["reloaded at\t3", "reloaded at\t3"]);
    // The entity's components are untouched by the reload.
    assert_eq!(scene.world.get::<&Light>(named(&scene, "A")).unwrap().intensity, 7.0);
    frame_ok(&mut scene, &mut host);
    assert_eq!(x(&scene, "A"), 23.0);
}

#[test]
fn a_broken_file_keeps_the_previous_version_running_until_it_is_fixed() {
    let s = Scripts::new("broken_reload");
    s.write("counter.lua", COUNT_BY_ONE);
    let (mut scene, mut host) = build_ok(&s, "scene.spawn { name = 'A', script = 'counter.lua' }");
    frame_ok(&mut scene, &mut host);
    s.change("counter.lua", "count = count or 0\nfunction update()\n  count = count +\nend\n");
    let errors = frame(&mut scene, &mut host).errors;
    assert_eq!(errors.len(), 1, "{errors:?}");
    let e = &errors[0];
    assert_eq!((e.kind, e.phase, e.line), (ErrorKind::Syntax, Phase::Reload, Some(4)));
    assert_eq!(e.script, canonical(&s.dir.join("counter.lua")));
    // The old version ran this frame and goes on; the error is not repeated.
    assert_eq!(x(&scene, "A"), 2.0);
    frame_ok(&mut scene, &mut host);
    assert_eq!(x(&scene, "A"), 3.0);
    s.change("counter.lua", "count = count or 0\nfunction update()\n  count = count + 100\n  entity:set_position(count, 0, 0)\nend\n");
    frame_ok(&mut scene, &mut host);
    assert_eq!(x(&scene, "A"), 103.0);
}

#[test]
fn a_script_stopped_by_an_error_runs_again_after_its_file_changes() {
    let s = Scripts::new("resume_after_fix");
    s.write(
        "flaky.lua",
        "count = count or 0\nfunction update()\n  count = count + 1\n  if count == 2 then error('second frame') end\n  entity:set_position(count, 0, 0)\nend\n",
    );
    let (mut scene, mut host) = build_ok(&s, "scene.spawn { name = 'A', script = 'flaky.lua' }");
    frame_ok(&mut scene, &mut host);
    let errors = frame(&mut scene, &mut host).errors;
    assert_eq!((errors.len(), errors[0].line), (1, Some(4)));
    frame_ok(&mut scene, &mut host);
    assert_eq!(x(&scene, "A"), 1.0, "stopped after the error");
    s.write("flaky.lua", COUNT_BY_ONE);
    s.change("flaky.lua", COUNT_BY_ONE);
    frame_ok(&mut scene, &mut host);
    // Its globals survived the error and the reload: the count goes on from 2.
    assert_eq!(x(&scene, "A"), 3.0);
}

#[test]
fn a_deleted_file_is_reported_once_and_its_last_version_keeps_running() {
    let s = Scripts::new("deleted");
    let path = s.write("counter.lua", COUNT_BY_ONE);
    let (mut scene, mut host) = build_ok(&s, "scene.spawn { name = 'A', script = 'counter.lua' }");
    frame_ok(&mut scene, &mut host);
    std::fs::remove_file(&path).unwrap();
    let errors = frame(&mut scene, &mut host).errors;
    assert_eq!(errors.len(), 1);
    assert_eq!((errors[0].kind, errors[0].phase), (ErrorKind::Io, Phase::Reload));
    frame_ok(&mut scene, &mut host);
    assert_eq!(x(&scene, "A"), 3.0);
    s.change("counter.lua", COUNT_BY_ONE);
    frame_ok(&mut scene, &mut host);
    assert_eq!(x(&scene, "A"), 4.0);
}

#[test]
fn an_unchanged_file_is_not_reloaded() {
    let s = Scripts::new("unchanged");
    s.write("once.lua", "print('top level') function update() end");
    let (mut scene, mut host) = build_ok(&s, "scene.spawn { script = 'once.lua' }");
    for _ in 0..5 {
        frame_ok(&mut scene, &mut host);
    }
    assert_eq!(log(&mut host), ["top level"]);
}

#[test]
fn a_changed_scene_script_is_re_run_onto_the_entities_it_spawned() {
    let s = Scripts::new("scene_reload");
    let v1 = r#"
        local cube = assets.cube()
        scene.spawn { name = "Box", render = { model = cube, material = assets.material { base_color = {1, 0, 0} } } }
        scene.spawn { name = "Lamp", light = { kind = "point" } }
        frames = frames or 0
        function update() frames = frames + 1 end
    "#;
    let (mut scene, mut host) = build_ok(&s, v1);
    let the_box = named(&scene, "Box");
    let lamp = named(&scene, "Lamp");
    frame_ok(&mut scene, &mut host);
    frame_ok(&mut scene, &mut host);
    let v2 = r#"
        local cube = assets.cube()
        scene.spawn { name = "Box", render = { model = cube, material = assets.material { base_color = {0, 0, 1} } } }
        scene.spawn { name = "Crate", render = { model = cube } }
        frames = frames or 0
        function update() frames = frames + 1 print(frames) end
    "#;
    s.change("scene.lua", v2);
    let update = frame_ok(&mut scene, &mut host);
    assert!(update.assets_changed, "a new material: the renderer must upload again");
    // The same entity, with the new material; the lamp's spawn is gone, so the lamp is; the
    // crate is new; the script's globals were kept.
    assert_eq!(named(&scene, "Box"), the_box);
    let r = *scene.world.get::<&Render>(the_box).unwrap();
    let material = &scene.assets.materials[r.material_override.unwrap().0 as usize].material;
    assert_eq!(material.base_color, [0.0, 0.0, 1.0, 1.0]);
    assert!(!scene.world.contains(lamp));
    let crate_ = named(&scene, "Crate");
    assert!(scene.world.get::<&Light>(crate_).is_err());
    assert_eq!(log(&mut host), ["3"]);
}
