//! The scene API, one behaviour per test: what scripts can read and write, and when their
//! writes reach the world.

mod common;

use coal_engine::frame::ModelSource;
use coal_engine::scene::{
    CameraComponent, Light, LightKind, Name, Parent, Render, ShadowFilter, Transform, TrsAnimation,
};
use coal_lua::{ErrorKind, Input, Phase};
use common::*;
use glam::{Quat, Vec3};

fn close(a: Vec3, b: Vec3) -> bool {
    a.abs_diff_eq(b, 1e-5)
}

#[test]
fn spawn_with_a_table_sets_every_component() {
    let s = Scripts::new("spawn_table");
    let (scene, _host) = build_ok(
        &s,
        r#"
        local lamp = scene.spawn { name = "Lamp" }
        scene.spawn {
          name = "Box",
          parent = lamp,
          transform = { translation = {1, 2, 3}, rotation = {0, 0.7071068, 0, 0.7071068}, scale = {2, 2, 2} },
          render = { model = assets.cube(), casts_shadows = false, visible = true },
          light = { kind = "spot", color = {1, 0.5, 0.25}, intensity = 4, range = 6,
                    inner_cone_degrees = 10, outer_cone_degrees = 20, casts_shadows = true,
                    shadow = { resolution = 1024, filter = "pcss", source_size = 0.5 } },
          camera = { fov_y_degrees = 60, near = 0.1, active = false },
          animation = { rotation_rate = {0, 1, 0} },
        }
        "#,
    );
    let e = named(&scene, "Box");
    let lamp = named(&scene, "Lamp");
    let t = *scene.world.get::<&Transform>(e).unwrap();
    assert!(close(t.translation, Vec3::new(1.0, 2.0, 3.0)));
    assert!(t.rotation.abs_diff_eq(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2), 1e-5));
    assert!(close(t.scale, Vec3::splat(2.0)));
    assert_eq!(scene.world.get::<&Parent>(e).unwrap().0, lamp);
    let r = *scene.world.get::<&Render>(e).unwrap();
    assert!(!r.casts_shadows && r.receives_shadows && r.visible);
    assert_eq!(scene.assets.models[r.model.0 as usize].source, ModelSource::Cube);
    let l = *scene.world.get::<&Light>(e).unwrap();
    assert_eq!(l.kind, LightKind::Spot);
    assert!(close(l.color, Vec3::new(1.0, 0.5, 0.25)));
    assert_eq!((l.intensity, l.range, l.casts_shadows), (4.0, 6.0, true));
    assert!((l.inner_cone - 10f32.to_radians()).abs() < 1e-6);
    assert!((l.outer_cone - 20f32.to_radians()).abs() < 1e-6);
    assert_eq!((l.shadow.resolution, l.shadow.filter, l.shadow.source_size), (1024, ShadowFilter::Pcss, 0.5));
    let c = *scene.world.get::<&CameraComponent>(e).unwrap();
    assert!((c.fov_y - 60f32.to_radians()).abs() < 1e-6 && c.near == 0.1 && !c.active);
    let a = *scene.world.get::<&TrsAnimation>(e).unwrap();
    assert_eq!(a.rotation_rate, Vec3::Y);
    // Propagation ran before the build returned: the child sits under its parent.
    let world = scene.world.get::<&coal_engine::scene::WorldTransform>(e).unwrap().0;
    assert!(close(world.w_axis.truncate(), Vec3::new(1.0, 2.0, 3.0)));
}

#[test]
fn spawn_takes_a_name_or_nothing() {
    let s = Scripts::new("spawn_name");
    let (scene, _host) = build_ok(
        &s,
        r#"
        local a = scene.spawn("Alpha")
        local b = scene.spawn()
        assert(a.name == "Alpha" and b.name == nil)
        assert(select('#', b:position()) == 3)
        "#,
    );
    assert_eq!(scene.world.len(), 2);
    let alpha = named(&scene, "Alpha");
    assert_eq!(*scene.world.get::<&Transform>(alpha).unwrap(), Transform::IDENTITY);
}

#[test]
fn component_fields_read_back_what_was_written_in_the_same_update() {
    let s = Scripts::new("read_back");
    build_ok(
        &s,
        r#"
        local e = scene.spawn()
        e.transform = { translation = {1, 2, 3} }
        local t = e.transform
        assert(t.translation[1] == 1 and t.translation[3] == 3 and t.scale[2] == 1 and t.rotation[4] == 1)
        e.light = { kind = "point", intensity = 2 }
        assert(e.light.kind == "point" and e.light.intensity == 2 and e.light.shadow.filter == "pcf3x3")
        e.camera = { fov_y_degrees = 50 }
        assert(math.abs(e.camera.fov_y_degrees - 50) < 1e-4 and e.camera.active)
        e.animation = { translation_rate = {0, 1, 0} }
        assert(e.animation.translation_rate[2] == 1)
        local cube = assets.cube()
        e.render = { model = cube }
        assert(e.render.model == cube and e.render.casts_shadows and e.render.material == nil)
        e.name = "Renamed"
        assert(e.name == "Renamed")
        "#,
    );
}

#[test]
fn writing_a_table_patches_only_the_fields_it_names() {
    let s = Scripts::new("patch");
    let (scene, _host) = build_ok(
        &s,
        r#"
        local e = scene.spawn { name = "L", light = { kind = "point", color = {0, 1, 0}, range = 3 } }
        e.light = { intensity = 5 }
        e.transform = { translation = {4, 0, 0} }
        e.transform = { scale = {2, 2, 2} }
        "#,
    );
    let e = named(&scene, "L");
    let l = *scene.world.get::<&Light>(e).unwrap();
    assert_eq!((l.kind, l.color, l.range, l.intensity), (LightKind::Point, Vec3::Y, 3.0, 5.0));
    let t = *scene.world.get::<&Transform>(e).unwrap();
    assert_eq!((t.translation, t.scale), (Vec3::new(4.0, 0.0, 0.0), Vec3::splat(2.0)));
}

#[test]
fn nil_removes_a_component() {
    let s = Scripts::new("remove");
    let (scene, _host) = build_ok(
        &s,
        r#"
        local e = scene.spawn { name = "X", light = {}, camera = {}, animation = {} }
        e.light = nil
        e.camera = nil
        assert(e.light == nil and not e:has("light") and not e:has("camera") and e:has("animation"))
        "#,
    );
    let e = named(&scene, "X");
    assert!(scene.world.get::<&Light>(e).is_err());
    assert!(scene.world.get::<&CameraComponent>(e).is_err());
    assert!(scene.world.get::<&TrsAnimation>(e).is_ok());
}

#[test]
fn unknown_fields_and_bad_values_are_errors_that_name_them() {
    let s = Scripts::new("unknown");
    let cases = [
        ("scene.spawn().light = { intensty = 1 }", "intensty"),
        ("scene.spawn { colour = {1, 1, 1} }", "colour"),
        ("scene.spawn().light = { kind = 'laser' }", "laser"),
        ("scene.spawn().render = { visible = true }", "needs a model"),
        ("scene.spawn():set_position(0, 0/0, 0)", "not a finite number"),
        ("scene.spawn().transform = { rotation = {0, 0, 0, 0} }", "zero quaternion"),
        ("assets.material { roughnes = 1 }", "roughnes"),
        ("scene.spawn().frobnicate = 1", "frobnicate"),
    ];
    for (source, expected) in cases {
        let e = build(&s, source).err().unwrap_or_else(|| panic!("`{source}` should fail"));
        assert_eq!(e.kind, ErrorKind::Runtime, "{source}: {e}");
        assert!(e.message.contains(expected), "`{source}`: '{}' should mention {expected}", e.message);
    }
}

#[test]
fn find_and_find_all_see_names_given_in_this_update_and_before() {
    let s = Scripts::new("find");
    let (mut scene, mut host) = build_ok(
        &s,
        r#"
        scene.spawn("Twin")
        scene.spawn("Twin")
        local solo = scene.spawn("Solo")
        assert(scene.find("Solo") == solo)
        assert(#scene.find_all("Twin") == 2)
        assert(scene.find("Nobody") == nil)
        function update()
          local solo = scene.find("Solo")
          solo.name = "Renamed"
          assert(scene.find("Solo") == nil and scene.find("Renamed") == solo)
          assert(#scene.find_all("Twin") == 2 and #scene.entities() == 3)
        end
        "#,
    );
    frame_ok(&mut scene, &mut host);
    named(&scene, "Renamed");
}

#[test]
fn using_a_despawned_entity_is_a_lua_error_not_a_crash() {
    let s = Scripts::new("despawned");
    build_ok(
        &s,
        r#"
        local e = scene.spawn("Gone")
        e:despawn()
        assert(not e:alive())
        for _, use in ipairs {
          function() return e:position() end,
          function() e:set_position(1, 2, 3) end,
          function() return e.light end,
          function() e.name = "x" end,
          function() e:despawn() end,
          function() scene.spawn().parent = e end,
        } do
          local ok, err = pcall(use)
          assert(not ok and tostring(err):find("does not exist"), tostring(err))
        end
        assert(scene.find("Gone") == nil)
        local other = scene.spawn("Other")
        scene.despawn(other)
        assert(not other:alive() and not pcall(scene.despawn, other))
        "#,
    );
}

#[test]
fn entities_despawned_from_rust_fail_the_script_that_uses_them_and_nothing_else() {
    let s = Scripts::new("rust_despawn");
    let (mut scene, mut host) = build_ok(
        &s,
        r#"
        target = scene.spawn("Target")
        function update() target:translate(1, 0, 0) end
        "#,
    );
    frame_ok(&mut scene, &mut host);
    let target = named(&scene, "Target");
    scene.world.despawn(target).unwrap();
    let update = frame(&mut scene, &mut host);
    assert_eq!(update.errors.len(), 1);
    let e = &update.errors[0];
    assert_eq!((e.kind, e.phase), (ErrorKind::Runtime, Phase::Update));
    assert!(e.message.contains("does not exist"), "{e}");
    // The failing update is stopped, not retried every frame.
    assert!(frame(&mut scene, &mut host).errors.is_empty());
}

#[test]
fn parent_sets_the_hierarchy_and_refuses_cycles() {
    let s = Scripts::new("parent");
    let (scene, _host) = build_ok(
        &s,
        r#"
        local a = scene.spawn { name = "A", transform = { translation = {0, 1, 0} } }
        local b = scene.spawn { name = "B", transform = { translation = {0, 1, 0} } }
        local c = scene.spawn("C")
        b.parent = a
        c.parent = b
        assert(c.parent == b and b.parent == a and a.parent == nil)
        local ok, err = pcall(function() a.parent = c end)
        assert(not ok and err:find("cycle"), err)
        ok, err = pcall(function() a.parent = a end)
        assert(not ok and err:find("cycle"), err)
        local kids = a:children()
        assert(#kids == 1 and kids[1] == b)
        c.parent = nil
        assert(#b:children() == 0)
        "#,
    );
    let (a, b, c) = (named(&scene, "A"), named(&scene, "B"), named(&scene, "C"));
    assert_eq!(scene.world.get::<&Parent>(b).unwrap().0, a);
    assert!(scene.world.get::<&Parent>(c).is_err());
    assert!(scene.world.get::<&Parent>(a).is_err());
    let world_b = scene.world.get::<&coal_engine::scene::WorldTransform>(b).unwrap().0;
    assert!(close(world_b.w_axis.truncate(), Vec3::new(0.0, 2.0, 0.0)));
}

#[test]
fn transform_methods_move_turn_scale_and_aim() {
    let s = Scripts::new("transform_methods");
    let (scene, _host) = build_ok(
        &s,
        r#"
        local e = scene.spawn("E")
        e:set_position(1, 2, 3)
        e:translate(1, 0, 0)
        local x, y, z = e:position()
        assert(x == 2 and y == 2 and z == 3)
        e:set_scale(1, 2, 3)
        assert(select(2, e:scale()) == 2)
        e:set_rotation(0, 0, 0, 2)     -- normalised
        local _, _, _, w = e:rotation()
        assert(w == 1)
        e:rotate(0, 1, 0, math.pi / 2)
        local aim = scene.spawn("Aim")
        aim:set_position(0, 5, 0)
        aim:look_at(0, 0, 0)
        "#,
    );
    let t = *scene.world.get::<&Transform>(named(&scene, "E")).unwrap();
    assert_eq!(t.translation, Vec3::new(2.0, 2.0, 3.0));
    assert_eq!(t.scale, Vec3::new(1.0, 2.0, 3.0));
    assert!(t.rotation.abs_diff_eq(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2), 1e-5));
    let aim = *scene.world.get::<&Transform>(named(&scene, "Aim")).unwrap();
    // Lights and cameras look along -Z: after look_at it must point straight down.
    assert!(close(aim.rotation * Vec3::NEG_Z, Vec3::NEG_Y), "{:?}", aim.rotation * Vec3::NEG_Z);
}

#[test]
fn world_position_is_where_the_last_propagation_put_the_entity() {
    let s = Scripts::new("world_position");
    let (mut scene, mut host) = build_ok(
        &s,
        r#"
        local parent = scene.spawn { transform = { translation = {10, 0, 0} } }
        child = scene.spawn { parent = parent, transform = { translation = {1, 0, 0} } }
        function update()
          local x = child:world_position()
          assert(x == 11, x)
          seen = true
        end
        "#,
    );
    frame_ok(&mut scene, &mut host);
}

#[test]
fn primitives_and_obj_files_are_loaded_once_relative_to_the_script() {
    let s = Scripts::new("assets");
    s.write("models/tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let (scene, _host) = build_ok(
        &s,
        r#"
        assert(assets.cube() == assets.cube())
        assert(assets.plane() ~= assets.sphere())
        local tri = assets.obj("models/tri.obj")
        assert(tri == assets.obj("models/tri.obj") and tri.name == "tri.obj")
        local lo, hi = tri:bounds()
        assert(lo[1] == 0 and hi[1] == 1 and hi[2] == 1)
        scene.spawn { name = "Tri", render = { model = tri } }
        local ok, err = pcall(assets.obj, "models/missing.obj")
        assert(not ok and err:find("missing.obj"), err)
        "#,
    );
    assert_eq!(scene.assets.models.len(), 4);
    let r = *scene.world.get::<&Render>(named(&scene, "Tri")).unwrap();
    assert_eq!(
        scene.assets.models[r.model.0 as usize].source,
        ModelSource::File(s.dir.join("models/tri.obj"))
    );
}

#[test]
fn materials_come_from_tables_and_missing_textures_fall_back_with_a_warning() {
    let s = Scripts::new("materials");
    let texture = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/spot/spot_texture.png");
    let source = format!(
        r#"
        local textured = assets.material {{ name = "Spot", base_color_texture = {texture:?}, roughness = 0.25 }}
        local plain = assets.material {{ base_color = {{0.5, 0.25, 1}}, metallic = 2, light_model = "blinn_phong",
                                        emissive = {{1, 0, 0}}, normal_texture = "nowhere.png" }}
        scene.spawn {{ name = "A", render = {{ model = assets.cube(), material = textured }} }}
        scene.spawn {{ name = "B", render = {{ model = assets.cube(), material = plain }} }}
        "#
    );
    let (scene, mut host) = build_ok(&s, &source);
    let material = |name| {
        let r = *scene.world.get::<&Render>(named(&scene, name)).unwrap();
        scene.assets.materials[r.material_override.unwrap().0 as usize].clone()
    };
    let a = material("A");
    assert_eq!((a.material.name.as_str(), a.material.roughness), ("Spot", 0.25));
    let texture = &scene.assets.textures[a.base_color_texture.unwrap()];
    assert_eq!((texture.width, texture.height), (1024, 1024));
    let b = material("B");
    assert_eq!(b.material.base_color, [0.5, 0.25, 1.0, 1.0]);
    assert_eq!(b.material.metallic, 1.0, "clamped");
    assert_eq!(b.material.light_model, coal_engine::LightModel::BlinnPhong);
    assert_eq!(b.material.emissive, [1.0, 0.0, 0.0]);
    assert!(b.normal_texture.is_some(), "the fallback texture stands in");
    let warnings = host.take_warnings();
    assert!(warnings.iter().any(|w| w.contains("nowhere.png")), "{warnings:?}");
}

#[test]
fn gltf_models_spawn_once_and_materials_take_alpha_modes_and_every_slot() {
    let s = Scripts::new("gltf");
    let gltf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/gltf/masked.gltf");
    let texture = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/gltf/orm.png");
    let source = format!(
        r#"
        local fence = assets.gltf({gltf:?})
        assert(assets.gltf({gltf:?}) == fence, "loaded once")
        scene.spawn {{ name = "Fence", render = {{ model = fence }} }}
        local leaf = assets.material {{ alpha_mode = "mask", alpha_cutoff = 0.25, double_sided = true,
                                       occlusion_texture = {texture:?}, metallic_roughness_texture = {texture:?} }}
        local glass = assets.material {{ base_color = {{1, 1, 1, 0.5}} }}
        scene.spawn {{ name = "Leaf", render = {{ model = assets.cube(), material = leaf }} }}
        scene.spawn {{ name = "Glass", render = {{ model = assets.cube(), material = glass }} }}
        local ok, err = pcall(assets.material, {{ alpha_mode = "see-through" }})
        assert(not ok and err:find("see%-through"), err)
        local ok, err = pcall(assets.gltf, "missing.glb")
        assert(not ok and err:find("missing.glb"), err)
        "#
    );
    let (scene, _) = build_ok(&s, &source);
    let r = *scene.world.get::<&Render>(named(&scene, "Fence")).unwrap();
    let model = &scene.assets.models[r.model.0 as usize];
    assert_eq!(model.parts.len(), 3, "fence, pane and ground, baked into one model");
    let material = |name| {
        let r = *scene.world.get::<&Render>(named(&scene, name)).unwrap();
        scene.assets.materials[r.material_override.unwrap().0 as usize].clone()
    };
    let leaf = material("Leaf");
    assert_eq!(leaf.material.alpha_mode, coal_engine::material::AlphaMode::Mask { cutoff: 0.25 });
    assert!(leaf.material.double_sided);
    assert!(leaf.occlusion_texture.is_some() && leaf.occlusion_texture == leaf.metallic_roughness_texture);
    assert_eq!(material("Glass").material.alpha_mode, coal_engine::material::AlphaMode::Blend);
}

#[test]
fn time_reads_the_frame_delta_the_elapsed_time_and_the_frame_count() {
    let s = Scripts::new("time");
    let (mut scene, mut host) = build_ok(
        &s,
        r#"
        assert(time.frame() == 0 and time.elapsed() == 0)
        function update(dt)
          assert(dt == time.delta())
          print(time.frame(), time.elapsed(), dt)
        end
        "#,
    );
    host.update(&mut scene, 0.5, &Input::default());
    host.update(&mut scene, 0.25, &Input::default());
    assert_eq!(log(&mut host), ["1\t0.5\t0.5", "2\t0.75\t0.25"]);
}

#[test]
fn input_reads_the_snapshot_the_host_passes_in() {
    let s = Scripts::new("input");
    let (mut scene, mut host) = build_ok(
        &s,
        r#"
        function update()
          local x, y = input.mouse_position()
          local dx, dy = input.mouse_delta()
          print(input.key_down("W"), input.key_pressed("w"), input.key_released("w"), input.key_down("space"),
                x, y, dx, dy, input.mouse_down("left"), input.mouse_pressed("right"), input.scroll())
        end
        "#,
    );
    let input = Input {
        mouse_position: [10.0, 20.0],
        mouse_delta: [1.0, -2.0],
        buttons_down: vec!["left".into()],
        scroll: 1.5,
        ..Input::default()
    }
    .with_key("w");
    host.update(&mut scene, 0.1, &input);
    host.update(&mut scene, 0.1, &Input::default());
    assert_eq!(
        log(&mut host),
        [
            "true\ttrue\tfalse\tfalse\t10.0\t20.0\t1.0\t-2.0\ttrue\tfalse\t1.5",
            "false\tfalse\tfalse\tfalse\t0.0\t0.0\t0.0\t0.0\tfalse\tfalse\t0.0"
        ]
    );
}

#[test]
fn log_and_print_reach_the_host_with_their_script_and_level() {
    let s = Scripts::new("log");
    let (_scene, mut host) =
        build_ok(&s, "print('a', 1, nil) log.warn('careful') log.error('bad') log.debug('d')");
    let lines = host.take_log();
    let got: Vec<_> = lines.iter().map(|l| (l.level, l.message.as_str())).collect();
    use coal_lua::LogLevel::*;
    assert_eq!(got, [(Info, "a\t1\tnil"), (Warn, "careful"), (Error, "bad"), (Debug, "d")]);
    assert_eq!(lines[0].script, canonical(&s.dir.join("scene.lua")));
}

#[test]
fn the_environment_is_read_and_patched() {
    let s = Scripts::new("environment");
    let (scene, _host) = build_ok(
        &s,
        "scene.set_environment { background = {1, 0, 0} } assert(scene.environment().background[1] == 1)",
    );
    assert_eq!(scene.environment.background, Vec3::X);
    assert_eq!(scene.environment.sky_ambient, coal_engine::scene::Environment::default().sky_ambient);
}

#[test]
fn edits_made_in_update_are_applied_at_the_end_of_the_update() {
    let s = Scripts::new("deferred");
    let (mut scene, mut host) = build_ok(
        &s,
        r#"
        box = scene.spawn { name = "Box" }
        function update()
          box:set_position(5, 0, 0)
          scene.spawn("New")
        end
        "#,
    );
    let count = scene.world.len();
    let b = named(&scene, "Box");
    host.run_scripts(&mut scene, 0.1, &Input::default());
    // The scripts ran, but the world is as it was: the edits wait in the command queue.
    assert_eq!(scene.world.get::<&Transform>(b).unwrap().translation, Vec3::ZERO);
    assert!(!host.commands().is_empty());
    let report = scene.update_with(0.1, host.commands(), |_, _| {});
    assert!(report.applied_commands >= 2);
    assert_eq!(scene.world.get::<&Transform>(b).unwrap().translation, Vec3::new(5.0, 0.0, 0.0));
    assert_eq!(scene.world.len(), count + 1);
    named(&scene, "New");
}

#[test]
fn entity_scripts_get_start_once_and_update_every_frame_with_their_own_globals() {
    let s = Scripts::new("lifecycle");
    s.write(
        "counter.lua",
        r#"
        count = 0
        function start() print("start", entity.name, params.step) end
        function update(dt)
          count = count + params.step
          entity:set_position(count, 0, 0)
        end
        "#,
    );
    let (mut scene, mut host) = build_ok(
        &s,
        r#"
        scene.spawn { name = "One", script = "counter.lua", params = { step = 1 } }
        scene.spawn { name = "Ten", script = "counter.lua", params = { step = 10 } }
        "#,
    );
    for _ in 0..3 {
        frame_ok(&mut scene, &mut host);
    }
    let mut lines = log(&mut host);
    lines.sort();
    assert_eq!(lines, ["start\tOne\t1", "start\tTen\t10"]);
    let x = |name| scene.world.get::<&Transform>(named(&scene, name)).unwrap().translation.x;
    assert_eq!((x("One"), x("Ten")), (3.0, 30.0));
    assert_eq!(host.instance_count(), 3, "two entity instances and the scene script");
}

#[test]
fn script_components_attach_and_detach_from_lua_and_from_rust() {
    let s = Scripts::new("attach");
    let spin = s.write("spin.lua", "function update(dt) entity:translate(1, 0, 0) end");
    let (mut scene, mut host) = build_ok(
        &s,
        r#"
        a = scene.spawn("A")
        a:attach_script("spin.lua")
        b = scene.spawn { name = "B", script = "spin.lua" }
        assert(b.script:find("spin.lua"))
        function update()
          if time.frame() == 2 then a:detach_script() b.script = nil end
        end
        "#,
    );
    let rust = scene.world.spawn((Transform::IDENTITY, coal_lua::Script::new(&spin)));
    for _ in 0..4 {
        frame_ok(&mut scene, &mut host);
    }
    let x = |e| scene.world.get::<&Transform>(e).unwrap().translation.x;
    // Detached during frame 2's update: those moves land, later frames' do not.
    assert_eq!((x(named(&scene, "A")), x(named(&scene, "B")), x(rust)), (2.0, 2.0, 4.0));
    assert_eq!(host.instance_count(), 2);
}

#[test]
fn handles_are_the_same_userdata_for_the_same_entity() {
    let s = Scripts::new("handles");
    build_ok(
        &s,
        r#"
        local e = scene.spawn("Same")
        assert(rawequal(scene.find("Same"), e))
        local set = { [e] = true }
        assert(set[scene.find_all("Same")[1]])
        assert(tostring(e):find("Same") and type(e.id) == "number")
        "#,
    );
}

#[test]
fn quat_helpers_return_four_numbers() {
    let s = Scripts::new("quat");
    let (scene, _host) = build_ok(
        &s,
        r#"
        scene.spawn("Yaw"):set_rotation(quat.from_euler(0, 90, 0))
        scene.spawn("Axis"):set_rotation(quat.from_axis_angle(1, 0, 0, 90))
        scene.spawn { name = "Down", transform = { rotation = { quat.look_along(0, -1, 0) } } }
        "#,
    );
    let r = |name| scene.world.get::<&Transform>(named(&scene, name)).unwrap().rotation;
    assert!(r("Yaw").abs_diff_eq(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2), 1e-5));
    assert!(r("Axis").abs_diff_eq(Quat::from_rotation_x(std::f32::consts::FRAC_PI_2), 1e-5));
    assert!(close(r("Down") * Vec3::NEG_Z, Vec3::NEG_Y));
}

#[test]
fn names_set_from_lua_are_components() {
    let s = Scripts::new("names");
    let (scene, _host) =
        build_ok(&s, "local e = scene.spawn() e.name = 'Named' e.name = nil e.name = 'Again'");
    let e = named(&scene, "Again");
    assert_eq!(scene.world.get::<&Name>(e).unwrap().0, "Again");
}
