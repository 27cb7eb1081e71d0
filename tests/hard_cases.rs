//! The hard-case scene renders with no NaN or infinity in any pass, and `--check-finite` does
//! catch one (exit status 4, naming the pass) when a shader writes it.

mod common;

use common::run::{assert_clean_run, assert_exit};
use std::path::Path;
use std::process::{Command, Output};

fn render(args: &[&str], shader_dir: Option<&Path>) -> Output {
    let out = std::env::temp_dir().join(format!("coal-hard-{}.png", std::process::id()));
    let mut command = Command::new(env!("CARGO_BIN_EXE_coal"));
    command.args([
        "render",
        "--validate",
        "--check-finite",
        "--size",
        "128x128",
        "--out",
        out.to_str().unwrap(),
    ]);
    command.args(args);
    if let Some(dir) = shader_dir {
        command.env("COAL_SHADER_DIR", dir).env("COAL_CACHE_DIR", "off");
    }
    command.output().expect("run coal")
}

fn scene() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/hard_cases.scene.ron").to_string_lossy().into_owned()
}

#[test]
fn hard_case_scene_is_finite_in_every_pass_on_both_paths() {
    for path in ["path=forward", "path=deferred"] {
        let o = render(&["--scene", &scene(), "--set", path, "--set", "sky=on"], None);
        assert_clean_run(&o);
    }
}

#[test]
fn check_finite_names_the_pass_that_wrote_a_nan() {
    // The same shaders, with the forward pass writing NaN into a corner of the image.
    let dir = std::env::temp_dir().join(format!("coal-nan-shaders-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let shaders = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders-glsl");
    for entry in std::fs::read_dir(&shaders).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
    }
    let forward = std::fs::read_to_string(dir.join("forward.frag")).unwrap();
    let poisoned = forward.replace(
        "    out_color = vec4(min(color + o.emissive, vec3(MAX_HDR)), alpha);",
        "    out_color = vec4(min(color + o.emissive, vec3(MAX_HDR)), alpha);\n    if (gl_FragCoord.x < 8.0) { out_color = vec4(uintBitsToFloat(0x7fc00000u)); }",
    );
    assert_ne!(forward, poisoned, "forward.frag changed: update this test's injection point");
    std::fs::write(dir.join("forward.frag"), poisoned).unwrap();

    let o = render(&["--set", "bloom=off"], Some(&dir));
    let stderr = String::from_utf8_lossy(&o.stderr);
    // The run fails on the NaN, and still prints the validation summary (clean).
    assert_exit(&o, 4, true);
    assert!(stderr.contains("pass 'forward'") && stderr.contains("non-finite"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
