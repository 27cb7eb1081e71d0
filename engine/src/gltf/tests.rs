use super::*;
use crate::frame::{GltfPart, ModelSource};
use crate::light::LightKind;
use crate::texture::ColorSpace;
use glam::{Quat, Vec3};
use std::path::PathBuf;

/// The files `tests/data/gltf/make_gltf.py` writes.
fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/gltf").join(name)
}

fn load(name: &str) -> GltfModel {
    load_gltf(&data(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn refusal(name: &str) -> String {
    let message = load_gltf(&data(name)).expect_err(name).to_string();
    assert!(message.contains(name), "the message must name the file: {message}");
    message
}

#[test]
fn textured_cube_maps_every_slot_each_in_its_colour_space() {
    let model = load("textured.gltf");
    assert_eq!(model.meshes.len(), 1);
    let mesh = &model.meshes[0];
    assert_eq!((mesh.vertices.len(), mesh.triangle_count()), (24, 12));
    crate::mesh::test_support::assert_mesh_valid(mesh);
    crate::mesh::test_support::assert_counter_clockwise(mesh);
    let m = &model.materials[0];
    assert_eq!((m.material.metallic, m.material.roughness), (0.25, 0.75));
    assert_eq!(
        m.material.emissive,
        [0.0, 0.0, 0.1],
        "the emissive factor times KHR_materials_emissive_strength"
    );
    let base = &model.textures[m.base_color_texture.expect("a base colour texture")];
    assert_eq!((base.width, base.height, base.color_space), (8, 8, ColorSpace::Srgb));
    assert_eq!(&base.mips[0][..4], &[255, 0, 0, 255], "the top-left texel is red");
    let space = |t: Option<usize>| model.textures[t.expect("a texture")].color_space;
    assert_eq!(space(m.normal_texture), ColorSpace::Linear);
    assert_eq!(space(m.metallic_roughness_texture), ColorSpace::Linear);
    assert_eq!(space(m.occlusion_texture), ColorSpace::Linear);
    assert_eq!(space(m.emissive_texture), ColorSpace::Srgb);
    // One image (orm.png) serves both metallic-roughness and occlusion: decoded once.
    assert_eq!(m.metallic_roughness_texture, m.occlusion_texture);
    assert_eq!(model.textures.len(), 4);
    assert!(
        !model.warnings.iter().any(|w| w.contains("material features")),
        "every slot is imported: {:?}",
        model.warnings
    );
}

#[test]
fn pbr_suite_reads_uv_set_1_vertex_colours_samplers_and_texture_transforms() {
    use crate::frame::TextureSlot;
    use crate::texture::sampling::{Filter, Wrap};
    let model = load("pbr.gltf");
    assert!(model.warnings.is_empty(), "KHR_texture_transform is implemented: {:?}", model.warnings);
    let [sphere, cube, quad] = [0, 1, 2].map(|i| &model.materials[i]);
    assert_eq!(sphere.material.normal_scale, 1.5);
    assert!(sphere.metallic_roughness_texture.is_some());
    // The cube reads its occlusion from UV set 1 and has vertex colours.
    assert_eq!(cube.sampling(TextureSlot::Occlusion).uv_set, 1);
    assert_eq!(cube.sampling(TextureSlot::Emissive).uv_set, 0);
    let cube_mesh = model.meshes.iter().find(|m| m.material == Some(1)).expect("the cube's mesh");
    let reds: Vec<u16> = cube_mesh.vertices.iter().map(|v| v.color[0]).collect();
    assert!(reds.iter().all(|&r| r == u16::MAX), "the ramp keeps red at 1");
    let greens: Vec<u16> = cube_mesh.vertices.iter().map(|v| v.color[1]).collect();
    assert!(greens.iter().any(|&g| g < 20000) && greens.contains(&u16::MAX), "{greens:?}");
    assert!(cube_mesh.vertices.iter().all(|v| v.uv1 == v.uv), "TEXCOORD_1 repeats TEXCOORD_0 in this file");
    // The quad's base colour: a transform and a nearest, clamping sampler.
    let s = quad.sampling(TextureSlot::BaseColor);
    assert_eq!(s.transform.offset, [0.25, 0.0]);
    assert_eq!(s.transform.scale, [1.5, 1.5]);
    assert!((s.transform.rotation - std::f32::consts::FRAC_PI_8).abs() < 1e-6);
    assert_eq!((s.sampler.mag, s.sampler.min, s.sampler.mipmaps), (Filter::Nearest, Filter::Nearest, None));
    assert_eq!(s.sampler.wrap, [Wrap::ClampToEdge; 2]);
    assert!(quad.material.double_sided);
    // Slots without a texture keep the defaults, and the sphere's sampler is trilinear.
    assert_eq!(*sphere.sampling(TextureSlot::Occlusion), Default::default());
    assert_eq!(sphere.sampling(TextureSlot::BaseColor).sampler.mipmaps, Some(Filter::Linear));
}

#[test]
fn alpha_modes_mask_with_its_cutoff_blend_and_double_sided_are_kept() {
    use crate::material::AlphaMode;
    let model = load("masked.gltf");
    let modes: Vec<AlphaMode> = model.materials.iter().map(|m| m.material.alpha_mode).collect();
    assert_eq!(modes, [AlphaMode::Mask { cutoff: 0.5 }, AlphaMode::Blend, AlphaMode::Opaque]);
    assert!(model.materials[0].material.double_sided);
    assert!(!model.materials[2].material.double_sided);
    assert_eq!(model.materials[1].material.base_color[3], 0.5, "a blended material keeps its alpha");
    let bars = &model.textures[model.materials[0].base_color_texture.unwrap()];
    let alpha: Vec<u8> = bars.mips[0][..4 * 4].chunks_exact(4).map(|t| t[3]).collect();
    assert_eq!(alpha, [255, 255, 0, 0], "the bars' alpha survives decoding");
}

#[test]
fn glb_with_an_embedded_image_and_no_normals_gets_flat_normals() {
    let model = load("textured.glb");
    let mesh = &model.meshes[0];
    // Unwelded: every triangle has its own three corners, all with the face's normal.
    assert_eq!(mesh.vertices.len(), 36);
    crate::mesh::test_support::assert_mesh_valid(mesh);
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(mesh.vertices[i as usize].position));
        let face = (b - a).cross(c - a).normalize();
        assert!(Vec3::from(mesh.vertices[t[0] as usize].normal).abs_diff_eq(face, 1e-5));
    }
    let base = &model.textures[model.materials[0].base_color_texture.unwrap()];
    assert_eq!(&base.mips[0][..4], &[255, 0, 0, 255]);
}

#[test]
fn hierarchy_keeps_parents_trs_and_matrix_nodes_lights_and_the_camera() {
    let model = load("hierarchy.gltf");
    let names: Vec<&str> = model.nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names, ["root", "matrix child", "spot", "sun", "eye"]);
    let parents: Vec<Option<usize>> = model.nodes.iter().map(|n| n.parent).collect();
    assert_eq!(parents, [None, Some(0), Some(0), Some(2), Some(0)]);
    let root = &model.nodes[0].transform;
    assert_eq!(root.translation, Vec3::Y);
    assert!(root.rotation.abs_diff_eq(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2), 1e-5));
    let child = &model.nodes[1].transform;
    assert!(child.translation.abs_diff_eq(Vec3::new(1.0, 2.0, 3.0), 1e-6));
    assert!(child.scale.abs_diff_eq(Vec3::splat(2.0), 1e-6));
    assert_eq!(model.nodes[1].meshes, [0]);
    // A 4-vertex strip is two triangles, both facing +Z.
    assert_eq!(model.meshes[0].triangle_count(), 2);
    crate::mesh::test_support::assert_counter_clockwise(&model.meshes[0]);

    let spot = model.nodes[2].light.expect("a spot light");
    assert_eq!(spot.kind, LightKind::Spot);
    assert_eq!((spot.intensity, spot.range), (40.0, 12.0), "candela pass through unchanged");
    assert_eq!((spot.inner_cone, spot.outer_cone), (0.2, 0.6));
    assert_eq!(spot.color, Vec3::new(1.0, 0.5, 0.25));
    let sun = model.nodes[3].light.expect("a directional light");
    assert_eq!((sun.kind, sun.intensity), (LightKind::Directional, 3.0));
    let camera = model.nodes[4].camera.expect("a camera");
    assert_eq!((camera.fov_y, camera.near, camera.active), (0.9, 0.1, true));

    let ignored: Vec<&String> =
        model.warnings.iter().filter(|w| w.contains("EXT_unknown_optional")).collect();
    assert_eq!(ignored.len(), 1, "{:?}", model.warnings);
    assert!(!ignored[0].contains("KHR_lights_punctual"), "{}", ignored[0]);
}

#[test]
fn a_required_extension_coal_lacks_is_refused_by_name() {
    let message = refusal("draco.gltf");
    assert!(message.contains("KHR_draco_mesh_compression"), "{message}");
}

#[test]
fn corrupt_files_are_errors_naming_the_file() {
    let cases = [
        ("truncated.glb", "GLB"),
        ("index_out_of_range.gltf", "index 7 out of range"),
        ("accessor_past_end.gltf", "past the end"),
        ("node_cycle.gltf", "reached twice"),
        ("nan_position.gltf", "non-finite position"),
    ];
    for (file, expected) in cases {
        let message = refusal(file);
        assert!(message.contains(expected), "{file}: {message}");
    }
}

#[test]
fn a_glb_header_shorter_than_itself_is_an_error() {
    // Found by the fuzzer: the gltf crate computes `length - 12` unchecked.
    let bytes = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/regressions/gltf/glb-length-under-12"),
    )
    .unwrap();
    let e = load_gltf_bytes(&bytes, Path::new("short.glb")).unwrap_err().to_string();
    assert!(e.starts_with("short.glb: ") && e.contains("header"), "{e}");
}

#[test]
fn garbage_bytes_are_errors_not_panics() {
    let path = Path::new("fuzz.glb");
    for bytes in
        [&b""[..], b"glTF", b"glTF\x02\0\0\0\xff\xff\xff\xff", b"{", b"{\"asset\":{\"version\":\"2.0\"}}"]
    {
        assert!(load_gltf_bytes(bytes, path).is_err());
    }
}

#[test]
fn a_scene_file_gltf_is_one_model_baked_by_its_nodes_and_saves_back_as_gltf() {
    let text = "(version: 1, entities: [(id: 0, render: Some((model: Gltf(\"hierarchy.gltf\"))))])";
    let dir = data("");
    let (scene, _) =
        crate::scene_file::load_scene_str(text, Path::new("t.scene.ron"), &dir, &|_| {}).unwrap();
    assert_eq!(scene.assets.models.len(), 1);
    // The strip, scaled by 2 and moved to (1, 2, 3) by its matrix, then turned 90 degrees about
    // Y and lifted by 1 by its parent.
    let aabb = scene.assets.models[0].aabb;
    assert!(aabb.min.abs_diff_eq(Vec3::new(3.0, 3.0, -3.0), 1e-4), "{aabb:?}");
    assert!(aabb.max.abs_diff_eq(Vec3::new(3.0, 5.0, -1.0), 1e-4), "{aabb:?}");
    let saved = crate::scene_file::scene_to_string(&scene, &dir).unwrap();
    assert!(saved.contains("Gltf(\"hierarchy.gltf\")"), "{saved}");
}

#[test]
fn spawned_nodes_keep_their_parents_names_lights_and_camera() {
    let mut scene = crate::scene::Scene::default();
    let entities = spawn_gltf(&mut scene, &data("hierarchy.gltf"), load("hierarchy.gltf"));
    assert_eq!(entities.len(), 5);
    assert_eq!(scene.parent(entities[1]), Some(entities[0]));
    assert_eq!(scene.parent(entities[3]), Some(entities[2]));
    assert_eq!(scene.world.get::<&crate::scene::Name>(entities[2]).unwrap().0, "spot");
    assert!(scene.world.get::<&crate::scene::Render>(entities[1]).is_ok());
    assert!(scene.world.get::<&crate::scene::Light>(entities[3]).is_ok());
    assert!(scene.world.get::<&crate::scene::CameraComponent>(entities[4]).is_ok());
}

#[test]
fn scene_files_name_one_mesh_or_one_node_and_an_unknown_one_is_an_error_naming_it() {
    let dir = data("");
    let load_text =
        |text: &str| crate::scene_file::load_scene_str(text, Path::new("t.scene.ron"), &dir, &|_| {});
    let text = r##"(version: 1, entities: [
        (id: 0, render: Some((model: GltfMesh("pbr.gltf", "cube")))),
        (id: 1, render: Some((model: GltfNode("hierarchy.gltf", "root")))),
        (id: 2, render: Some((model: GltfMesh("pbr.gltf", "#0")))),
        (id: 3, render: Some((model: Gltf("pbr.gltf")))),
    ])"##;
    let (scene, _) = load_text(text).unwrap();
    assert_eq!(scene.assets.models.len(), 4);
    let model = |part: GltfPart| {
        let file = if matches!(part, GltfPart::Node(_)) { "hierarchy.gltf" } else { "pbr.gltf" };
        let source = ModelSource::GltfPart { file: dir.join(file), part };
        scene.assets.models.iter().find(|m| m.source == source).expect("a model of the part")
    };
    // The cube in its own object space: the unit cube, not rotated by its node.
    let cube = model(GltfPart::Mesh("cube".into()));
    assert!(cube.aabb.min.abs_diff_eq(Vec3::splat(-0.5), 1e-5), "{:?}", cube.aabb);
    // `#0` is the first mesh, saved by its name.
    assert_eq!(model(GltfPart::Mesh("sphere".into())).parts.len(), 1);
    // The node `root` and its descendants, relative to root: the matrix child's strip,
    // scaled by 2 and moved to (1, 2, 3), without root's own turn and lift.
    let root = model(GltfPart::Node("root".into()));
    assert!(root.aabb.min.abs_diff_eq(Vec3::new(1.0, 2.0, 3.0), 1e-4), "{:?}", root.aabb);
    assert!(root.aabb.max.abs_diff_eq(Vec3::new(3.0, 4.0, 3.0), 1e-4), "{:?}", root.aabb);
    // pbr.gltf's textures are decoded once for its three references.
    assert_eq!(scene.assets.textures.len(), 5);
    let saved = crate::scene_file::scene_to_string(&scene, &dir).unwrap();
    for expected in [
        r#"GltfMesh("pbr.gltf", "cube")"#,
        r#"GltfNode("hierarchy.gltf", "root")"#,
        r#"GltfMesh("pbr.gltf", "sphere")"#,
    ] {
        assert!(saved.contains(expected), "{expected} in {saved}");
    }
    let Err(error) = load_text(
        r#"(version: 1, entities: [(id: 0, render: Some((model: GltfMesh("pbr.gltf", "teapot"))))])"#,
    ) else {
        panic!("no such mesh");
    };
    let error = error.to_string();
    assert!(
        error.contains("pbr.gltf") && error.contains("'teapot'") && error.contains("sphere, cube, quad"),
        "{error}"
    );
}

#[test]
fn a_spawned_hierarchy_saves_its_meshes_by_reference_and_loads_back_the_same() {
    let dir = data("");
    let mut scene = crate::scene::Scene::default();
    spawn_gltf(&mut scene, &data("pbr.gltf"), load("pbr.gltf"));
    scene.update(0.0);
    let saved = crate::scene_file::scene_to_string(&scene, &dir).expect("every entity's model has a file");
    assert!(saved.contains(r#"GltfMesh("pbr.gltf", "quad")"#), "{saved}");
    let reload = |text: &str| {
        let (again, warnings) =
            crate::scene_file::load_scene_str(text, Path::new("t.scene.ron"), &dir, &|_| {}).unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        crate::scene_file::scene_to_string(&again, &dir).unwrap()
    };
    // The first load renormalises the file's rotation in the last bit; from then on a save
    // loads back to itself.
    let second = reload(&saved);
    assert_eq!(second.lines().count(), saved.lines().count());
    assert_eq!(reload(&second), second);
}

#[test]
fn dangling_references_are_errors_not_panics() {
    // A valid one-triangle file (its buffer a data URI), then the same with one reference
    // pointing at nothing.
    let buffer = "\"buffers\":[{\"uri\":\"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA\",\"byteLength\":36}],\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[1,1,0]}]";
    let file = |mesh: &str, node: &str, extra: &str| {
        format!("{{\"asset\":{{\"version\":\"2.0\"}},{buffer},\"meshes\":[{{\"primitives\":[{{\"attributes\":{{\"POSITION\":0}}{mesh}}}]}}],\"nodes\":[{{\"mesh\":0{node}}}]{extra}}}")
    };
    let path = Path::new("dangling.gltf");
    assert!(load_gltf_bytes(file("", "", "").as_bytes(), path).is_ok());
    let cases = [
        file(",\"material\":3", "", ""),
        file(",\"indices\":9", "", ""),
        file("", ",\"camera\":2", ""),
        file("", ",\"children\":[7]", ""),
        file("", ",\"extensions\":{\"KHR_lights_punctual\":{\"light\":4}}", ""),
        file(
            "",
            ",\"extensions\":{\"KHR_lights_punctual\":{\"light\":4}}",
            ",\"extensions\":{\"KHR_lights_punctual\":{\"lights\":[{\"type\":\"point\"}]}}",
        ),
        file(
            ",\"material\":0",
            "",
            ",\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":5}}}]",
        ),
        file(",\"material\":0", "", ",\"materials\":[{}],\"textures\":[{\"source\":8}]"),
        file(",\"mode\":99", "", ""),
        // Found by the fuzzer: the gltf crate's validation indexes the POSITION accessor.
        file("", "", "").replace("\"POSITION\":0", "\"POSITION\":5"),
        file("", "", ",\"scenes\":[{\"nodes\":[0,0]}]"),
    ];
    for text in cases {
        let e = load_gltf_bytes(text.as_bytes(), path).expect_err(&text);
        assert!(e.to_string().starts_with("dangling.gltf: "), "{e}");
    }
}
