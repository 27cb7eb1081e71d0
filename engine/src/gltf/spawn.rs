//! A loaded glTF into a scene: its materials and textures into [`SceneAssets`], then models of
//! the whole file, of one mesh or of one node (scene files), or its node hierarchy as entities
//! (a model opened on its own, dropped into the editor).

use super::GltfModel;
use crate::frame::{GltfPart, MaterialAsset, MaterialId, MeshId, ModelId, ModelSource, SceneAssets};
use crate::mesh::MeshData;
use crate::scene::{CameraComponent, Light, Name, Render, Scene, Transform, WorldBounds};
use crate::Aabb;
use glam::{Mat3, Mat4, Vec3};
use std::path::{Path, PathBuf};

/// Whether `path` names a glTF file (`.gltf` or `.glb`, any case), by extension.
pub fn is_gltf_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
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

/// One glTF file's materials and textures added to a scene's assets once, for every model
/// made from it: the whole file, single meshes or nodes ([`GltfPart`]).
pub struct GltfAssets {
    file: PathBuf,
    model: GltfModel,
    materials: Vec<MaterialId>,
    default: MaterialId,
    /// Each primitive uploaded once however many models draw it, in its own object space.
    uploaded: Vec<Option<MeshId>>,
}

impl GltfAssets {
    /// Moves `model`'s textures and materials into `assets` (plus a default material for
    /// primitives that name none).
    pub fn add(assets: &mut SceneAssets, file: &Path, mut model: GltfModel) -> GltfAssets {
        let texture_base = assets.textures.len();
        assets.textures.extend(model.textures.drain(..).map(std::sync::Arc::new));
        let mut materials = Vec::new();
        for m in model.materials.drain(..) {
            assets.materials.push(m.with_texture_base(texture_base));
            materials.push(MaterialId(assets.materials.len() as u32 - 1));
        }
        assets.materials.push(MaterialAsset::default());
        let default = MaterialId(assets.materials.len() as u32 - 1);
        let uploaded = vec![None; model.meshes.len()];
        GltfAssets { file: file.to_path_buf(), model, materials, default, uploaded }
    }

    /// The loaded file (its textures and materials moved out).
    pub fn model(&self) -> &GltfModel {
        &self.model
    }

    fn material(&self, mesh: &MeshData) -> MaterialId {
        mesh.material.and_then(|m| self.materials.get(m).copied()).unwrap_or(self.default)
    }

    /// Adds the whole file as one model, each node's meshes baked into place by its world
    /// transform (a file whose nodes place no mesh gives its meshes as they are). The model's
    /// source is the file, so a scene saves it as `Gltf("...")`.
    pub fn whole(&self, assets: &mut SceneAssets) -> ModelId {
        let world = world_matrices(&self.model);
        let mut placed: Vec<MeshData> = Vec::new();
        for (node, m) in self.model.nodes.iter().zip(&world) {
            placed.extend(
                node.meshes
                    .iter()
                    .filter_map(|&i| self.model.meshes.get(i))
                    .map(|mesh| transformed(mesh, *m)),
            );
        }
        if placed.is_empty() {
            placed = self.model.meshes.clone();
        }
        let mut parts = Vec::new();
        for mesh in placed {
            let material = self.material(&mesh);
            assets.meshes.push(mesh.into());
            parts.push((MeshId(assets.meshes.len() as u32 - 1), material));
        }
        assets.add_model(file_name(&self.file), parts, ModelSource::File(self.file.clone()))
    }

    /// A model of one part, or an error naming the file and the part it lacks.
    pub fn part(&mut self, assets: &mut SceneAssets, part: &GltfPart) -> Result<ModelId, String> {
        let missing = |what: &str, key: &str, names: Vec<&str>| {
            format!("{}: no {what} '{key}' (it has: {})", self.file.display(), names.join(", "))
        };
        match part {
            GltfPart::Mesh(key) => {
                let names: Vec<&str> = self.model.mesh_names.iter().map(|(n, _)| n.as_str()).collect();
                let mesh = find(&names, key).ok_or_else(|| missing("mesh", key, names.clone()))?;
                Ok(self.mesh_model(assets, mesh))
            }
            GltfPart::Node(key) => {
                let names: Vec<&str> = self.model.nodes.iter().map(|n| n.name.as_str()).collect();
                let node = find(&names, key).ok_or_else(|| missing("node", key, names.clone()))?;
                Ok(self.node_model(assets, node))
            }
        }
    }

    /// glTF mesh `mesh` (all its primitives) in its own object space, uploaded once.
    fn mesh_model(&mut self, assets: &mut SceneAssets, mesh: usize) -> ModelId {
        let (name, primitives) = self.model.mesh_names[mesh].clone();
        let mut parts = Vec::new();
        for p in primitives {
            let Some(data) = self.model.meshes.get(p) else { continue };
            let material = self.material(data);
            let id = *self.uploaded[p].get_or_insert_with(|| {
                assets.meshes.push(data.clone().into());
                MeshId(assets.meshes.len() as u32 - 1)
            });
            parts.push((id, material));
        }
        let names: Vec<&str> = self.model.mesh_names.iter().map(|(n, _)| n.as_str()).collect();
        let part = GltfPart::Mesh(key(&names, mesh));
        let source = ModelSource::GltfPart { file: self.file.clone(), part };
        assets.add_model(format!("{} / {name}", file_name(&self.file)), parts, source)
    }

    /// Node `node` and its descendants' meshes, baked relative to the node.
    fn node_model(&self, assets: &mut SceneAssets, node: usize) -> ModelId {
        let world = world_matrices(&self.model);
        let to_node = world[node].inverse();
        let mut parts = Vec::new();
        for (i, n) in self.model.nodes.iter().enumerate() {
            if !descends_from(&self.model, i, node) {
                continue;
            }
            for mesh in n.meshes.iter().filter_map(|&m| self.model.meshes.get(m)) {
                let material = self.material(mesh);
                assets.meshes.push(transformed(mesh, to_node * world[i]).into());
                parts.push((MeshId(assets.meshes.len() as u32 - 1), material));
            }
        }
        let names: Vec<&str> = self.model.nodes.iter().map(|n| n.name.as_str()).collect();
        let part = GltfPart::Node(key(&names, node));
        let source = ModelSource::GltfPart { file: self.file.clone(), part };
        let name = format!("{} / {}", file_name(&self.file), self.model.nodes[node].name);
        assets.add_model(name, parts, source)
    }
}

/// Whether node `i` is `ancestor` or below it (parents come first, so the walk ends).
fn descends_from(model: &GltfModel, mut i: usize, ancestor: usize) -> bool {
    loop {
        if i == ancestor {
            return true;
        }
        match model.nodes[i].parent {
            Some(p) if p < i => i = p,
            _ => return false,
        }
    }
}

/// The index `key` names: `#N`, or the first of `names` equal to it.
fn find(names: &[&str], key: &str) -> Option<usize> {
    match key.strip_prefix('#').and_then(|n| n.parse::<usize>().ok()) {
        Some(i) => (i < names.len()).then_some(i),
        None => names.iter().position(|n| *n == key),
    }
}

/// How a part is named in files: its name when that is unique (and not an `#index`), else `#index`.
fn key(names: &[&str], index: usize) -> String {
    let name = names[index];
    let unique = names.iter().filter(|n| **n == name).count() == 1;
    if unique && find(names, name) == Some(index) {
        name.to_owned()
    } else {
        format!("#{index}")
    }
}

/// Adds the whole file as one model (see [`GltfAssets::whole`]).
pub fn add_gltf_model(assets: &mut SceneAssets, file: &Path, model: GltfModel) -> ModelId {
    GltfAssets::add(assets, file, model).whole(assets)
}

/// One node of a glTF file as the components of an entity (not yet in any world), its model
/// and materials already in the scene's assets.
#[derive(Clone, Debug)]
pub struct GltfEntity {
    /// The node's name.
    pub name: String,
    /// Index of its parent in the returned list.
    pub parent: Option<usize>,
    /// Parent-local transform.
    pub transform: Transform,
    /// What it draws: its glTF mesh, by reference ([`GltfPart::Mesh`]), so a scene saves it.
    pub render: Option<Render>,
    /// Its `KHR_lights_punctual` light.
    pub light: Option<Light>,
    /// Its camera.
    pub camera: Option<CameraComponent>,
}

/// The file's nodes as entity descriptions, parents first, with their models added to `assets`
/// (a mesh several nodes share is one model).
pub fn gltf_entities(assets: &mut SceneAssets, file: &Path, model: GltfModel) -> Vec<GltfEntity> {
    let mut gltf = GltfAssets::add(assets, file, model);
    let mut models: Vec<Option<ModelId>> = vec![None; gltf.model.mesh_names.len()];
    let nodes = gltf.model.nodes.clone();
    nodes
        .into_iter()
        .map(|node| {
            let render = node.mesh.filter(|&m| m < models.len()).map(|m| {
                let id = *models[m].get_or_insert_with(|| gltf.mesh_model(assets, m));
                Render::new(id)
            });
            GltfEntity {
                name: node.name,
                parent: node.parent,
                transform: node.transform,
                render,
                light: node.light,
                camera: node.camera,
            }
        })
        .collect()
}

/// Spawns the file's nodes as entities under their parents (named, placed by their TRS), each
/// drawing its own mesh, with its light and camera. Returns the entities in node order.
pub fn spawn_gltf(scene: &mut Scene, file: &Path, model: GltfModel) -> Vec<hecs::Entity> {
    let described = gltf_entities(&mut scene.assets, file, model);
    let mut entities: Vec<hecs::Entity> = Vec::with_capacity(described.len());
    for node in described {
        let parent = node.parent.and_then(|p| entities.get(p).copied());
        // Parents are spawned before their children, so the parent always exists.
        let Ok(e) = scene.spawn_node(node.transform, parent) else { continue };
        entities.push(e);
        let _ = scene.world.insert_one(e, Name(node.name));
        if let Some(render) = node.render {
            let _ = scene.world.insert(e, (WorldBounds(Aabb::EMPTY), render));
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
