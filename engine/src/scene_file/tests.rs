use super::*;
use crate::scene::{Light, Name, Parent, Render, Transform};
use std::path::Path;

fn assets_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

fn no_progress(_: &LoadProgress) {}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("coal-scene-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

#[test]
fn demo_scene_loads_with_every_component_kind() {
    let (scene, warnings) =
        load_scene(&assets_dir().join("demo.scene.ron"), &no_progress).expect("demo loads");
    assert!(warnings.is_empty(), "{warnings:?}");
    let names: Vec<String> = scene.world.query::<&Name>().iter().map(|(_, n)| n.0.clone()).collect();
    assert!(names.iter().any(|n| n == "Spot"), "{names:?}");
    let lights: Vec<Light> = scene.world.query::<&Light>().iter().map(|(_, l)| *l).collect();
    assert_eq!(lights.len(), 4);
    assert!(lights.iter().all(|l| l.casts_shadows));
    assert_eq!(scene.world.query::<&Parent>().iter().count(), 1);
    assert!(scene.world.query::<&Render>().iter().count() >= 5);
    assert!(scene.assets.textures.len() == 1, "Spot's texture is loaded once");
}

#[test]
fn save_then_load_gives_an_equal_scene() {
    let (scene, _) = load_scene(&assets_dir().join("demo.scene.ron"), &no_progress).expect("demo loads");
    // Saved elsewhere, asset paths are rewritten relative to the new folder.
    let dir = temp_dir("roundtrip");
    let path = dir.join("copy.scene.ron");
    save_scene(&scene, &path).expect("save");
    let (again, warnings) = load_scene(&path, &no_progress).expect("reload");
    assert!(warnings.is_empty(), "{warnings:?}");
    let a = scene_to_doc(&scene, &dir).expect("doc");
    let b = scene_to_doc(&again, &dir).expect("doc");
    assert_eq!(a, b);
    assert_eq!(scene.world.len(), again.world.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn save_is_atomic_and_leaves_no_temporary_file() {
    let (scene, _) = load_scene(&assets_dir().join("demo.scene.ron"), &no_progress).expect("demo loads");
    let dir = temp_dir("atomic");
    let path = dir.join("s.scene.ron");
    std::fs::write(&path, "old contents").unwrap();
    save_scene(&scene, &path).expect("save");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    files.sort();
    assert_eq!(files, ["s.scene.ron", "s.scene.ron.bak"], "only the file and the backup of the old one");
    assert!(std::fs::read_to_string(&path).unwrap().contains(&format!("version: {SCENE_VERSION}")));
    assert_eq!(std::fs::read_to_string(dir.join("s.scene.ron.bak")).unwrap(), "old contents");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn syntax_error_names_line_and_column() {
    let text = "(\n    version: 1,\n    entities: [\n        (id: 0, transform: (translation: (1.0, 2.0)),\n    ],\n)\n";
    let err = load_scene_str(text, Path::new("broken.scene.ron"), Path::new("."), &no_progress)
        .err()
        .expect("must fail");
    let SceneFileError::Syntax { line, column, .. } = &err else { panic!("{err}") };
    assert_eq!(*line, 4, "{err}");
    assert!(*column > 1);
    assert!(err.to_string().starts_with("broken.scene.ron:4:"), "{err}");
}

#[test]
fn unknown_field_is_an_error_not_ignored() {
    let text = "(version: 1, entities: [(id: 0, colour: (1.0, 0.0, 0.0))])";
    let err =
        load_scene_str(text, Path::new("s.ron"), Path::new("."), &no_progress).err().expect("must fail");
    assert!(err.to_string().contains("colour"), "{err}");
}

#[test]
fn missing_model_fails_the_whole_load_naming_the_file() {
    let text = "(version: 1, entities: [(id: 0, render: Some((model: Cube))), (id: 1, render: Some((model: Obj(\"nope/missing.obj\"))))])";
    let err =
        load_scene_str(text, Path::new("s.ron"), Path::new("/tmp"), &no_progress).err().expect("must fail");
    assert!(err.to_string().contains("missing.obj"), "{err}");
}

#[test]
fn missing_texture_loads_with_a_fallback_and_a_warning() {
    let text = "(version: 1, entities: [(id: 0, render: Some((model: Cube, material: Some((base_color_texture: Some(\"gone.png\"))))))])";
    let (scene, warnings) =
        load_scene_str(text, Path::new("s.ron"), Path::new("/tmp"), &no_progress).expect("loads");
    assert_eq!(warnings.len(), 1);
    assert!(warnings[0].contains("gone.png"), "{warnings:?}");
    assert_eq!(scene.assets.textures[0].name, crate::texture::fallback_texture().name);
}

#[test]
fn parent_cycles_and_dangling_parents_are_refused() {
    for (text, expect) in [
        ("(version: 1, entities: [(id: 0, parent: Some(1)), (id: 1, parent: Some(0))])", "ancestor"),
        ("(version: 1, entities: [(id: 0, parent: Some(7))])", "does not exist"),
        ("(version: 1, entities: [(id: 0), (id: 0)])", "twice"),
        ("(version: 9, entities: [])", "version"),
    ] {
        let err = load_scene_str(text, Path::new("s.ron"), Path::new("."), &no_progress).err().expect(text);
        assert!(err.to_string().contains(expect), "{text}: {err}");
    }
}

#[test]
fn progress_reports_every_asset_file_with_bytes() {
    let calls = std::sync::Mutex::new(Vec::new());
    let record = |p: &LoadProgress| calls.lock().unwrap().push(p.clone());
    load_scene(&assets_dir().join("demo.scene.ron"), &record).expect("loads");
    let calls = calls.into_inner().unwrap();
    // Spot's OBJ and its texture.
    assert_eq!(calls.len(), 2, "{calls:?}");
    let last = calls.iter().max_by_key(|p| p.files_done).unwrap();
    assert_eq!((last.files_done, last.files_total), (2, 2));
    assert_eq!(last.bytes_done, last.bytes_total);
    assert!(last.bytes_total > 300_000);
}

#[test]
fn rotation_that_is_not_a_rotation_becomes_identity_with_a_warning() {
    let text = "(version: 1, entities: [(id: 0, transform: (rotation: (0.0, 0.0, 0.0, 0.0)))])";
    let (scene, warnings) =
        load_scene_str(text, Path::new("s.ron"), Path::new("."), &no_progress).expect("loads");
    assert_eq!(warnings.len(), 1);
    let (_, t) = scene.world.query::<&Transform>().iter().map(|(e, t)| (e, *t)).next().unwrap();
    assert_eq!(t.rotation, glam::Quat::IDENTITY);
}

#[test]
fn relative_paths_walk_up_and_down() {
    use super::save::relative_path;
    assert_eq!(relative_path(Path::new("/a/b/c.obj"), Path::new("/a/d")), "../b/c.obj");
    assert_eq!(relative_path(Path::new("/a/b/c.obj"), Path::new("/a/b")), "c.obj");
    assert_eq!(relative_path(Path::new("assets/x/../spot/s.obj"), Path::new("assets")), "spot/s.obj");
}

#[test]
fn a_skybox_survives_save_and_load_and_a_wrong_face_count_is_an_error() {
    let dir = temp_dir("skybox");
    let faces = ["px", "nx", "py", "ny", "pz", "nz"];
    for f in faces {
        image::RgbaImage::from_pixel(2, 2, image::Rgba([10, 20, 30, 255]))
            .save(dir.join(format!("{f}.png")))
            .unwrap();
    }
    let list = faces.map(|f| format!("\"{f}.png\"")).join(", ");
    let text = format!("(version: 1, environment: (sky_ambient: (0.1, 0.1, 0.1), ground_ambient: (0.0, 0.0, 0.0), background: (0.0, 0.0, 0.0), skybox: Some(Cube([{list}]))), entities: [])");
    let path = dir.join("sky.scene.ron");
    std::fs::write(&path, &text).unwrap();
    let (scene, warnings) = load_scene(&path, &no_progress).expect("loads");
    assert!(warnings.is_empty(), "{warnings:?}");
    let sky = scene.assets.skybox.as_ref().expect("decoded");
    assert_eq!((sky.width, sky.height), (8, 4));
    let copy = dir.join("copy.scene.ron");
    save_scene(&scene, &copy).expect("save");
    let (again, _) = load_scene(&copy, &no_progress).expect("reload");
    assert_eq!(again.environment.skybox, scene.environment.skybox);
    let five = text.replace(", \"nz.png\"", "");
    std::fs::write(&path, five).unwrap();
    let e = load_scene(&path, &no_progress).err().expect("five faces are an error");
    assert!(e.to_string().contains("6 faces") && e.to_string().contains("sky.scene.ron"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Entities with these parents, through the file format (so new optional fields need no edit).
fn entity_docs(parents: impl Iterator<Item = Option<u32>>) -> Vec<EntityDoc> {
    let mut text = String::from("(version: 1, entities: [");
    for (id, parent) in parents.enumerate() {
        match parent {
            Some(p) => text.push_str(&format!("(id: {id}, parent: Some({p})),")),
            None => text.push_str(&format!("(id: {id}),")),
        }
    }
    text.push_str("])");
    ron::from_str::<SceneDoc>(&text).expect("a document").entities
}

#[test]
fn checking_a_hundred_thousand_deep_chain_follows_each_parent_link_once() {
    const DEPTH: u32 = 100_000;
    let chain = entity_docs((0..DEPTH).map(|i| i.checked_sub(1)));
    // Walking to the root from every entity would take DEPTH * (DEPTH - 1) / 2 steps.
    assert_eq!(super::load::check_hierarchy(&chain), Ok(DEPTH as usize - 1));
    // Listed leaf first, the first walk covers the whole chain and every later one stops at once.
    let leaf_first: Vec<EntityDoc> = chain.iter().rev().cloned().collect();
    assert_eq!(super::load::check_hierarchy(&leaf_first), Ok(DEPTH as usize - 1));
    let siblings = entity_docs((0..DEPTH).map(|i| (i > 0).then_some(0)));
    assert_eq!(super::load::check_hierarchy(&siblings), Ok(DEPTH as usize - 1));
    // A loop closed at the top of the long chain is still found.
    let mut looped = chain;
    looped[0].parent = Some(DEPTH - 1);
    let error = super::load::check_hierarchy(&looped).unwrap_err();
    assert!(error.contains("own ancestor"), "{error}");
}

#[test]
fn a_missing_parent_further_up_the_chain_is_refused() {
    // Entity 0's parent exists; its grandparent does not. Walking up from entity 0 before
    // entity 1 was checked used to index the missing id and panic.
    let error = super::load::check_hierarchy(&entity_docs([Some(1), Some(5)].into_iter())).unwrap_err();
    assert!(error.contains("does not exist"), "{error}");
}

#[test]
fn every_material_slot_alpha_mode_and_double_sided_survive_save_and_load() {
    let dir = temp_dir("material-slots");
    for name in ["c.png", "n.png", "mr.png", "ao.png", "e.png"] {
        image::save_buffer(dir.join(name), &[200, 100, 50, 128], 1, 1, image::ExtendedColorType::Rgba8)
            .unwrap();
    }
    let text = r#"(version: 1, entities: [
        (id: 0, render: Some((model: Cube, material: Some((base_color_texture: Some("c.png"),
            normal_texture: Some("n.png"), metallic_roughness_texture: Some("mr.png"),
            occlusion_texture: Some("ao.png"), emissive_texture: Some("e.png"),
            alpha_mode: Some(Mask(0.3)), double_sided: true))))),
        (id: 1, render: Some((model: Cube, material: Some((base_color: (1, 1, 1, 0.5)))))),
        (id: 2, render: Some((model: Cube, material: Some((base_color: (1, 1, 1, 0.5), alpha_mode: Some(Opaque)))))),
    ])"#;
    let path = dir.join("slots.scene.ron");
    std::fs::write(&path, text).unwrap();
    let (scene, warnings) = load_scene(&path, &no_progress).expect("loads");
    assert!(warnings.is_empty(), "{warnings:?}");
    let material = |id: usize| {
        let mut q = scene.world.query::<&crate::scene::Render>();
        let renders: Vec<_> = q.iter().map(|(_, r)| r.material_override.unwrap()).collect();
        scene.assets.materials[renders[id].0 as usize].clone()
    };
    let m = material(0);
    assert_eq!(m.material.alpha_mode, crate::material::AlphaMode::Mask { cutoff: 0.3 });
    assert!(m.material.double_sided);
    use crate::texture::ColorSpace;
    let space = |t: Option<usize>| scene.assets.textures[t.expect("a texture")].color_space;
    assert_eq!(space(m.base_color_texture), ColorSpace::Srgb);
    assert_eq!(space(m.emissive_texture), ColorSpace::Srgb);
    for t in [m.normal_texture, m.metallic_roughness_texture, m.occlusion_texture] {
        assert_eq!(space(t), ColorSpace::Linear);
    }
    // Alpha below 1 without a mode blends, as files written before alpha modes meant; an
    // explicit Opaque stays opaque.
    assert_eq!(material(1).material.alpha_mode, crate::material::AlphaMode::Blend);
    assert_eq!(material(2).material.alpha_mode, crate::material::AlphaMode::Opaque);
    let saved = dir.join("saved.scene.ron");
    save_scene(&scene, &saved).unwrap();
    let (again, _) = load_scene(&saved, &no_progress).expect("reloads");
    assert_eq!(scene_to_doc(&scene, &dir).unwrap(), scene_to_doc(&again, &dir).unwrap());
    let saved_text = std::fs::read_to_string(&saved).unwrap();
    assert!(saved_text.contains("Mask(0.3)") && saved_text.contains("occlusion_texture"), "{saved_text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_obj_with_map_d_is_masked_with_the_mask_in_its_base_colour_alpha() {
    let dir = temp_dir("map-d");
    image::save_buffer(
        dir.join("leaf.png"),
        &[[0, 200, 0, 255]; 4].concat(),
        2,
        2,
        image::ExtendedColorType::Rgba8,
    )
    .unwrap();
    // A grey mask, opaque on the left column only.
    let mask = [[255, 255, 255, 255], [0, 0, 0, 255], [255, 255, 255, 255], [0, 0, 0, 255]].concat();
    image::save_buffer(dir.join("leaf_mask.png"), &mask, 2, 2, image::ExtendedColorType::Rgba8).unwrap();
    std::fs::write(dir.join("leaf.mtl"), "newmtl leaf\nKd 1 1 1\nmap_Kd leaf.png\nmap_d leaf_mask.png\n")
        .unwrap();
    std::fs::write(
        dir.join("leaf.obj"),
        "mtllib leaf.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl leaf\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    let path = dir.join("leaf.scene.ron");
    std::fs::write(&path, "(version: 1, entities: [(id: 0, render: Some((model: Obj(\"leaf.obj\"))))])")
        .unwrap();
    let (scene, warnings) = load_scene(&path, &no_progress).expect("loads");
    assert!(warnings.is_empty(), "{warnings:?}");
    let m = &scene.assets.materials[0];
    assert_eq!(m.material.alpha_mode, crate::material::AlphaMode::Mask { cutoff: 0.5 });
    let base = &scene.assets.textures[m.base_color_texture.expect("the merged texture")];
    let texels: Vec<[u8; 4]> = base.mips[0].chunks_exact(4).map(|t| [t[0], t[1], t[2], t[3]]).collect();
    assert_eq!(texels, [[0, 200, 0, 255], [0, 200, 0, 0], [0, 200, 0, 255], [0, 200, 0, 0]]);
    let _ = std::fs::remove_dir_all(&dir);
}
