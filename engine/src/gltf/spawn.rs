//! A loaded glTF into a scene: its materials and textures into [`SceneAssets`], its meshes as
//! one model (scene files) or its node hierarchy as entities (a model opened on its own).

use super::GltfModel;
use crate::frame::{MaterialAsset, MaterialId, MeshId, ModelId, ModelSource, SceneAssets};
use crate::mesh::MeshData;
use crate::scene::{Name, Render, Scene, WorldBounds};
use crate::Aabb;
use glam::{Mat3, Mat4, Vec3};
use std::path::Path;

/// Whether `path` names a glTF file (`.gltf` or `.glb`, any case), by extension.
pub fn is_gltf_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// Moves the textures and materials into `assets`: the id of each glTF material, and of the
/// default material for primitives that name none.
fn add_materials(assets: &mut SceneAssets, model: &mut GltfModel) -> (Vec<MaterialId>, MaterialId) {
    let texture_base = assets.textures.len();
    assets.textures.append(&mut model.textures);
    let mut ids = Vec::new();
    for m in model.materials.drain(..) {
        assets.materials.push(MaterialAsset {
            material: m.material,
            base_color_texture: m.base_color_texture.map(|t| t + texture_base),
            normal_texture: m.normal_texture.map(|t| t + texture_base),
        });
        ids.push(MaterialId(assets.materials.len() as u32 - 1));
    }
    assets.materials.push(MaterialAsset::default());
    (ids, MaterialId(assets.materials.len() as u32 - 1))
}

fn file_name(file: &Path) -> String {
    file.file_name().map_or_else(|| file.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// The node world matrices (parents come first in `nodes`, so one pass suffices).
fn world_matrices(model: &GltfModel) -> Vec<Mat4> {
    let mut world: Vec<Mat4> = Vec::with_capacity(model.nodes.len());
    for n in &model.nodes {
        let local = n.transform.matrix();
        world.push(n.parent.and_then(|p| world.get(p)).map_or(local, |p| *p * local));
    }
    world
}

/// `mesh` with `m` applied to its vertices: normals by the cofactor matrix, winding flipped
/// when `m` mirrors, so the baked copy looks as the placed original would.
fn transformed(mesh: &MeshData, m: Mat4) -> MeshData {
    let linear = Mat3::from_mat4(m);
    let (c0, c1, c2) = (linear.x_axis, linear.y_axis, linear.z_axis);
    let mirrored = linear.determinant() < 0.0;
    let cofactor =
        Mat3::from_cols(c1.cross(c2), c2.cross(c0), c0.cross(c1)) * if mirrored { -1.0 } else { 1.0 };
    let mut out = mesh.clone();
    for v in &mut out.vertices {
        let normal = (cofactor * Vec3::from(v.normal)).normalize_or(Vec3::Y);
        let tangent = (linear * Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2])).normalize_or(Vec3::X);
        v.position = m.transform_point3(Vec3::from(v.position)).to_array();
        v.normal = normal.to_array();
        v.tangent = tangent.extend(v.tangent[3]).to_array();
    }
    if mirrored {
        out.indices.chunks_exact_mut(3).for_each(|t| t.swap(1, 2));
    }
    out.recompute_aabb();
    out
}

/// Adds the whole file as one model, each node's meshes baked into place by its world
/// transform (a file whose nodes place no mesh gives its meshes as they are). The model's
/// source is the file, so a scene saves it as `Gltf("...")`.
pub fn add_gltf_model(assets: &mut SceneAssets, file: &Path, mut model: GltfModel) -> ModelId {
    let (materials, default) = add_materials(assets, &mut model);
    let material = |mesh: &MeshData| mesh.material.and_then(|m| materials.get(m).copied()).unwrap_or(default);
    let world = world_matrices(&model);
    let mut placed: Vec<MeshData> = Vec::new();
    for (node, m) in model.nodes.iter().zip(&world) {
        placed.extend(
            node.meshes.iter().filter_map(|&i| model.meshes.get(i)).map(|mesh| transformed(mesh, *m)),
        );
    }
    if placed.is_empty() {
        placed = std::mem::take(&mut model.meshes);
    }
    let mut parts = Vec::new();
    for mesh in placed {
        let part_material = material(&mesh);
        assets.meshes.push(mesh);
        parts.push((MeshId(assets.meshes.len() as u32 - 1), part_material));
    }
    assets.add_model(file_name(file), parts, ModelSource::File(file.to_owned()))
}

/// Spawns the file's nodes as entities under their parents (named, placed by their TRS), each
/// drawing its own meshes, with its light and camera. Returns the entities in node order.
pub fn spawn_gltf(scene: &mut Scene, file: &Path, mut model: GltfModel) -> Vec<hecs::Entity> {
    let (materials, default) = add_materials(&mut scene.assets, &mut model);
    let mut entities: Vec<hecs::Entity> = Vec::with_capacity(model.nodes.len());
    // A mesh several nodes share is uploaded once and drawn by each.
    let mut uploaded: Vec<Option<MeshId>> = vec![None; model.meshes.len()];
    for node in &model.nodes {
        let parent = node.parent.and_then(|p| entities.get(p).copied());
        // Parents are spawned before their children, so the parent always exists.
        let Ok(e) = scene.spawn_node(node.transform, parent) else { continue };
        entities.push(e);
        let _ = scene.world.insert_one(e, Name(node.name.clone()));
        let mut parts = Vec::new();
        for &i in &node.meshes {
            let Some(mesh) = model.meshes.get(i) else { continue };
            let id = *uploaded[i].get_or_insert_with(|| {
                scene.assets.meshes.push(mesh.clone());
                MeshId(scene.assets.meshes.len() as u32 - 1)
            });
            parts.push((id, mesh.material.and_then(|m| materials.get(m).copied()).unwrap_or(default)));
        }
        if !parts.is_empty() {
            let model = scene.assets.add_model(
                format!("{} / {}", file_name(file), node.name),
                parts,
                ModelSource::Generated,
            );
            let _ = scene.world.insert(e, (WorldBounds(Aabb::EMPTY), Render::new(model)));
        }
        if let Some(light) = node.light {
            let _ = scene.world.insert_one(e, light);
        }
        if let Some(camera) = node.camera {
            let _ = scene.world.insert_one(e, camera);
        }
    }
    entities
}
