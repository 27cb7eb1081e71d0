//! Run-time shader compilation through shaderc: errors name file and line (in included files
//! too), and the SPIR-V disk cache serves unchanged sources without compiling.

use coal_vk::ShaderLibrary;
use std::path::PathBuf;

fn library(sources: &[(&str, &str)]) -> ShaderLibrary {
    ShaderLibrary::from_sources(sources.iter().map(|(n, s)| (n.to_string(), s.to_string())))
}

#[test]
fn syntax_error_reports_file_and_line() {
    let lib = library(&[(
        "broken.frag",
        "#version 450\nlayout(location = 0) out vec4 c;\nvoid main() {\n  c = vec4(1.0) +;\n}\n",
    )]);
    let err = lib.compile("broken.frag", &[]).expect_err("must not compile");
    assert_eq!(err.file, PathBuf::from("broken.frag"));
    assert_eq!(err.line, Some(4));
    assert!(err.to_string().starts_with("broken.frag:4:"), "{err}");
}

#[test]
fn error_inside_an_include_names_the_included_file() {
    let lib = library(&[
        ("main.frag", "#version 450\n#extension GL_GOOGLE_include_directive : require\n#include \"util.glsl\"\nlayout(location = 0) out vec4 c;\nvoid main() { c = vec4(f()); }\n"),
        ("util.glsl", "float f() {\n  return 1.0;\n  undeclared_thing;\n}\n"),
    ]);
    let err = lib.compile("main.frag", &[]).expect_err("must not compile");
    assert_eq!(err.file, PathBuf::from("util.glsl"));
    assert_eq!(err.line, Some(3));
}

#[test]
fn every_builtin_shader_compiles() {
    let lib = ShaderLibrary::builtin().with_cache_dir(None);
    for name in [
        "forward.vert",
        "forward.frag",
        "shadow.vert",
        "fullscreen.vert",
        "tonemap.frag",
        "bloom_bright.frag",
        "bloom_down.frag",
        "bloom_up.frag",
        "blur.frag",
        "grayscale.frag",
        "grid.frag",
        "gbuffer.frag",
        "deferred_lighting.frag",
        "sky.frag",
        "ui.vert",
        "ui.frag",
    ] {
        let words = lib.compile(name, &[]).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(words[0], 0x0723_0203, "{name} is not SPIR-V");
    }
}

#[test]
fn disk_cache_serves_unchanged_sources_and_misses_on_any_change() {
    let dir = std::env::temp_dir().join(format!("coal-spirv-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let source = "#version 450\n#extension GL_GOOGLE_include_directive : require\n#include \"k.glsl\"\nlayout(location = 0) out vec4 c;\nvoid main() { c = vec4(K); }\n";
    let make = |k: &str| library(&[("a.frag", source), ("k.glsl", k)]).with_cache_dir(Some(dir.clone()));
    let first = make("const float K = 1.0;\n");
    let compiled = first.compile("a.frag", &[]).expect("compiles");
    assert_eq!(first.cache_stats(), (0, 1));

    let second = make("const float K = 1.0;\n");
    assert_eq!(second.compile("a.frag", &[]).expect("cached"), compiled);
    assert_eq!(second.cache_stats(), (1, 0), "unchanged sources must come from the cache");

    let changed = make("const float K = 0.5;\n");
    assert_ne!(changed.compile("a.frag", &[]).expect("compiles"), compiled);
    assert_eq!(changed.cache_stats(), (0, 1), "a changed include must recompile");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn lit_shaders_compile_only_the_shadow_filters_and_light_loop_a_frame_uses() {
    let lib = ShaderLibrary::builtin().with_cache_dir(None);
    let size = |name: &str, filters: &str, lights: &str| {
        lib.compile(name, &[("COAL_SHADOW_FILTERS", filters), ("COAL_LIGHT_LOOP", lights)])
            .unwrap_or_else(|e| panic!("{name} {filters} {lights}: {e}"))
            .len()
    };
    for name in ["forward.frag", "deferred_lighting.frag"] {
        // No light in view: no loop; lights without shadows; PCF only; every filter.
        let (none, unshadowed, pcf, all) =
            (size(name, "0", "0"), size(name, "0", "1"), size(name, "4", "1"), size(name, "63", "1"));
        assert!(
            none < unshadowed && unshadowed < pcf && pcf < all,
            "{name}: {none} {unshadowed} {pcf} {all}"
        );
        // The clustered loop is code of its own (lists instead of the loops over every light).
        let clustered = size(name, "4", "2");
        assert!(none < clustered && clustered != pcf, "{name}: {none} {pcf} {clustered}");
    }
}
