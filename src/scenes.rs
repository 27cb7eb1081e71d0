//! The scenes the command line renders: the built-in demo and a single model, auto-framed.
//!
//! Until scene files exist these are built in code; both produce the same plain data the
//! renderer reads ([`SceneAssets`] + [`FrameScene`]).

use coal_engine::frame::{
    DirectionalLight, DrawItem, FrameScene, MaterialAsset, MaterialId, MeshId, SceneAssets,
};
use coal_engine::glam::{Mat4, Vec3};
use coal_engine::texture::{fallback_texture, load_textures_parallel, ColorSpace};
use coal_engine::{load_obj, AssetError, Camera, Material, MeshData};
use std::path::{Path, PathBuf};

/// A scene ready to upload and draw.
pub struct LoadedScene {
    /// Meshes, materials and textures.
    pub assets: SceneAssets,
    /// The first frame's description (camera, lights, draws).
    pub frame: FrameScene,
    /// Problems that did not stop loading (missing textures, dropped triangles).
    pub warnings: Vec<String>,
}

/// The project's `assets/` folder: `COAL_ASSETS` if set, else the one in the source tree.
pub fn assets_dir() -> PathBuf {
    std::env::var_os("COAL_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"))
}

const FOV_Y: f32 = 0.8;

/// The sun: from above, over the viewer's left shoulder, whichever way the camera `view_dir`
/// looks.
fn key_light(view_dir: Vec3) -> DirectionalLight {
    let forward = Vec3::new(view_dir.x, 0.0, view_dir.z).normalize_or(Vec3::NEG_Z);
    let right = forward.cross(Vec3::Y);
    DirectionalLight {
        direction: (forward * 0.5 + right * 0.6 - Vec3::Y).normalize(),
        color: Vec3::new(1.0, 0.96, 0.9),
        intensity: 3.0,
    }
}

fn frame(camera: Camera, draws: Vec<DrawItem>) -> FrameScene {
    FrameScene {
        light: key_light(camera.target - camera.eye),
        camera,
        sky_ambient: Vec3::new(0.16, 0.18, 0.22),
        ground_ambient: Vec3::new(0.06, 0.05, 0.04),
        background: Vec3::new(0.02, 0.025, 0.035),
        draws,
    }
}

/// Loads an OBJ with its materials and textures (decoded in parallel). A missing or unreadable
/// texture becomes the checker fallback and a warning; a bad OBJ is an error.
fn load_model(
    path: &Path,
    assets: &mut SceneAssets,
    warnings: &mut Vec<String>,
) -> Result<Vec<DrawItem>, AssetError> {
    let model = load_obj(path)?;
    warnings.extend(model.warnings.iter().cloned());
    let mesh_base = assets.meshes.len() as u32;
    let material_base = assets.materials.len() as u32;

    let requests: Vec<(PathBuf, ColorSpace)> = model
        .materials
        .iter()
        .filter_map(|m| m.base_color_texture.clone())
        .map(|p| (p, ColorSpace::Srgb))
        .collect();
    let mut decoded = load_textures_parallel(&requests).into_iter();
    for material in &model.materials {
        let texture = material.base_color_texture.as_ref().map(|_| match decoded.next() {
            Some(Ok(t)) => t,
            Some(Err(e)) => {
                warnings.push(format!("{e} (using the fallback texture)"));
                fallback_texture()
            }
            None => fallback_texture(),
        });
        let base_color_texture = texture.map(|t| {
            assets.textures.push(t);
            assets.textures.len() - 1
        });
        assets.materials.push(MaterialAsset { material: material.clone(), base_color_texture });
    }
    let default_material = assets.materials.len() as u32;
    assets.materials.push(MaterialAsset::default());

    let mut draws = Vec::new();
    for (i, mesh) in model.meshes.into_iter().enumerate() {
        let material = mesh
            .material
            .filter(|&m| m < model.materials.len())
            .map_or(default_material, |m| material_base + m as u32);
        draws.push(DrawItem {
            mesh: MeshId(mesh_base + i as u32),
            material: MaterialId(material),
            world: Mat4::IDENTITY,
            world_aabb: mesh.aabb,
        });
        assets.meshes.push(mesh);
    }
    Ok(draws)
}

/// One OBJ, seen from the front (+Z, the usual facing of OBJ models), right and above.
pub fn model_scene(path: &Path) -> Result<LoadedScene, AssetError> {
    let mut assets = SceneAssets::default();
    let mut warnings = Vec::new();
    let draws = load_model(path, &mut assets, &mut warnings)?;
    let bounds = draws.iter().fold(coal_engine::Aabb::EMPTY, |a, d| a.union(&d.world_aabb));
    let camera = Camera::framing(&bounds, FOV_Y, Vec3::new(-0.5, -0.35, -1.0));
    Ok(LoadedScene { assets, frame: frame(camera, draws), warnings })
}

/// The built-in demo: Keenan Crane's Spot, textured, standing on a ground plane.
pub fn demo_scene() -> Result<LoadedScene, AssetError> {
    let dir = assets_dir().join("spot");
    let mut assets = SceneAssets::default();
    let mut warnings = Vec::new();
    let mut draws = load_model(&dir.join("spot_triangulated.obj"), &mut assets, &mut warnings)?;
    // Spot's OBJ names no material: give it its texture here.
    let texture = match coal_engine::texture::load_texture(&dir.join("spot_texture.png"), ColorSpace::Srgb) {
        Ok(t) => t,
        Err(e) => {
            warnings.push(format!("{e} (using the fallback texture)"));
            fallback_texture()
        }
    };
    assets.textures.push(texture);
    assets.materials.push(MaterialAsset {
        material: Material { name: "spot".into(), roughness: 0.55, ..Material::default() },
        base_color_texture: Some(assets.textures.len() - 1),
    });
    let spot_material = MaterialId(assets.materials.len() as u32 - 1);
    for d in &mut draws {
        d.material = spot_material;
    }
    let spot_bounds = draws.iter().fold(coal_engine::Aabb::EMPTY, |a, d| a.union(&d.world_aabb));

    let ground = MeshData::plane(1.0, 1.0);
    assets.meshes.push(ground);
    assets.materials.push(MaterialAsset {
        material: Material {
            name: "ground".into(),
            base_color: [0.55, 0.56, 0.58, 1.0],
            roughness: 0.9,
            ..Material::default()
        },
        base_color_texture: None,
    });
    let size = spot_bounds.extent().max_element() * 4.0;
    let world =
        Mat4::from_translation(Vec3::new(spot_bounds.center().x, spot_bounds.min.y, spot_bounds.center().z))
            * Mat4::from_scale(Vec3::new(size, 1.0, size));
    let ground_mesh = assets.meshes.len() - 1;
    draws.push(DrawItem {
        mesh: MeshId(ground_mesh as u32),
        material: MaterialId(assets.materials.len() as u32 - 1),
        world,
        world_aabb: assets.meshes[ground_mesh].aabb.transformed(&world),
    });
    // Spot faces -Z: look at her from that side.
    let camera = Camera::framing(&spot_bounds, FOV_Y, Vec3::new(0.55, -0.3, 1.0));
    Ok(LoadedScene { assets, frame: frame(camera, draws), warnings })
}

/// One mesh with the default white material at the origin, framed along `view_dir`, lit by a
/// sun travelling along `light_dir` over a dim ambient and a black background: the scene of
/// lighting tests and start-up benchmarks.
pub fn single_mesh_scene(mesh: MeshData, view_dir: Vec3, light_dir: Vec3) -> LoadedScene {
    let aabb = mesh.aabb;
    LoadedScene {
        assets: SceneAssets {
            meshes: vec![mesh],
            materials: vec![MaterialAsset::default()],
            textures: Vec::new(),
        },
        frame: FrameScene {
            camera: Camera::framing(&aabb, FOV_Y, view_dir),
            light: DirectionalLight { direction: light_dir, color: Vec3::ONE, intensity: 3.0 },
            sky_ambient: Vec3::splat(0.05),
            ground_ambient: Vec3::splat(0.05),
            background: Vec3::ZERO,
            draws: vec![DrawItem {
                mesh: MeshId(0),
                material: MaterialId(0),
                world: Mat4::IDENTITY,
                world_aabb: aabb,
            }],
        },
        warnings: Vec::new(),
    }
}
