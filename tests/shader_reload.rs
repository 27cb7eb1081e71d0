//! Live shader reload on the device, without a window: a shader folder edited under a running
//! renderer. A broken edit reports its file and line and leaves the old pipeline drawing; a
//! fix rebuilds only the pipelines whose shaders reach the changed file; frames stay in flight
//! across the swap, and the validation layer (with synchronization validation) stays silent.

mod common;

use coal_vk::pipelines::PipelineCache;
use coal_vk::renderer::{Renderer, ShaderReload};
use coal_vk::targets::HeadlessTarget;
use coal_vk::{vk, ShaderLibrary, Validation};
use std::path::{Path, PathBuf};

/// A copy of shaders-glsl/ in a fresh temporary folder.
fn shader_copy(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("coal-shader-reload-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders-glsl");
    for entry in std::fs::read_dir(source).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
    }
    dir
}

/// tonemap.frag with its output replaced by `line` (the file's line 10).
fn tonemap_with(dir: &Path, line: &str) {
    let text = std::fs::read_to_string(dir.join("tonemap.frag")).unwrap();
    let lines: Vec<String> = text
        .lines()
        .map(
            |l| if l.trim_start().starts_with("out_color =") { format!("    {line}") } else { l.to_string() },
        )
        .collect();
    assert_eq!(lines.get(9).map(|l| l.trim()), Some(line), "the output is line 10 of tonemap.frag");
    std::fs::write(dir.join("tonemap.frag"), lines.join("\n") + "\n").unwrap();
}

/// Renders `frames` frames of `frame` into `target`, leaving the last ones in flight.
fn render(
    renderer: &mut Renderer,
    target: &mut HeadlessTarget,
    frame: &coal_engine::frame::FrameScene,
    frames: usize,
) {
    for _ in 0..frames {
        renderer.begin_frame().unwrap();
        renderer.render(frame, &target.frame_target()).unwrap();
        target.rendered();
    }
}

fn names(reload: &ShaderReload) -> Vec<&str> {
    let mut names: Vec<&str> = reload.recompiled.iter().map(|(n, _)| n.as_str()).collect();
    names.dedup();
    names
}

#[test]
fn a_broken_shader_keeps_its_pipeline_and_a_fix_rebuilds_only_what_reaches_it() {
    let dir = shader_copy("renderer");
    let device = coal_vk::create_device(
        &coal_vk::InstanceDesc { validation: Validation::Required, surface_extensions: Vec::new() },
        &coal_vk::DeviceDesc::default(),
    )
    .expect("device");
    let log = device.instance.messages();
    {
        let library = ShaderLibrary::from_dir(&dir).expect("shaders").with_cache_dir(None);
        let cache = PipelineCache::new(&device, None).unwrap();
        let mut renderer = Renderer::with_workers(&device, library, cache, 2).unwrap();
        let mut scene = coal::scenes::demo_scene().expect("demo scene");
        renderer.upload(&scene.scene.assets).unwrap();
        scene.scene.propagate_transforms();
        let frame = scene.scene.extract(1.0);
        let mut target = HeadlessTarget::new(&device, 48, 48, vk::Format::R8G8B8A8_UNORM).unwrap();
        render(&mut renderer, &mut target, &frame, 2);
        let lit = target.read(&device).unwrap().to_rgba8();

        // A syntax error: reported with its file and line; nothing is rebuilt or swapped.
        tonemap_with(&dir, "out_color = vec4(not_declared_anywhere, 1.0);");
        // A frame is still in flight while the reload runs: the pipelines it uses must live on.
        render(&mut renderer, &mut target, &frame, 1);
        let broken = renderer.reload_shaders().unwrap();
        assert_eq!(broken.changed, ["tonemap.frag"]);
        assert_eq!(broken.pipelines, 0);
        let error = broken.errors.first().expect("a compile error");
        assert_eq!((error.file.as_path(), error.line), (Path::new("tonemap.frag"), Some(10)), "{error}");
        assert!(error.message.contains("not_declared_anywhere"), "{error}");
        render(&mut renderer, &mut target, &frame, 2);
        assert_eq!(target.read(&device).unwrap().to_rgba8(), lit, "the old pipeline still draws");

        // The fix: only tonemap.frag's variants compile again, and the frame shows the change.
        tonemap_with(&dir, "out_color = vec4(1.0, 0.0, 1.0, 1.0);");
        render(&mut renderer, &mut target, &frame, 1);
        let fixed = renderer.reload_shaders().unwrap();
        assert!(fixed.errors.is_empty(), "{:?}", fixed.errors);
        assert_eq!(names(&fixed), ["tonemap.frag"]);
        assert!(fixed.pipelines >= 1, "{fixed:?}");
        render(&mut renderer, &mut target, &frame, 2);
        let magenta = target.read(&device).unwrap().to_rgba8();
        assert!(magenta.chunks_exact(4).all(|p| p == [255, 0, 255, 255]), "the new tonemap draws");

        // An include: every shader that reaches it, and nothing else.
        let color = dir.join("color.glsl");
        let text = std::fs::read_to_string(&color).unwrap();
        std::fs::write(&color, text + "\n// touched\n").unwrap();
        let include = renderer.reload_shaders().unwrap();
        assert!(include.errors.is_empty(), "{:?}", include.errors);
        let recompiled = names(&include);
        assert!(recompiled.contains(&"tonemap.frag"), "{recompiled:?}");
        assert!(!recompiled.contains(&"shadow.vert") && !recompiled.contains(&"ui.frag"), "{recompiled:?}");

        // Hostile files: a deleted shader and binary garbage are errors naming the file.
        std::fs::remove_file(dir.join("bloom_up.frag")).unwrap();
        let deleted = renderer.reload_shaders().unwrap();
        assert!(deleted.errors.iter().any(|e| e.file == Path::new("bloom_up.frag")), "{deleted:?}");
        std::fs::write(dir.join("sky.frag"), [0xff, 0xfe, 0x00, 0x9c]).unwrap();
        let garbage = renderer.reload_shaders().unwrap();
        assert!(garbage.errors.iter().any(|e| e.file == dir.join("sky.frag")), "{garbage:?}");
        render(&mut renderer, &mut target, &frame, 2);
        assert_eq!(target.read(&device).unwrap().to_rgba8(), magenta, "still the last good pipelines");
        renderer.finish().unwrap();
    }
    drop(device);
    common::assert_clean(&log);
    let _ = std::fs::remove_dir_all(&dir);
}
