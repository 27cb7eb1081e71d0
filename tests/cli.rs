//! The `coal` command line as a user runs it: exit statuses, one-line errors, never a panic.

mod common;

use common::run::{assert_clean_run, assert_exit, coal};
use std::path::{Path, PathBuf};
use std::process::Output;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("coal-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The lines a user sees, without the tracing log lines of libraries.
fn error_lines(o: &Output) -> Vec<String> {
    stderr(o).lines().filter(|l| l.starts_with("error:")).map(str::to_owned).collect()
}

#[test]
fn render_validate_writes_the_demo_image() {
    let dir = temp_dir("demo");
    let out = dir.join("x.png");
    let o = coal(&["render", "--validate", "--size", "256x256", "--out", out.to_str().unwrap()]);
    assert_clean_run(&o);
    let img = image::open(&out).expect("a PNG").to_rgba8();
    assert_eq!(img.dimensions(), (256, 256));
}

#[test]
fn missing_obj_exits_2_with_one_line_naming_it() {
    let o = coal(&["render", "--obj", "no/such/model.obj", "--out", "/dev/null"]);
    assert_exit(&o, 2, false);
    let lines = error_lines(&o);
    assert_eq!(lines.len(), 1, "{}", stderr(&o));
    assert!(lines[0].contains("no/such/model.obj"), "{}", lines[0]);
}

#[test]
fn malformed_obj_exits_2_naming_file_and_line() {
    let dir = temp_dir("malformed");
    let obj = dir.join("bad.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n").unwrap();
    let o = coal(&["render", "--obj", obj.to_str().unwrap(), "--out", dir.join("o.png").to_str().unwrap()]);
    assert_exit(&o, 2, false);
    let lines = error_lines(&o);
    assert_eq!(lines.len(), 1, "{}", stderr(&o));
    assert!(lines[0].contains("bad.obj:4"), "{}", lines[0]);
}

#[test]
fn missing_texture_renders_the_fallback_with_a_warning() {
    let dir = temp_dir("missing-texture");
    std::fs::write(dir.join("quad.mtl"), "newmtl m\nKd 1 1 1\nmap_Kd nonexistent.png\n").unwrap();
    std::fs::write(
        dir.join("quad.obj"),
        // Faces -Z, toward the auto-framing camera (which looks from -Z, like Spot faces).
        "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 -1\nusemtl m\nf 4/4/1 3/3/1 2/2/1 1/1/1\n",
    )
    .unwrap();
    let out = dir.join("o.png");
    let o =
        coal(&["render", "--obj", dir.join("quad.obj").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_clean_run(&o);
    assert!(
        stderr(&o).lines().any(|l| l.starts_with("warning:") && l.contains("nonexistent.png")),
        "{}",
        stderr(&o)
    );
    // The checker fallback is magenta and black: magenta pixels must be visible.
    let img = image::open(&out).unwrap().to_rgba8();
    let magenta = img.pixels().filter(|p| p[0] > 120 && p[1] < 60 && p[2] > 120).count();
    assert!(magenta > 500, "only {magenta} magenta pixels");
}

#[test]
fn unwritable_output_exits_2() {
    let o = coal(&["render", "--out", "/nonexistent-dir/x.png"]);
    assert_exit(&o, 2, false);
    assert!(error_lines(&o)[0].contains("/nonexistent-dir/x.png"));
}

#[test]
fn view_without_a_display_says_so_and_names_the_headless_command() {
    let o = coal(&["view", "--frames", "1"]);
    assert_exit(&o, 2, false);
    let lines = error_lines(&o);
    assert_eq!(lines.len(), 1);
    assert!(lines[0].contains("no display") && lines[0].contains("coal render"), "{}", lines[0]);
}

/// A corpus list: `FILE<TAB>TEXT` lines of `refused.txt` (files Coal must refuse, with the
/// text the error must contain) or `hidden.txt` (files that load but show nothing from the
/// `--obj` viewpoint, with the reason).
fn corpus_list(corpus: &Path, list: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(corpus.join(list)).expect("the corpus list");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_once('\t').map(|(f, w)| (f.to_owned(), w.to_owned())).expect("FILE<TAB>TEXT"))
        .collect()
}

/// Pixels of a rendered image that differ from its top-left (background) pixel by more than 8
/// in some channel: a model that renders shows up as many of them.
fn pixels_off_background(png: &Path) -> usize {
    let image = image::open(png).expect("a PNG").to_rgb8();
    let background = *image.get_pixel(0, 0);
    image.pixels().filter(|p| p.0.iter().zip(background.0).any(|(a, b)| a.abs_diff(b) > 8)).count()
}

/// The corpus's expectation lists.
struct CorpusLists {
    refused: Vec<(String, String)>,
    hidden: Vec<(String, String)>,
}

/// One corpus file rendered at 64x64: a refused file exits 2 with one error naming it and the
/// expected reason; every other file exits 0, clean under validation, with the model visible.
fn judge_corpus_file(file: &Path, lists: &CorpusLists, dir: &Path) -> Option<String> {
    let name = file.file_name().unwrap().to_string_lossy().into_owned();
    let out = dir.join(format!("{name}.png"));
    let o =
        coal(&["render", "--obj", file.to_str().unwrap(), "--size", "64x64", "--out", out.to_str().unwrap()]);
    let code = o.status.code();
    match lists.refused.iter().find(|(f, _)| *f == name) {
        Some((_, why)) => {
            let lines = error_lines(&o);
            let named = lines.len() == 1 && lines[0].contains(&name) && lines[0].contains(why.as_str());
            (code != Some(2) || !named)
                .then(|| format!("{name}: must be refused with '{why}': exit {code:?}\n{}", stderr(&o)))
        }
        None if code != Some(0) || common::run::validation_counts(&o).is_none_or(|(e, w, _)| e + w > 0) => {
            Some(format!("{name}: must render cleanly: exit {code:?}\n{}", stderr(&o)))
        }
        None => {
            let visible = pixels_off_background(&out);
            match lists.hidden.iter().find(|(f, _)| *f == name) {
                Some((_, why)) => (visible >= 16).then(|| {
                    format!(
                        "{name}: listed as hidden ({why}) but {visible} pixels show it: update hidden.txt"
                    )
                }),
                None => (visible < 16)
                    .then(|| format!("{name}: rendered, but only {visible} pixels show the model")),
            }
        }
    }
}

/// Every file of the tinyobjloader corpus renders something, or is one of the files that must be
/// refused and is, with a message naming it and the reason: never a panic, a crash or a
/// validation message.
#[test]
fn every_corpus_obj_renders_or_is_refused_as_expected() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tinyobjloader");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&corpus)
        .unwrap_or_else(|e| panic!("{}: {e}", corpus.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    files.sort();
    assert!(files.len() >= 40, "corpus looks incomplete: {} files", files.len());
    let lists = CorpusLists {
        refused: corpus_list(&corpus, "refused.txt"),
        hidden: corpus_list(&corpus, "hidden.txt"),
    };
    assert_eq!((lists.refused.len(), lists.hidden.len()), (8, 3));
    let dir = temp_dir("corpus");
    let failures: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = files
            .chunks(files.len().div_ceil(2))
            .map(|chunk| {
                let (dir, lists) = (&dir, &lists);
                s.spawn(move || {
                    chunk.iter().filter_map(|f| judge_corpus_file(f, lists, dir)).collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The shipped demo scene renders from its file, and editing a light's colour in the file
/// changes the image where that light falls.
#[test]
fn editing_a_light_colour_in_the_scene_file_changes_the_render() {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let text = std::fs::read_to_string(assets.join("demo.scene.ron")).expect("demo scene");
    // Copies outside assets/ must still find Spot: make its paths absolute.
    let text = text.replace("\"spot/", &format!("\"{}/spot/", assets.display()));
    let warm = "color: (1.0, 0.6, 0.3)";
    assert_eq!(text.matches(warm).count(), 1, "the demo's warm lamp colour moved; update this test");
    let dir = temp_dir("light-colour");
    let mut means = Vec::new();
    for (name, scene) in [("original", text.clone()), ("green", text.replace(warm, "color: (0.0, 1.0, 0.0)"))]
    {
        let path = dir.join(format!("{name}.scene.ron"));
        std::fs::write(&path, scene).unwrap();
        let out = dir.join(format!("{name}.png"));
        let o = coal(&["render", "--scene", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_clean_run(&o);
        let img = image::open(&out).unwrap().to_rgba8();
        let n = img.pixels().count() as f64;
        let mean = |c: usize| img.pixels().map(|p| p[c] as f64).sum::<f64>() / n;
        means.push([mean(0), mean(1), mean(2)]);
    }
    let (before, after) = (means[0], means[1]);
    assert!(after[0] < before[0] - 1.0, "red should drop: {before:?} -> {after:?}");
    assert!(after[1] > before[1] + 1.0, "green should rise: {before:?} -> {after:?}");
}

/// A ground plane seen from straight above, lit by a sun from +X and above, with `material`.
fn lit_plane_scene(material: &str) -> String {
    format!(
        "(version: 1, entities: [
            (id: 0, transform: (translation: (0.0, 3.0, 0.0), rotation: (-0.70710677, 0.0, 0.0, 0.70710677)),
             camera: Some((fov_y_degrees: 40.0, near: 0.05))),
            (id: 1, transform: (scale: (4.0, 1.0, 4.0)), render: Some((model: Plane, material: Some({material})))),
            (id: 2, transform: (rotation: (-0.5, 0.5, 0.0, 0.70710677)),
             light: Some((kind: Directional, color: (1.0, 1.0, 1.0), intensity: 1.0, casts_shadows: false))),
        ])"
    )
}

#[test]
fn normal_map_bends_the_shading_normal_through_the_tangent_frame() {
    let dir = temp_dir("normal-map");
    // Tangent-space normals tilted 30 degrees toward +U (+X on the plane, toward the sun) and -U.
    for (file, x) in [("toward.png", 0.5f32), ("away.png", -0.5)] {
        let n = [(x * 0.5 + 0.5) * 255.0, 127.5, (0.866f32 * 0.5 + 0.5) * 255.0].map(|c| c.round() as u8);
        image::RgbaImage::from_pixel(8, 8, image::Rgba([n[0], n[1], n[2], 255]))
            .save(dir.join(file))
            .unwrap();
    }
    let mut means = Vec::new();
    for (name, map) in [("flat", None), ("toward", Some("toward.png")), ("away", Some("away.png"))] {
        let map = map.map_or(String::new(), |m| format!(", normal_texture: Some(\"{m}\")"));
        let material = format!("(base_color: (0.5, 0.5, 0.5, 1.0), roughness: 0.9{map})");
        let path = dir.join(format!("{name}.scene.ron"));
        std::fs::write(&path, lit_plane_scene(&material)).unwrap();
        let out = dir.join(format!("{name}.png"));
        let args =
            ["render", "--scene", path.to_str().unwrap(), "--size", "64x64", "--out", out.to_str().unwrap()];
        let o = coal(&[&args[..], &["--check-finite", "--set", "bloom=off"]].concat());
        assert_clean_run(&o);
        let img = image::open(&out).unwrap().to_luma8();
        means.push(img.pixels().map(|p| p[0] as f64).sum::<f64>() / img.pixels().count() as f64);
    }
    // N.L goes from cos 45 (0.71) to cos 15 (0.97) toward the sun and cos 75 (0.26) away from it.
    let [flat, toward, away] = [means[0], means[1], means[2]];
    assert!(toward > flat * 1.04, "normal map toward the sun: flat {flat} vs {toward}");
    assert!(away < flat * 0.8, "normal map away from the sun: flat {flat} vs {away}");
}

/// The lit plane with a box above it of base colour `box_color` (RGBA), or no box.
fn plane_and_box(box_color: Option<&str>) -> String {
    let mut scene = lit_plane_scene("(base_color: (0.8, 0.8, 0.8, 1.0), roughness: 0.9)");
    if let Some(c) = box_color {
        let entity = format!(
            "(id: 3, transform: (translation: (0.0, 0.6, 0.0), scale: (1.0, 0.5, 1.0)),
              render: Some((model: Cube, casts_shadows: false, material: Some((base_color: {c}, roughness: 0.5))))),\n        ])"
        );
        scene = scene.replacen("])", &entity, 1);
    }
    scene
}

#[test]
fn transparent_objects_blend_over_the_scene_in_both_paths() {
    let dir = temp_dir("transparent");
    let render = |name: &str, scene: String, path: &str| {
        let file = dir.join(format!("{name}.scene.ron"));
        std::fs::write(&file, scene).unwrap();
        let out = dir.join(format!("{name}-{path}.png"));
        let path_setting = format!("path={path}");
        let args =
            ["render", "--scene", file.to_str().unwrap(), "--size", "64x64", "--out", out.to_str().unwrap()];
        let o =
            coal(&[&args[..], &["--check-finite", "--set", "bloom=off", "--set", &path_setting]].concat());
        assert_clean_run(&o);
        image::open(&out).unwrap().to_rgb8()
    };
    let centre = |img: &image::RgbImage| img.get_pixel(32, 32).0.map(f64::from);
    let none = render("none", plane_and_box(None), "forward");
    let clear = render("clear", plane_and_box(Some("(1.0, 0.0, 0.0, 0.0)")), "forward");
    let half = render("half", plane_and_box(Some("(1.0, 0.0, 0.0, 0.5)")), "forward");
    let solid = render("solid", plane_and_box(Some("(1.0, 0.0, 0.0, 1.0)")), "forward");
    assert_eq!(none.as_raw(), clear.as_raw(), "a fully transparent box leaves the image unchanged");
    let (n, h, s) = (centre(&none), centre(&half), centre(&solid));
    // Half-transparent red: redder than the grey plane, greener than the solid box.
    assert!(h[0] - h[1] > 20.0 && h[1] > s[1] + 20.0, "none {n:?}, half {h:?}, solid {s:?}");
    // The deferred path draws transparent objects forward too: the same image.
    let half_deferred = render("half", plane_and_box(Some("(1.0, 0.0, 0.0, 0.5)")), "deferred");
    let max_diff = half.as_raw().iter().zip(half_deferred.as_raw()).map(|(a, b)| a.abs_diff(*b)).max();
    assert!(max_diff <= Some(3), "forward and deferred differ by {max_diff:?} with a transparent box");
}

/// A scene of nothing but a camera with `rotation` (x, y, z, w) and the environment `skybox`.
fn sky_scene(rotation: &str, skybox: &str) -> String {
    format!(
        "(version: 1, environment: (sky_ambient: (0.1, 0.1, 0.1), ground_ambient: (0.1, 0.1, 0.1),
            background: (0.0, 0.0, 0.0), skybox: Some({skybox})),
          entities: [(id: 0, transform: (rotation: {rotation}), camera: Some((fov_y_degrees: 40.0, near: 0.05)))])"
    )
}

#[test]
fn skyboxes_from_an_equirectangular_hdr_and_from_six_cube_faces() {
    let dir = temp_dir("skybox");
    // Equirectangular HDR: blue sky over green ground, with one texel far beyond half-float range.
    let (w, h) = (32u32, 16u32);
    let mut texels: Vec<image::Rgb<f32>> = (0..w * h)
        .map(|i| if i / w < h / 2 { image::Rgb([0.1, 0.3, 2.0]) } else { image::Rgb([0.1, 1.0, 0.1]) })
        .collect();
    texels[3] = image::Rgb([1e9, 1e9, 1e9]);
    let file = std::fs::File::create(dir.join("sky.hdr")).unwrap();
    image::codecs::hdr::HdrEncoder::new(file).encode(&texels, w as usize, h as usize).unwrap();
    // Cube faces: +Y red, every other face grey.
    let faces = ["px", "nx", "py", "ny", "pz", "nz"];
    for f in faces {
        let c = if f == "py" { [255, 0, 0, 255] } else { [128, 128, 128, 255] };
        image::RgbaImage::from_pixel(8, 8, image::Rgba(c)).save(dir.join(format!("{f}.png"))).unwrap();
    }
    let cube = format!("Cube([{}])", faces.map(|f| format!("\"{f}.png\"")).join(", "));
    let render = |name: &str, scene: String, extra: &[&str]| {
        let path = dir.join(format!("{name}.scene.ron"));
        std::fs::write(&path, scene).unwrap();
        let out = dir.join(format!("{name}.png"));
        let args =
            ["render", "--scene", path.to_str().unwrap(), "--size", "64x64", "--out", out.to_str().unwrap()];
        let o = coal(&[&args[..], &["--check-finite", "--set", "bloom=off"], extra].concat());
        assert_clean_run(&o);
        (image::open(&out).unwrap().to_rgb8(), stderr(&o))
    };
    // Looking at the horizon (down -Z): sky above, ground below.
    let level = "(0.0, 0.0, 0.0, 1.0)";
    let (img, _) = render("equirect", sky_scene(level, "Equirect(\"sky.hdr\")"), &[]);
    let (top, bottom) = (img.get_pixel(32, 4).0, img.get_pixel(32, 60).0);
    assert!(top[2] > top[1] && top[2] > top[0] + 50, "sky above the horizon is blue: {top:?}");
    assert!(bottom[1] > bottom[0] + 50 && bottom[1] > bottom[2] + 50, "ground below is green: {bottom:?}");
    // Looking straight up the six-face cube shows its +Y face.
    let up = "(0.70710677, 0.0, 0.0, 0.70710677)";
    let (img, _) = render("cube", sky_scene(up, &cube), &[]);
    let centre = img.get_pixel(32, 32).0;
    assert!(centre[0] > 150 && centre[1] < 40 && centre[2] < 40, "+Y face straight up: {centre:?}");
    // sky=off: no sky pass, the background.
    let (img, _) = render("off", sky_scene(up, &cube), &["--set", "sky=off"]);
    assert_eq!(img.get_pixel(32, 32).0, [0, 0, 0]);
    // A missing skybox is a warning naming the file; the scene still renders.
    let (_, err) = render("missing", sky_scene(level, "Equirect(\"gone.hdr\")"), &[]);
    assert!(err.contains("gone.hdr"), "{err}");
}

#[test]
fn the_shipped_demo_script_builds_the_demo_scene() {
    let dir = temp_dir("script-demo");
    let out = dir.join("demo.png");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scripts/demo.lua");
    let o = coal(&["render", "--script", script.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_clean_run(&o);
    let golden =
        image::open(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/demo_256.png")).unwrap();
    let img = image::open(&out).unwrap();
    // The first frame of the Lua-built demo is the scene file's demo: the golden image's criteria.
    let (a, b) = (img.to_rgb8().into_raw(), golden.to_rgb8().into_raw());
    let off = a.iter().zip(&b).filter(|(x, y)| x.abs_diff(**y) > 16).count() as f64 / a.len() as f64;
    let mse = a.iter().zip(&b).map(|(x, y)| (*x as f64 - *y as f64).powi(2)).sum::<f64>() / a.len() as f64;
    let psnr = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64.powi(2) / mse).log10() };
    assert!(psnr >= 40.0 && off <= 0.005, "PSNR {psnr:.1} dB, {:.2}% off", off * 100.0);
}

#[test]
fn script_errors_name_the_file_and_line_and_a_failing_update_does_not_stop_the_render() {
    let dir = temp_dir("script-errors");
    let out = dir.join("x.png");
    // A syntax error while building: bad input, exit 2, file and line named.
    let broken = dir.join("broken.lua");
    std::fs::write(&broken, "local x = \n\n spawn(").unwrap();
    let o = coal(&["render", "--script", broken.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_exit(&o, 2, false);
    assert!(stderr(&o).contains("broken.lua:3"), "{}", stderr(&o));
    // An error in an entity's update: logged with its file and line; the frames still render.
    std::fs::write(dir.join("fails.lua"), "function update(dt)\n  error('boom')\nend\n").unwrap();
    let scene = dir.join("scene.lua");
    std::fs::write(
        &scene,
        "local e = scene.spawn { name = 'cube', render = { model = assets.cube() } }\n\
         e:attach_script('fails.lua')\n",
    )
    .unwrap();
    let o = coal(&[
        "render",
        "--script",
        scene.to_str().unwrap(),
        "--frames",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_clean_run(&o);
    assert!(stderr(&o).contains("fails.lua:2") && stderr(&o).contains("boom"), "{}", stderr(&o));
}

/// A glTF file made by `tests/data/gltf/make_gltf.py`.
fn gltf_data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gltf").join(name).to_string_lossy().into_owned()
}

#[test]
fn gltf_model_renders_its_base_colour_texture_with_no_validation_messages() {
    let dir = temp_dir("gltf-textured");
    for file in ["textured.gltf", "textured.glb"] {
        let out = dir.join(format!("{file}.png"));
        let o = coal(&[
            "render",
            "--model",
            &gltf_data(file),
            "--validate",
            "--size",
            "128x128",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_clean_run(&o);
        // The cube's faces show the texture's red, green, blue and yellow quadrants, lit.
        let img = image::open(&out).unwrap().to_rgba8();
        let count = |f: &dyn Fn(u8, u8, u8) -> bool| img.pixels().filter(|p| f(p[0], p[1], p[2])).count();
        let red = count(&|r, g, b| r > 80 && g < r / 3 && b < r / 3);
        let green = count(&|r, g, b| g > 80 && r < g / 3 && b < g / 3);
        let blue = count(&|r, g, b| b > 80 && r < b / 3 && g < b / 3);
        assert!(
            red > 100 && green > 100 && blue > 100,
            "{file}: red {red}, green {green}, blue {blue} pixels"
        );
    }
}

#[test]
fn gltf_requiring_draco_exits_2_naming_the_extension_and_the_file() {
    let o = coal(&["render", "--model", &gltf_data("draco.gltf"), "--out", "/dev/null"]);
    assert_exit(&o, 2, false);
    let lines = error_lines(&o);
    assert_eq!(lines.len(), 1, "{}", stderr(&o));
    assert!(
        lines[0].contains("draco.gltf") && lines[0].contains("KHR_draco_mesh_compression"),
        "{}",
        lines[0]
    );
}

#[test]
fn corrupt_gltf_exits_2_naming_the_file() {
    for file in ["truncated.glb", "index_out_of_range.gltf", "accessor_past_end.gltf", "node_cycle.gltf"] {
        let o = coal(&["render", "--model", &gltf_data(file), "--out", "/dev/null"]);
        assert_exit(&o, 2, false);
        let lines = error_lines(&o);
        assert_eq!(lines.len(), 1, "{}", stderr(&o));
        assert!(lines[0].contains(file), "{}", lines[0]);
    }
}
