//! assets/scripts/demo.lua builds the same scene as assets/demo.scene.ron, and animates its
//! warm lamp; the other example scripts run.

mod common;

use coal_engine::frame::{ModelSource, SceneAssets};
use coal_engine::scene::{CameraComponent, Light, LightKind, Name, Parent, Render, Scene, Transform};
use coal_engine::scene_file::load_scene;
use coal_lua::{build_scene_from_script_with, Input};
use common::*;
use glam::Vec3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn assets_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

/// Everything about an entity a scene file can say, keyed by name, with paths made canonical
/// (the script names them relative to assets/scripts/, the scene file to assets/).
#[derive(Debug, PartialEq)]
struct Entry {
    transform: [f32; 10],
    parent: Option<String>,
    render: Option<String>,
    light: Option<String>,
    camera: Option<CameraComponent>,
}

fn describe(scene: &Scene) -> BTreeMap<String, Entry> {
    let name_of = |e| scene.world.get::<&Name>(e).map(|n| n.0.clone()).ok();
    let mut out = BTreeMap::new();
    let mut query = scene.world.query::<(&Name, &Transform)>();
    for (e, (name, t)) in query.iter() {
        let mut transform = [0.0; 10];
        transform[..3].copy_from_slice(&t.translation.to_array());
        // q and -q are one rotation.
        let q = if t.rotation.w < 0.0 { -t.rotation } else { t.rotation };
        transform[3..7].copy_from_slice(&q.to_array());
        transform[7..].copy_from_slice(&t.scale.to_array());
        let entry = Entry {
            transform: transform.map(|x| (x * 1e4).round() / 1e4),
            parent: scene.world.get::<&Parent>(e).ok().and_then(|p| name_of(p.0)),
            render: scene.world.get::<&Render>(e).ok().map(|r| render(&scene.assets, &r)),
            light: scene.world.get::<&Light>(e).ok().map(|l| light(&l)),
            camera: scene.world.get::<&CameraComponent>(e).ok().map(|c| *c),
        };
        out.insert(name.0.clone(), entry);
    }
    out
}

fn canonical_source(source: &ModelSource) -> String {
    match source {
        ModelSource::File(p) => format!("File({})", canonical(p).display()),
        other => format!("{other:?}"),
    }
}

fn render(assets: &SceneAssets, r: &Render) -> String {
    let model = &assets.models[r.model.0 as usize];
    let meshes: Vec<usize> =
        model.parts.iter().map(|(m, _)| assets.meshes[m.0 as usize].vertices.len()).collect();
    let material = r.material_override.map(|m| {
        let m = &assets.materials[m.0 as usize];
        let texture = m.material.base_color_texture.as_deref().map(canonical);
        let texels = m.base_color_texture.map(|t| assets.textures[t].width);
        let p = &m.material;
        format!(
            "{:?} {} {} {:?} {:?} {texture:?} {texels:?}",
            p.base_color, p.metallic, p.roughness, p.emissive, p.light_model
        )
    });
    format!(
        "{} {meshes:?} {material:?} shadows {} {} visible {}",
        canonical_source(&model.source),
        r.casts_shadows,
        r.receives_shadows,
        r.visible
    )
}

fn light(l: &Light) -> String {
    // Range and cones mean nothing for a sun, cones nothing for a point light.
    let range = if l.kind == LightKind::Directional { 0.0 } else { l.range };
    let cones = if l.kind == LightKind::Spot { (l.inner_cone, l.outer_cone) } else { (0.0, 0.0) };
    format!("{:?} {:?} {} {range} {cones:?} {} {:?}", l.kind, l.color, l.intensity, l.casts_shadows, l.shadow)
}

#[test]
fn demo_lua_builds_the_demo_scene_file() {
    let (from_file, _) =
        load_scene(&assets_dir().join("demo.scene.ron"), &|_| {}).expect("the demo scene loads");
    let (from_lua, mut host) = build_scene_from_script_with(&assets_dir().join("scripts/demo.lua"), limits())
        .expect("demo.lua runs");
    assert!(host.take_warnings().is_empty());
    assert_eq!(from_lua.world.len(), from_file.world.len());
    let (lua, file) = (describe(&from_lua), describe(&from_file));
    assert_eq!(lua.keys().collect::<Vec<_>>(), file.keys().collect::<Vec<_>>());
    for (name, entry) in &file {
        assert_eq!(&lua[name], entry, "{name}");
    }
    assert_eq!(from_lua.environment, from_file.environment);
}

#[test]
fn the_demo_warm_lamp_circles_from_where_the_scene_file_puts_it() {
    let (mut scene, mut host) =
        build_scene_from_script_with(&assets_dir().join("scripts/demo.lua"), limits())
            .expect("demo.lua runs");
    let lamp = named(&scene, "Warm lamp");
    let start = Vec3::new(-1.4, 1.3, -1.2);
    assert_eq!(scene.world.get::<&Transform>(lamp).unwrap().translation, start);
    let centre = start - Vec3::new(0.6, 0.0, 0.0);
    let mut previous = start;
    for _ in 0..120 {
        frame_ok(&mut scene, &mut host);
        let p = scene.world.get::<&Transform>(lamp).unwrap().translation;
        assert!(((p - centre).length() - 0.6).abs() < 1e-4, "{p}");
        assert!((p.y - start.y).abs() < 1e-6);
        assert!(p.distance(previous) > 0.0, "it moves every frame");
        previous = p;
    }
    // Its world transform follows (the light the renderer sees moves).
    let world = scene.world.get::<&coal_engine::scene::WorldTransform>(lamp).unwrap().0;
    assert!(world.w_axis.truncate().abs_diff_eq(previous, 1e-5));
    let frame = scene.extract(1.0);
    assert!(frame
        .lights
        .iter()
        .any(|l| l.kind == LightKind::Point && l.position.abs_diff_eq(previous, 1e-5)));
}

#[test]
fn the_other_example_scripts_run() {
    let s = Scripts::new("examples");
    let scripts = assets_dir().join("scripts");
    let source = format!(
        r#"
        local dir = {dir:?}
        scene.spawn {{ name = "Spinner", script = dir .. "/spin.lua", params = {{ degrees_per_second = 90 }} }}
        scene.spawn {{ name = "Walker", script = dir .. "/walk.lua" }}
        scene.spawn {{ name = "Fountain", transform = {{ translation = {{0, 2, 0}} }}, script = dir .. "/fountain.lua",
                      params = {{ interval = 0.1 }} }}
        "#,
        dir = scripts.display().to_string()
    );
    let (mut scene, mut host) = build_ok(&s, &source);
    let walk = Input::default().with_key("w").with_key("d");
    let mut most_drops = 0;
    for _ in 0..120 {
        let update = host.update(&mut scene, 1.0 / 60.0, &walk);
        assert!(update.errors.is_empty(), "{:?}", update.errors);
        let drops = scene.world.query::<&Name>().iter().filter(|(_, n)| n.0 == "Drop").count();
        most_drops = most_drops.max(drops);
    }
    let t = |name| *scene.world.get::<&Transform>(named(&scene, name)).unwrap();
    // Two seconds at 90 degrees per second: half a turn.
    let spun = t("Spinner").rotation * Vec3::X;
    assert!(spun.abs_diff_eq(Vec3::NEG_X, 1e-3), "{spun}");
    // Two seconds at 2 m/s along -Z and +X.
    assert!(
        t("Walker").translation.abs_diff_eq(Vec3::new(4.0, 0.0, -4.0), 1e-3),
        "{}",
        t("Walker").translation
    );
    // Drops fall for about 0.64 s from 2 m, one every 0.1 s: several at a time, and they go.
    assert!(most_drops >= 4, "{most_drops}");
    let drops = scene.world.query::<&Name>().iter().filter(|(_, n)| n.0 == "Drop").count();
    assert!(drops <= most_drops && drops < 20, "{drops}");
}
