//! One golden image per feature, at 128x128 under validation, each with a proof that its
//! threshold sees the feature: the same render with the feature switched off must fail it.
//!
//! A render matches its golden when FLIP's mean error is at most
//! [`common::GOLDEN_MAX_FLIP_MEAN`] and at most [`common::GOLDEN_MAX_DIFFERING`] of its pixels
//! differ by more than [`common::GOLDEN_CHANNEL_TOLERANCE`] in some channel.
//! lavapipe is deterministic for a given Mesa build; the margins absorb rounding that differs
//! between CPUs, not visible changes. Regenerate the goldens only for a deliberate visual change,
//! named in the commit, after looking at every new image: `COAL_BLESS=1 cargo test --test goldens`
//! (see the README's "Tests and golden images").

mod common;

use coal::headless::load_scene;
use coal_vk::vk;
use common::{
    golden_passes, golden_score, GOLDEN_CHANNEL_TOLERANCE, GOLDEN_MAX_DIFFERING, GOLDEN_MAX_FLIP_MEAN,
};
use image::RgbaImage;
use std::path::{Path, PathBuf};

const SIZE: u32 = 128;

/// How a case switches its feature off.
enum Off {
    /// Extra `--set` assignments.
    Set(&'static [&'static str]),
    /// A text replacement in the scene file (which must occur in it).
    Replace(&'static str, &'static str),
}

/// One golden: a scene from `tests/golden/scenes` (or the shipped demo), its settings, and how
/// to switch the feature it shows off.
struct Golden {
    name: &'static str,
    scene: &'static str,
    set: &'static [&'static str],
    off: Off,
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn scene_path(scene: &str) -> PathBuf {
    match scene {
        "demo" => repo("assets/demo.scene.ron"),
        name => repo(&format!("tests/golden/scenes/{name}.scene.ron")),
    }
}

/// Renders `path` (or, with `replace`, a copy of it edited so, written beside a temporary file
/// with its asset paths made absolute) at [`SIZE`] under validation.
fn render(path: &Path, set: &[&str], replace: Option<(&str, &str)>) -> RgbaImage {
    let path = match replace {
        None => path.to_owned(),
        Some((from, to)) => {
            let text = std::fs::read_to_string(path).expect("scene file");
            assert!(text.contains(from), "{}: no '{from}' to switch the feature off", path.display());
            let dir = path.parent().unwrap().display().to_string();
            let edited = text.replace(from, to).replace("Some(\"", &format!("Some(\"{dir}/"));
            let edited = edited.replace(", \"sky_", &format!(", \"{dir}/sky_"));
            let edited = edited
                .replace("Gltf(\"", &format!("Gltf(\"{dir}/"))
                .replace("GltfMesh(\"", &format!("GltfMesh(\"{dir}/"));
            let copy = std::env::temp_dir().join(format!(
                "coal-golden-off-{}-{}",
                std::process::id(),
                path.file_name().unwrap().to_string_lossy()
            ));
            std::fs::write(&copy, edited).expect("temp scene");
            copy
        }
    };
    let mut scene = load_scene(None, Some(&path)).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let output = common::render_validated_with(&mut scene, (SIZE, SIZE), vk::Format::R8G8B8A8_SRGB, set);
    RgbaImage::from_raw(SIZE, SIZE, output.image.to_rgba8()).expect("an RGBA8 image")
}

/// Renders `case` for the test named `feature` and judges it against its golden, then proves the
/// threshold sees the feature.
fn check(case: &Golden, feature: &str) {
    let path = scene_path(case.scene);
    let rendered = render(&path, case.set, None);
    let golden_path = repo(&format!("tests/golden/{}.png", case.name));
    if std::env::var_os("COAL_BLESS").is_some() {
        rendered.save(&golden_path).expect("write golden");
        eprintln!("blessed {}", golden_path.display());
    }
    let golden = image::open(&golden_path)
        .unwrap_or_else(|e| panic!("{}: {e} (COAL_BLESS=1 creates it)", golden_path.display()))
        .to_rgba8();
    let on = golden_score(&golden, &rendered);
    let off_image = match case.off {
        Off::Set(extra) => render(&path, &[case.set, extra].concat(), None),
        Off::Replace(from, to) => render(&path, case.set, Some((from, to))),
    };
    let off = golden_score(&golden, &off_image);
    eprintln!(
        "{}: on FLIP {:.5}, {:.3}% differing; off FLIP {:.5}, {:.3}% differing",
        case.name,
        on.0,
        on.1 * 100.0,
        off.0,
        off.1 * 100.0
    );
    if !golden_passes(on) {
        let actual = std::env::temp_dir().join(format!("coal_golden_{}_actual.png", case.name));
        let _ = rendered.save(&actual);
        panic!(
            "{feature}: {} differs from {}: FLIP mean {:.5} (max {GOLDEN_MAX_FLIP_MEAN}), {:.3}% of pixels off by \
             more than {GOLDEN_CHANNEL_TOLERANCE} (max {:.3}%); the render is in {}",
            case.name,
            golden_path.display(),
            on.0,
            on.1 * 100.0,
            GOLDEN_MAX_DIFFERING * 100.0,
            actual.display()
        );
    }
    assert!(
        !golden_passes(off),
        "{feature}: with the feature off, {} still passes (FLIP {:.5}, {:.3}% differing): the threshold cannot see it",
        case.name,
        off.0,
        off.1 * 100.0
    );
}

macro_rules! goldens {
    ($($test:ident: $case:expr;)*) => {$(
        #[test]
        fn $test() {
            check(&$case, stringify!($test));
        }
    )*};
}

goldens! {
    gltf_masked: Golden {
        name: "gltf_masked",
        scene: "gltf_masked",
        set: &["bloom=off"],
        // The fence opaque: a solid panel and a solid shadow instead of bars.
        off: Off::Replace("\"fence\")))", "\"fence\"), material: Some((alpha_mode: Some(Opaque)))))"),
    };
    gltf_pbr: Golden {
        name: "gltf_pbr",
        scene: "gltf_pbr",
        set: &["bloom=off"],
        // Every material of the file replaced by a plain one: no texture slot left.
        off: Off::Replace("pbr.gltf\")))", "pbr.gltf\"), material: Some(())))"),
    };
    forward_transparent: Golden {
        name: "forward_transparent",
        scene: "transparent",
        set: &["path=forward", "bloom=off"],
        off: Off::Replace("(0.2, 0.4, 1.0, 0.5)", "(0.2, 0.4, 1.0, 0.0)"),
    };
    deferred_transparent: Golden {
        name: "deferred_transparent",
        scene: "transparent",
        set: &["path=deferred", "bloom=off"],
        off: Off::Replace("(0.2, 0.4, 1.0, 0.5)", "(0.2, 0.4, 1.0, 0.0)"),
    };
    deferred_opaque_shading: Golden {
        name: "deferred_opaque",
        scene: "shadow_sun",
        set: &["path=deferred", "bloom=off", "shadows=off"],
        off: Off::Replace("(0.8, 0.2, 0.15, 1.0), roughness: 0.5", "(0.8, 0.2, 0.15, 1.0), roughness: 0.05"),
    };
    sun_shadow: Golden { name: "shadow_sun", scene: "shadow_sun", set: &["bloom=off"], off: Off::Set(&["shadows=off"]) };
    spot_shadow: Golden { name: "shadow_spot", scene: "shadow_spot", set: &["bloom=off"], off: Off::Set(&["shadows=off"]) };
    // Sixteen spot lights share the shadow atlas, each casting its own shadow of the pillar.
    sixteen_spot_shadows: Golden {
        name: "shadow_spots16",
        scene: "shadow_spots16",
        set: &["bloom=off"],
        off: Off::Set(&["shadows=off"]),
    };
    point_shadow: Golden {
        name: "shadow_point",
        scene: "shadow_point",
        set: &["bloom=off"],
        off: Off::Set(&["shadows=off"]),
    };
    bloom: Golden { name: "demo", scene: "demo", set: &[], off: Off::Set(&["bloom=off"]) };
    grayscale: Golden { name: "grayscale", scene: "demo", set: &["grayscale=on"], off: Off::Set(&["grayscale=off"]) };
    blur: Golden { name: "blur", scene: "demo", set: &["blur=1.5"], off: Off::Set(&["blur=0"]) };
    ground_grid: Golden { name: "grid", scene: "demo", set: &["grid=on"], off: Off::Set(&["grid=off"]) };
    tonemapping: Golden { name: "demo", scene: "demo", set: &["tonemapper=aces"], off: Off::Set(&["tonemapper=none"]) };
    sky_cube: Golden { name: "sky_cube", scene: "sky_cube", set: &["bloom=off"], off: Off::Set(&["sky=off"]) };
    sky_procedural: Golden {
        name: "sky_procedural",
        scene: "sky_procedural",
        set: &["bloom=off", "sky=on"],
        off: Off::Set(&["sky=off"]),
    };
    textured: Golden {
        name: "materials",
        scene: "materials",
        set: &["bloom=off"],
        off: Off::Replace("base_color_texture: Some(\"checker.png\"), ", ""),
    };
    normal_mapped: Golden {
        name: "materials",
        scene: "materials",
        set: &["bloom=off"],
        off: Off::Replace(", normal_texture: Some(\"bumps.png\")", ""),
    };
}
