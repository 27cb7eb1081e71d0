//! A scene's meshes on the device: a vertex and an index buffer each, created when the scene is
//! uploaded and filled by the frames' upload passes like the textures (meshes first). A mesh
//! not yet filled is not drawn. A mesh the previous upload already held (the same `Arc`) keeps
//! its buffers.

use super::GpuMesh;
use crate::context::Device;
use crate::error::VkResult;
use crate::resources::{Buffer, BufferDesc};
use ash::vk;
use coal_engine::mesh::MeshData;
use std::collections::{HashMap, VecDeque};
use std::sync::Arc;

/// One mesh of the scene on the device.
pub(crate) struct SceneMesh {
    /// Its vertices and indices on the CPU; held so that the `Arc` names this mesh alone while
    /// the buffers live.
    pub source: Arc<MeshData>,
    /// Its buffers.
    pub gpu: Arc<GpuMesh>,
    /// Whether a submitted frame (or the one being recorded) has filled the buffers before
    /// any of its passes draws. For a second use of the same `Arc` (see `alias_of`), the first
    /// one's says.
    resident: bool,
    /// The earlier index holding the same `Arc` (models sharing a mesh): the two share one pair
    /// of buffers, which is uploaded once.
    alias_of: Option<usize>,
}

/// Every mesh of a scene, and those still waiting for an upload pass.
pub(crate) struct SceneMeshes {
    /// Indexed like `SceneAssets::meshes`.
    pub entries: Vec<SceneMesh>,
    /// Meshes not yet resident, in upload order (never an alias).
    pending: VecDeque<usize>,
}

impl SceneMeshes {
    /// Buffers for `meshes`, reusing `previous`'s of each mesh it held.
    pub(crate) fn new(
        device: &Arc<Device>,
        meshes: &[Arc<MeshData>],
        previous: Option<&SceneMeshes>,
    ) -> VkResult<SceneMeshes> {
        let held: HashMap<*const MeshData, usize> = previous.map_or_else(HashMap::new, |p| {
            (p.entries.iter().enumerate()).map(|(i, e)| (Arc::as_ptr(&e.source), i)).collect()
        });
        let mut first: HashMap<*const MeshData, usize> = HashMap::new();
        let mut entries: Vec<SceneMesh> = Vec::with_capacity(meshes.len());
        let mut pending = VecDeque::new();
        for (index, mesh) in meshes.iter().enumerate() {
            let ptr = Arc::as_ptr(mesh);
            let (gpu, resident, alias_of) = if let Some(&i) = first.get(&ptr) {
                (entries[i].gpu.clone(), false, Some(i))
            } else if let (Some(&i), Some(p)) = (held.get(&ptr), previous) {
                (p.entries[i].gpu.clone(), p.is_resident(i), None)
            } else {
                // A mesh with no triangles has nothing to upload and is never drawn.
                (Arc::new(buffers(device, mesh)?), mesh.indices.is_empty(), None)
            };
            first.entry(ptr).or_insert(index);
            if !resident && alias_of.is_none() {
                pending.push_back(index);
            }
            entries.push(SceneMesh { source: mesh.clone(), gpu, resident, alias_of });
        }
        Ok(SceneMeshes { entries, pending })
    }

    /// Whether mesh `m`'s buffers are filled (or being filled by the frame being recorded).
    pub(crate) fn is_resident(&self, m: usize) -> bool {
        let Some(e) = self.entries.get(m) else { return false };
        e.alias_of.map_or(e.resident, |first| self.entries[first].resident)
    }

    /// Bytes of vertices and indices of each pending mesh, in upload order.
    pub(crate) fn pending_sizes(&self) -> impl Iterator<Item = u64> + '_ {
        self.pending.iter().map(|&m| {
            let mesh = &self.entries[m].source;
            (std::mem::size_of_val(mesh.vertices.as_slice()) + std::mem::size_of_val(mesh.indices.as_slice()))
                as u64
        })
    }

    /// Takes the next `count` meshes from the queue and counts them resident (their upload
    /// pass is being recorded); their indices.
    pub(crate) fn take(&mut self, count: usize) -> Vec<usize> {
        let taken: Vec<usize> = self.pending.drain(..count.min(self.pending.len())).collect();
        for &m in &taken {
            self.entries[m].resident = true;
        }
        taken
    }

    /// Puts `taken` back at the front of the queue, not resident: their frame failed before it
    /// was submitted.
    pub(crate) fn give_back(&mut self, taken: &[usize]) {
        for &m in taken.iter().rev() {
            self.entries[m].resident = false;
            self.pending.push_front(m);
        }
    }

    /// Meshes still waiting for an upload.
    pub(crate) fn pending(&self) -> usize {
        self.pending.len()
    }
}

/// Device-local vertex and index buffers for `mesh`, unfilled. An empty buffer is invalid: a
/// mesh with no triangles gets room for one vertex and index, and draws nothing.
fn buffers(device: &Arc<Device>, mesh: &MeshData) -> VkResult<GpuMesh> {
    let vertices = std::mem::size_of_val(mesh.vertices.as_slice()).max(64) as u64;
    let indices = std::mem::size_of_val(mesh.indices.as_slice()).max(4) as u64;
    Ok(GpuMesh {
        vertices: Buffer::new(
            device,
            BufferDesc::gpu(vertices, vk::BufferUsageFlags::VERTEX_BUFFER)
                .name(format!("{} vertices", mesh.name)),
        )?,
        indices: Buffer::new(
            device,
            BufferDesc::gpu(indices, vk::BufferUsageFlags::INDEX_BUFFER)
                .name(format!("{} indices", mesh.name)),
        )?,
        index_count: mesh.indices.len() as u32,
    })
}
