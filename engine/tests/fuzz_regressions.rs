//! Every input the fuzz targets (`fuzz/`, run by ci/fuzz.sh) ever found a bug with, kept under
//! `fuzz/regressions/<target>/`, goes through the same loader entry point and the same checks
//! as in the fuzz target, on the stable toolchain in the ordinary test suite: no panic, and
//! either an error naming the file or finite data.

#[path = "../../fuzz/src/lib.rs"]
mod checks;

use std::path::{Path, PathBuf};

fn regressions(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/regressions").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("readable folder").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Runs `check` on every file of `target`, each named by its own path in the loader's messages.
fn check_all(target: &str, check: fn(&[u8], &str)) {
    let files = regressions(target);
    assert!(!files.is_empty(), "no regression inputs for {target}");
    for file in files {
        let data = std::fs::read(&file).expect("readable regression input");
        let name = file.file_name().expect("a file name").to_string_lossy().into_owned();
        eprintln!("{target}: {name}");
        check(&data, &name);
    }
}

#[test]
fn scene_file_regressions_load_or_fail_naming_the_file() {
    check_all("scene_file", checks::scene_file);
}

#[test]
fn obj_mtl_regressions_load_or_fail_naming_the_file() {
    check_all("obj_mtl", checks::obj_mtl);
}

#[test]
fn gltf_regressions_load_or_fail_naming_the_file() {
    check_all("gltf", checks::gltf);
}

#[test]
fn image_regressions_load_or_fail_naming_the_file() {
    check_all("image", checks::image);
}

#[test]
fn nesting_100k_deep_is_a_syntax_error_not_a_stack_overflow() {
    // Run on a thread with a small stack, so a parser without a depth limit would overflow it
    // here too instead of only on the fuzzer's or a user's thread.
    let text = format!("(version: 1, entities: {}{})", "[".repeat(100_000), "]".repeat(100_000));
    let message = std::thread::Builder::new()
        .stack_size(256 * 1024)
        .spawn(move || {
            let e = coal_engine::scene_file::load_scene_str(
                &text,
                Path::new("deep.scene.ron"),
                Path::new("."),
                &|_| {},
            )
            .err()
            .expect("deep nesting is refused");
            e.to_string()
        })
        .expect("thread starts")
        .join()
        .expect("no stack overflow or panic");
    assert!(message.starts_with("deep.scene.ron:1:"), "{message}");
}

#[test]
fn a_scene_naming_devices_as_assets_loads_with_warnings_or_fails_by_name() {
    // Each of these would be read forever (or block) if the loaders opened them.
    let texture = r#"(version: 1, entities: [(id: 0, render: Some((model: Cube, material: Some((base_color_texture: Some("/dev/zero"))))))])"#;
    let (_, warnings) =
        coal_engine::scene_file::load_scene_str(texture, Path::new("t.ron"), Path::new("."), &|_| {})
            .expect("a missing texture is a warning");
    assert!(
        warnings.iter().any(|w| w.starts_with("/dev/zero: ") && w.contains("not a regular file")),
        "{warnings:?}"
    );
    let sky = r#"(version: 1, environment: (sky_ambient: (0, 0, 0), ground_ambient: (0, 0, 0), background: (0, 0, 0), skybox: Some(Equirect("/dev/zero"))), entities: [])"#;
    let (_, warnings) =
        coal_engine::scene_file::load_scene_str(sky, Path::new("s.ron"), Path::new("."), &|_| {})
            .expect("sky warns");
    assert!(warnings.iter().any(|w| w.starts_with("/dev/zero: ")), "{warnings:?}");
    let model = r#"(version: 1, entities: [(id: 0, render: Some((model: Obj("/dev/zero"))))])"#;
    let e = coal_engine::scene_file::load_scene_str(model, Path::new("m.ron"), Path::new("."), &|_| {})
        .err()
        .expect("a model that cannot be read is an error");
    assert!(e.to_string().starts_with("/dev/zero: "), "{e}");
}
