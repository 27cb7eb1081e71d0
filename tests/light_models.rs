//! The lit passes carry only the light models their surfaces use (a pass of PBR materials has
//! no Blinn-Phong code), and a surface looks the same whichever models share the frame with it.

mod common;

use coal::scenes::{single_mesh_scene, LoadedScene};
use coal_engine::frame::{MaterialAsset, MaterialId, MeshId, ModelSource};
use coal_engine::glam::Vec3;
use coal_engine::material::LightModel;
use coal_engine::scene::Transform;
use coal_engine::{Camera, MeshData};
use coal_vk::vk;
use common::render_validated_with;

/// A floor (material 0) and two balls far apart: the left one of material 0, the right one of
/// material 1, a glossy copy of it.
fn two_balls() -> LoadedScene {
    let mut scene = single_mesh_scene(MeshData::plane(10.0, 1.0), Vec3::new(0.3, -1.0, -0.4), Vec3::NEG_Y);
    let mut camera = Camera::default();
    camera.look_at(Vec3::new(0.0, 3.0, 6.0), Vec3::new(0.0, 0.5, 0.0));
    scene.camera = Some(camera);
    let assets = &mut scene.scene.assets;
    let mut glossy: MaterialAsset = assets.materials[0].clone();
    glossy.material.roughness = 0.3;
    glossy.material.base_color = [0.8, 0.3, 0.2, 1.0];
    assets.materials.push(glossy);
    assets.meshes.push(MeshData::uv_sphere(0.9, 32, 16).into());
    let left = assets.add_model("left", vec![(MeshId(1), MaterialId(0))], ModelSource::Generated);
    let right = assets.add_model("right", vec![(MeshId(1), MaterialId(1))], ModelSource::Generated);
    scene.scene.spawn_model(left, Transform::from_translation(Vec3::new(-2.0, 0.9, 0.0)));
    scene.scene.spawn_model(right, Transform::from_translation(Vec3::new(2.0, 0.9, 0.0)));
    scene.update(0.0);
    scene
}

fn with_models(scene: &mut LoadedScene, models: [LightModel; 2]) {
    for (asset, model) in scene.scene.assets.materials.iter_mut().zip(models) {
        asset.material.light_model = model;
    }
}

/// Linear RGB of an HDR render.
fn render(scene: &mut LoadedScene, path: &str) -> Vec<[f32; 4]> {
    let format = vk::Format::R32G32B32A32_SFLOAT;
    render_validated_with(scene, (128, 96), format, &[path, "bloom=off"]).image.to_f32()
}

fn close(a: [f32; 4], b: [f32; 4]) -> bool {
    (0..3).all(|c| (a[c] - b[c]).abs() <= 1e-4 * a[c].abs().max(b[c].abs()).max(1.0))
}

#[test]
fn each_surface_keeps_its_light_model_whatever_else_the_frame_shades() {
    use LightModel::{BlinnPhong, Pbr};
    let mut scene = two_balls();
    for path in ["path=forward", "path=deferred"] {
        // Every surface PBR, every surface Blinn-Phong (passes with one model's code), and the
        // right ball alone Blinn-Phong (passes with both, each pixel choosing).
        with_models(&mut scene, [Pbr, Pbr]);
        let pbr = render(&mut scene, path);
        with_models(&mut scene, [BlinnPhong, BlinnPhong]);
        let blinn_phong = render(&mut scene, path);
        with_models(&mut scene, [Pbr, BlinnPhong]);
        let mixed = render(&mut scene, path);
        let (mut as_pbr, mut as_blinn_phong) = (0, 0);
        for (i, &m) in mixed.iter().enumerate() {
            let (p, b) = (close(m, pbr[i]), close(m, blinn_phong[i]));
            assert!(
                p || b,
                "{path}: pixel {i} is neither model's: {m:?}, {:?}, {:?}",
                pbr[i],
                blinn_phong[i]
            );
            as_pbr += usize::from(p && !b);
            as_blinn_phong += usize::from(b && !p);
        }
        // The right ball (about 500 pixels here) shows Blinn-Phong, the floor and the left
        // ball PBR: the models differ there, so each single-model frame really used its own.
        assert!(as_blinn_phong > 200, "{path}: {as_blinn_phong} pixels shaded as Blinn-Phong alone");
        assert!(as_pbr > 2000, "{path}: {as_pbr} pixels shaded as PBR alone");
    }
}
