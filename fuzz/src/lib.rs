//! What the fuzz targets check, one function per loader: each feeds one input to the loader's
//! byte entry point and panics (a libFuzzer crash) unless the loader kept its contract:
//! an `Err` whose message names the file, or an `Ok` whose data is finite wherever it reaches
//! the GPU (vertices, material factors, light and camera parameters, float texels).
//!
//! The same file is compiled into `engine/tests/fuzz_regressions.rs` (by `#[path]`), so every
//! input saved under `fuzz/regressions/` is checked by the ordinary stable `cargo test` with
//! exactly these assertions. It therefore depends on nothing but `coal_engine` and std.

use coal_engine::frame::FrameScene;
use coal_engine::scene::Transform;
use coal_engine::scene_file::{load_scene_source, scene_file_text, SaveExtras, SceneFileError};
use coal_engine::skybox::{cube_to_equirect, decode_skybox_bytes, SkyboxImage, MAX_SKY_RADIANCE};
use coal_engine::texture::{load_texture_bytes, MAX_IMAGE_SIDE};
use coal_engine::{load_gltf_bytes, load_obj_bytes, ColorSpace, Material, MeshData, TextureData};
use std::path::{Path, PathBuf};

/// Separates the OBJ part of an `obj_mtl` input from its MTL part (the first NUL byte: an
/// OBJ or MTL never needs one).
pub const MTL_SEPARATOR: u8 = 0;

/// A folder of this process and thread, created on first use: the scene target's asset base
/// (kept empty, so only hostile absolute or `..` paths reach real files) or the OBJ target's
/// place for its MTL part.
fn scratch_dir(what: &str) -> PathBuf {
    let thread = format!("{:?}", std::thread::current().id()).replace(|c: char| !c.is_ascii_digit(), "");
    let dir = std::env::temp_dir().join(format!("coal-fuzz-{what}-{}-{thread}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create a scratch folder");
    dir
}

fn assert_names_file(message: &str, file: &Path) {
    let file = file.display().to_string();
    assert!(message.starts_with(&file), "the error does not start with the file {file}: {message}");
    assert!(message.len() > file.len() + 2, "the error names no problem: {message}");
}

fn finite(xs: &[f32]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

/// A scene file (`name` in messages), loaded with an empty folder as its asset base; a scene
/// that loads also goes through the in-place save: unchanged, it saves as the very same text,
/// and with every entity moved, the edited text loads back with the moves.
pub fn scene_file(data: &[u8], name: &str) {
    // Scene files are text: the loader takes `&str`, so bytes that are not UTF-8 never reach it.
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = Path::new(name);
    let base = scratch_dir("scene");
    match load_scene_source(text.to_string(), path, &base, &|_| {}) {
        Err(SceneFileError::Asset(e)) => assert_names_file(&e.to_string(), e.path()),
        Err(e) => assert_names_file(&e.to_string(), path),
        Ok(loaded) => {
            let mut scene = loaded.scene;
            scene.update(0.0);
            check_frame(&scene.extract(1.0));
            let assets = &scene.assets;
            assets.meshes.iter().for_each(|m| check_mesh(m));
            assets.materials.iter().for_each(|m| check_material(&m.material));
            assets.textures.iter().for_each(|t| check_texture(t));
            if let Some(sky) = &assets.skybox {
                check_sky(sky);
            }
            check_in_place_save(text, path, &base, &mut scene, &loaded.source, &loaded.settings);
        }
    }
}

fn check_in_place_save(
    text: &str,
    path: &Path,
    base: &Path,
    scene: &mut coal_engine::scene::Scene,
    source: &coal_engine::scene_file::SceneSource,
    settings: &std::collections::BTreeMap<String, String>,
) {
    let mut tuned = coal_engine::settings::RenderSettings::default();
    let _ = coal_engine::scene_file::apply_settings(&mut tuned, settings);
    let extras = SaveExtras { settings: Some(&tuned), ..SaveExtras::default() };
    // Scripts are left out here (no Lua in this crate): a file with scripts is not unchanged.
    if !text.contains("script") {
        let same = scene_file_text(scene, base, Some(source), &extras).expect("an unchanged scene saves");
        assert_eq!(same, text, "an unchanged scene must save as the very same text");
    }
    let mut moved = Vec::new();
    for (e, t) in scene.world.query_mut::<&mut Transform>() {
        t.translation.x = (t.translation.x + 1.0).clamp(-1e30, 1e30);
        moved.push((e, t.translation.x));
    }
    let edited = scene_file_text(scene, base, Some(source), &extras).expect("an edited scene saves");
    let again = load_scene_source(edited.clone(), path, base, &|_| {})
        .unwrap_or_else(|e| panic!("the edited file must load: {e}\n{edited}"));
    let mut xs: Vec<f32> =
        again.scene.world.query::<&Transform>().iter().map(|(_, t)| t.translation.x).collect();
    let mut want: Vec<f32> = moved.iter().map(|(_, x)| *x).collect();
    xs.sort_by(f32::total_cmp);
    want.sort_by(f32::total_cmp);
    let same = |a: &f32, b: &f32| a == b || (a.is_nan() && b.is_nan());
    assert!(
        xs.len() == want.len() && xs.iter().zip(&want).all(|(a, b)| same(a, b)),
        "the edited file holds the moves: {xs:?} != {want:?}\n{edited}"
    );
}

/// An OBJ with an optional MTL library: the input up to the first [`MTL_SEPARATOR`] is the
/// OBJ (`name` in messages), the rest is written next to it as `fuzz.mtl`, which the OBJ
/// part names with an `mtllib` line put in front of it.
pub fn obj_mtl(data: &[u8], name: &str) {
    let dir = scratch_dir("obj");
    let (obj, mtl) = match data.iter().position(|&b| b == MTL_SEPARATOR) {
        Some(at) => (&data[..at], Some(&data[at + 1..])),
        None => (data, None),
    };
    let mut text = Vec::with_capacity(obj.len() + 20);
    if let Some(mtl) = mtl {
        std::fs::write(dir.join("fuzz.mtl"), mtl).expect("write the MTL part");
        text.extend_from_slice(b"mtllib fuzz.mtl\n");
    } else {
        let _ = std::fs::remove_file(dir.join("fuzz.mtl"));
    }
    text.extend_from_slice(obj);
    // The name keeps the folder the MTL is in, as a real OBJ's path would.
    let path = dir.join(name);
    match load_obj_bytes(&text, &path) {
        Err(e) => assert_names_file(&e.to_string(), &path),
        Ok(model) => {
            assert!(!model.meshes.is_empty(), "an Ok model without meshes");
            assert!(
                finite(&model.aabb.min.to_array()) && finite(&model.aabb.max.to_array()),
                "{:?}",
                model.aabb
            );
            for mesh in &model.meshes {
                check_mesh(mesh);
                if let Some(m) = mesh.material {
                    assert!(
                        m < model.materials.len(),
                        "mesh '{}' names material {m} of {}",
                        mesh.name,
                        model.materials.len()
                    );
                }
            }
            model.materials.iter().for_each(check_material);
        }
    }
}

/// An image file (`name` in messages) decoded as a texture and as a skybox (the float path:
/// HDR texels, sanitising and the cube resampling).
pub fn image(data: &[u8], name: &str) {
    let path = Path::new(name);
    match load_texture_bytes(data, path, ColorSpace::Srgb) {
        Err(e) => assert_names_file(&e.to_string(), path),
        Ok(texture) => check_texture(&texture),
    }
    match decode_skybox_bytes(data, path) {
        Err(e) => assert_names_file(&e.to_string(), path),
        Ok(sky) => {
            check_sky(&sky);
            // Six copies of a small square face exercise the cube path's resampling too.
            if sky.width == sky.height && sky.width <= 64 {
                check_sky(&cube_to_equirect(&std::array::from_fn(|_| sky.clone())));
            }
        }
    }
}

fn check_frame(frame: &FrameScene) {
    let c = &frame.camera;
    assert!(c.view_projection(1.0).is_finite(), "camera {c:?}");
    for v in [frame.sky_ambient, frame.ground_ambient, frame.background] {
        assert!(v.is_finite(), "environment {v}");
    }
    for l in &frame.lights {
        let s = &l.shadow;
        assert!(l.position.is_finite() && l.direction.is_finite() && l.radiance.is_finite(), "light {l:?}");
        // Directional lights have an infinite range by design; NaN is never meant.
        assert!(!l.range.is_nan() && l.cos_inner.is_finite() && l.cos_outer.is_finite(), "light {l:?}");
        assert!(finite(&[s.constant_bias, s.slope_bias, s.normal_offset, s.source_size]), "shadow {s:?}");
    }
    for d in &frame.draws {
        assert!(d.world.is_finite() && d.normal_matrix().is_finite(), "draw {:?}", d.world);
    }
}

/// A `.gltf` or `.glb` file (GLB when the input starts with its magic), named `name` in an
/// empty scratch folder: external buffers and images are missing, so only data URIs and the
/// GLB chunk load. A model that loads must have finite meshes and materials, indices and
/// material references in range, and finite node transforms, lights and cameras.
pub fn gltf(data: &[u8], name: &str) {
    let path = scratch_dir("gltf").join(name);
    match load_gltf_bytes(data, &path) {
        Err(e) => assert_names_file(&e.to_string(), &path),
        Ok(model) => {
            assert!(!model.meshes.is_empty(), "an Ok model without meshes");
            for mesh in &model.meshes {
                check_mesh(mesh);
                if let Some(m) = mesh.material {
                    assert!(m < model.materials.len(), "mesh '{}' names material {m}", mesh.name);
                }
            }
            for m in &model.materials {
                check_material(&m.material);
                let slots = coal_engine::frame::TextureSlot::ALL;
                for t in slots.iter().filter_map(|&slot| m.texture(slot)) {
                    assert!(t < model.textures.len(), "material '{}' names texture {t}", m.material.name);
                }
                for s in &m.sampling {
                    assert!(s.transform.rows().iter().flatten().all(|x| x.is_finite()), "{s:?}");
                    assert!(s.uv_set <= 1, "{s:?}");
                }
                let numbers = [m.material.normal_scale, m.material.occlusion_strength];
                let cutoff = m.material.alpha_cutoff().unwrap_or(0.5);
                assert!(
                    numbers.iter().all(|x| x.is_finite()) && (0.0..=1.0).contains(&cutoff),
                    "{:?}",
                    m.material
                );
            }
            model.textures.iter().for_each(check_texture);
            for (i, node) in model.nodes.iter().enumerate() {
                assert!(
                    node.parent.is_none_or(|p| p < i),
                    "node {i}'s parent {:?} comes after it",
                    node.parent
                );
                assert!(node.transform.matrix().is_finite(), "node {i}: {:?}", node.transform);
                assert!(node.meshes.iter().all(|&m| m < model.meshes.len()), "node {i}: {:?}", node.meshes);
                if let Some(l) = node.light {
                    assert!(l.color.is_finite() && l.intensity.is_finite() && l.range.is_finite(), "{l:?}");
                }
                if let Some(c) = node.camera {
                    assert!(c.fov_y.is_finite() && c.near.is_finite(), "{c:?}");
                }
            }
        }
    }
}

fn check_mesh(mesh: &MeshData) {
    let n = mesh.vertices.len();
    assert!(mesh.indices.len() % 3 == 0, "mesh '{}': {} indices", mesh.name, mesh.indices.len());
    if let Some(&i) = mesh.indices.iter().find(|&&i| i as usize >= n) {
        panic!("mesh '{}': index {i} of {n} vertices", mesh.name);
    }
    for v in &mesh.vertices {
        assert!(finite(&v.position) && finite(&v.normal) && finite(&v.uv) && finite(&v.tangent), "{v:?}");
        // The shaders use normals as they are: they must be unit length.
        let length = v.normal.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((length - 1.0).abs() < 1e-3, "mesh '{}': normal {:?}", mesh.name, v.normal);
    }
}

fn check_material(m: &Material) {
    assert!(finite(&m.base_color) && finite(&m.emissive), "material {m:?}");
    assert!((0.0..=1.0).contains(&m.metallic) && (0.0..=1.0).contains(&m.roughness), "material {m:?}");
}

fn check_texture(t: &TextureData) {
    assert!(
        t.width >= 1 && t.height >= 1 && t.width.max(t.height) <= MAX_IMAGE_SIDE,
        "{}x{}",
        t.width,
        t.height
    );
    // Loaders give the first level; the renderer makes the rest on the GPU.
    assert_eq!(t.mips.len(), 1, "{}x{}: one level", t.width, t.height);
    for (level, mip) in t.mips.iter().enumerate() {
        let (w, h) = t.mip_extent(level);
        assert_eq!(mip.len(), w as usize * h as usize * 4, "mip {level}");
    }
}

fn check_sky(sky: &SkyboxImage) {
    assert!(sky.width >= 1 && sky.height >= 1, "{}x{} sky", sky.width, sky.height);
    assert_eq!(sky.texels.len(), sky.width as usize * sky.height as usize);
    let bad = sky.texels.iter().flatten().find(|x| !(0.0..=MAX_SKY_RADIANCE).contains(*x));
    assert!(bad.is_none(), "sky texel {bad:?}");
}
