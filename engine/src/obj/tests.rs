use super::*;
use crate::mesh::test_support::assert_mesh_valid;
use std::path::PathBuf;

const CORPUS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/tinyobjloader");
const SPOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/spot/spot_triangulated.obj");

/// Corpus files that must fail, with the text their error must contain (`refused.txt` beside
/// the corpus, which the command-line test reads too).
fn expected_errors() -> Vec<(String, String)> {
    let text = std::fs::read_to_string(Path::new(CORPUS).join("refused.txt")).expect("refused.txt");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (file, why) = l.split_once('\t').expect("FILE<TAB>TEXT");
            (file.to_owned(), why.to_owned())
        })
        .collect()
}

fn assert_model_valid(model: &ObjModel) {
    assert!(!model.meshes.is_empty());
    for mesh in &model.meshes {
        assert!(!mesh.indices.is_empty());
        assert_mesh_valid(mesh);
        assert!(mesh.material.is_none_or(|i| i < model.materials.len()));
    }
    assert!(model.aabb.min.is_finite() && model.aabb.max.is_finite() && !model.aabb.is_empty());
    for m in &model.materials {
        let factors = m.base_color.iter().chain(&m.emissive).chain([&m.metallic, &m.roughness]);
        assert!(factors.into_iter().all(|x| x.is_finite()), "{m:?}");
    }
}

/// Writes `files` into a fresh temp directory and returns it.
fn temp_files(test: &str, files: &[(&str, &[u8])]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("coal-engine-{}-{test}", std::process::id()));
    for (name, text) in files {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).expect("temp dir is writable");
        }
        std::fs::write(path, text).expect("temp file is writable");
    }
    dir
}

fn corpus(name: &str) -> PathBuf {
    Path::new(CORPUS).join(name)
}

#[test]
fn every_corpus_file_loads_valid_data_or_errors_naming_the_file() {
    let entries = std::fs::read_dir(CORPUS).expect("the tinyobjloader corpus folder must exist");
    let mut objs: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    objs.sort();
    assert!(objs.len() > 30, "corpus looks incomplete: {objs:?}");
    let expected = expected_errors();
    assert_eq!(expected.len(), 8, "{expected:?}");
    let mut failed = Vec::new();
    for path in &objs {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        match load_obj(path) {
            Ok(model) => assert_model_valid(&model),
            Err(e) => {
                let message = e.to_string();
                assert!(message.contains(&name), "error does not name {name}: {message}");
                let entry = expected.iter().find(|(file, _)| *file == name);
                let (_, why) = entry.unwrap_or_else(|| panic!("{name} should load but: {message}"));
                assert!(message.contains(why), "{name}: expected '{why}' in '{message}'");
                failed.push(name);
            }
        }
    }
    let refused: Vec<&str> = expected.iter().map(|(file, _)| file.as_str()).collect();
    assert_eq!(failed, refused);
}

#[test]
fn spot_loads_with_uvs_generated_normals_and_finite_bounds() {
    let model = load_obj(Path::new(SPOT)).expect("spot loads");
    assert_model_valid(&model);
    assert!(model.warnings.is_empty(), "{:?}", model.warnings);
    let vertices: usize = model.meshes.iter().map(|m| m.vertices.len()).sum();
    let triangles: usize = model.meshes.iter().map(MeshData::triangle_count).sum();
    // 2930 positions, split where UV seams give a corner a second uv.
    assert!((2930..4000).contains(&vertices), "{vertices} vertices");
    assert_eq!(triangles, 5856);
    let mesh = &model.meshes[0];
    assert!(mesh.vertices.iter().any(|v| v.uv != mesh.vertices[0].uv), "spot has uvs");
    assert!(model.aabb.extent().min_element() > 0.1, "{:?}", model.aabb);
}

#[test]
fn missing_mtl_is_a_warning_naming_the_file() {
    let model = load_obj(&corpus("issue-244-mtl-searchpaths.obj")).expect("loads without materials");
    assert!(
        model.warnings.iter().any(|w| w.contains("issue-244.mtl") && w.contains("not found")),
        "{:?}",
        model.warnings
    );
    assert!(model.materials.is_empty());
}

#[test]
fn lines_and_points_only_files_are_empty_errors() {
    for name in ["line-prim.obj", "points-prim.obj"] {
        let e = load_obj(&corpus(name)).expect_err("nothing to draw");
        assert!(matches!(e, AssetError::Empty { .. }), "{e:?}");
        assert!(e.to_string().contains("no triangles"), "{e}");
    }
}

#[test]
fn corpus_materials_map_texture_options_and_pbr_extensions() {
    let model = load_obj(&corpus("texture-options-issue-85.obj")).expect("loads");
    let tex = |m: &Material| {
        m.base_color_texture.as_ref().and_then(|p| p.file_name()).map(|n| n.to_string_lossy().into_owned())
    };
    assert_eq!(tex(&model.materials[0]).as_deref(), Some("diffuse.jpg"));
    assert_eq!(
        model.materials[1]
            .normal_texture
            .as_ref()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned()),
        Some("bumpmap2.jpg".into())
    );

    let norm = load_obj(&corpus("norm-texopt.obj")).expect("loads");
    assert_eq!(norm.materials[0].normal_texture, Some(corpus("normalmap.jpg")));

    let spaces = load_obj(&corpus("texture-filename-with-whitespace.obj")).expect("loads");
    assert_eq!(spaces.materials[0].base_color_texture, Some(corpus("texture 01.png")));
    assert_eq!(spaces.materials[1].normal_texture, Some(corpus("bump 01.png")));

    let texres = load_obj(&corpus("issue-248-texres-texopt.obj")).expect("loads");
    assert_eq!(texres.materials[0].base_color_texture, Some(corpus("input.jpg")));

    let pbr = load_obj(&corpus("pbr-mat-ext.obj")).expect("loads");
    let m = &pbr.materials[0];
    assert_eq!((m.roughness, m.metallic, m.emissive), (0.2, 0.3, [0.1; 3]));
    assert_eq!(m.roughness_texture, Some(corpus("roughness.tex")));
    assert_eq!(m.metallic_texture, Some(corpus("metallic.tex")));
    assert_eq!(m.normal_texture, Some(corpus("normalmap.tex")));

    let alpha = load_obj(&corpus("tr-and-d-issue-43.obj")).expect("loads");
    assert!(alpha.materials.iter().all(|m| m.base_color[3] == 0.75), "{:?}", alpha.materials);
}

#[test]
fn malformed_obj_error_names_file_and_line() {
    let dir = temp_files("malformed", &[("bad.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n# comment\nf 1 2 7\n")]);
    let e = load_obj(&dir.join("bad.obj")).expect_err("index 7 is out of range");
    let message = e.to_string();
    assert!(message.contains("bad.obj:5: face vertex index 7 out of range"), "{message}");
    assert!(matches!(e, AssetError::Parse { line: Some(5), .. }));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn non_utf8_obj_error_names_the_line() {
    let dir = temp_files("utf8", &[("bin.obj", b"v 0 0 0\no caf\xe9\n")]);
    let e = load_obj(&dir.join("bin.obj")).expect_err("not text");
    assert!(e.to_string().contains("bin.obj:2:"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn missing_obj_is_io_error() {
    let e = load_obj(Path::new("/no/such/model.obj")).expect_err("missing");
    assert!(matches!(e, AssetError::Io { .. }));
    assert!(e.to_string().starts_with("/no/such/model.obj: "), "{e}");
}

#[test]
fn non_finite_vertices_drop_their_triangles_with_a_warning() {
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nv inf 1 1\nf 1 2 3\nf 1 2 4\nf 5 2 3\nf 1 3 2 5\n";
    let dir = temp_files("nan", &[("nan.obj", obj)]);
    let model = load_obj(&dir.join("nan.obj")).expect("the finite triangles survive");
    assert_model_valid(&model);
    assert_eq!(model.meshes[0].triangle_count(), 2);
    assert_eq!(model.meshes[0].vertices.len(), 3);
    assert!(model.warnings.iter().any(|w| w.contains("dropped 3 triangle")), "{:?}", model.warnings);

    let all_bad = temp_files("nan-only", &[("nan.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")]);
    let e = load_obj(&all_bad.join("nan.obj")).expect_err("nothing finite left");
    assert!(e.to_string().contains("non-finite"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
    let _ = std::fs::remove_dir_all(all_bad);
}

#[test]
fn obj_uvs_are_flipped_to_top_left_origin_and_provided_normals_normalized() {
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 0.25\nvn 0 0 2\nf 1/1/1 2/2/1 3/3/1\n";
    let dir = temp_files("uv", &[("uv.obj", obj)]);
    let model = load_obj(&dir.join("uv.obj")).expect("loads");
    assert_model_valid(&model);
    let v = &model.meshes[0].vertices;
    assert_eq!(v[0].uv, [0.0, 1.0]);
    assert_eq!(v[2].uv, [0.0, 0.75]);
    assert_eq!(v[0].normal, [0.0, 0.0, 1.0]);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn broken_mtl_is_a_warning_with_its_line_and_textures_resolve_next_to_the_mtl() {
    let dir = temp_files(
        "mtl",
        &[
            (
                "m.obj",
                b"mtllib sub/good.mtl\nmtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
            ),
            ("sub/good.mtl", b"newmtl red\nKd 1 0 0\nmap_Kd -bm 1.0 tex/red.png\n"),
            // tobj would panic on a two-component colour.
            ("bad.mtl", b"newmtl broken\nKd 1 1\n"),
        ],
    );
    let model = load_obj(&dir.join("m.obj")).expect("loads");
    assert_model_valid(&model);
    assert!(model.warnings.iter().any(|w| w.contains("bad.mtl:2:")), "{:?}", model.warnings);
    assert_eq!(model.materials.len(), 1);
    assert_eq!(model.meshes[0].material, Some(0));
    assert_eq!(model.materials[0].base_color, [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(model.materials[0].base_color_texture, Some(dir.join("sub").join("tex/red.png")));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn polylines_with_many_points_are_not_filled() {
    let dir = temp_files("poly", &[("p.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nl 1 2 3 4\nf 1 2 3\n")]);
    let model = load_obj(&dir.join("p.obj")).expect("the face loads");
    assert_eq!(model.meshes[0].triangle_count(), 1);
    assert!(model.warnings.iter().any(|w| w.contains("p.obj:5:")), "{:?}", model.warnings);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn random_statements_never_panic_and_never_leak_non_finite_data() {
    // A small deterministic LCG: no test-only dependency needed.
    let state = std::cell::Cell::new(0x2545_f491_4f6c_dd1d_u64);
    let next = |n: usize| {
        let s = state.get().wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        state.set(s);
        ((s >> 33) % n as u64) as usize
    };
    // Mostly valid values, so many cases get through to mesh building; the
    // invalid tail (last entries) exercises the error paths.
    let numbers = ["0", "1", "-1", "0.5", "2", "3e2", "nan", "inf", "-inf", "1e39", "x", ""];
    let indices = ["1", "2", "3", "4", "-1", "-2", "0", "9", "-9", "9223372036854775807", "a"];
    let dir = temp_files("random", &[]);
    std::fs::create_dir_all(&dir).expect("temp dir is writable");
    let (mut loaded, mut failed) = (0, 0);
    for case in 0..400 {
        let strict = case % 2 == 0;
        let pick = |table: &[&'static str], valid: usize| -> &'static str {
            table[next(if strict && next(400) > 0 { valid } else { table.len() })]
        };
        let mut text = String::new();
        for _ in 0..4 {
            // Finite values, with a few non-finite ones for the drop path.
            let n = || pick(&numbers, if next(15) == 0 { 10 } else { 6 });
            let (x, y, z) = (n(), n(), n());
            let (u, v) = (n(), n());
            let (nx, ny, nz) = (n(), n(), n());
            text += &format!("v {x} {y} {z}\nvt {u} {v}\nvn {nx} {ny} {nz}\n");
        }
        for _ in 0..12 {
            let line = match pick(&["f", "f", "f", "vt", "vn", "l", "o", "usemtl", "g"], 9) {
                "f" => {
                    let corners: Vec<String> = (0..3 + next(3))
                        .map(|_| match next(3) {
                            0 => pick(&indices, 6).to_owned(),
                            1 => format!("{}/{}", pick(&indices, 6), pick(&indices, 6)),
                            _ => format!("{}//{}", pick(&indices, 6), pick(&indices, 6)),
                        })
                        .collect();
                    format!("f {}", corners.join(" "))
                }
                "vt" => format!("vt {} {}", pick(&numbers, 10), pick(&numbers, 10)),
                "vn" => format!("vn {} {} {}", pick(&numbers, 10), pick(&numbers, 10), pick(&numbers, 10)),
                "l" => format!("l {} {} {}", pick(&indices, 6), pick(&indices, 6), pick(&indices, 6)),
                other => format!("{other} {}", pick(&["a", "b", ""], 2)),
            };
            text += &line;
            text.push('\n');
        }
        let path = dir.join(format!("case{case}.obj"));
        std::fs::write(&path, &text).expect("temp file is writable");
        match load_obj(&path) {
            Ok(model) => {
                assert_model_valid(&model);
                loaded += 1;
            }
            Err(e) => {
                assert!(e.to_string().contains(&format!("case{case}.obj")), "{e}");
                failed += 1;
            }
        }
    }
    assert!(loaded > 50 && failed > 50, "{loaded} loaded, {failed} failed");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn an_mtllib_naming_a_device_is_a_warning_not_an_endless_read() {
    let dir =
        temp_files("mtl-device", &[("tri.obj", b"mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")]);
    let model = load_obj(&dir.join("tri.obj")).expect("the geometry still loads");
    assert!(
        model.warnings.iter().any(|w| w.contains("/dev/zero") && w.contains("not a regular file")),
        "{:?}",
        model.warnings
    );
    let _ = std::fs::remove_dir_all(dir);
}
