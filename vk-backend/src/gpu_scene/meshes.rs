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
    /// any of its passes draws.
    pub resident: bool,
}

/// Every mesh of a scene, and those still waiting for an upload pass.
pub(crate) struct SceneMeshes {
    /// Indexed like `SceneAssets::meshes`.
    pub entries: Vec<SceneMesh>,
    /// Meshes not yet resident, in upload order.
    pending: VecDeque<usize>,
}

impl SceneMeshes {
    /// Buffers for `meshes`, reusing `previous`'s of each mesh it held.
    pub(crate) fn new(
        device: &Arc<Device>,
        meshes: &[Arc<MeshData>],
        previous: Option<&SceneMeshes>,
    ) -> VkResult<SceneMeshes> {
        let held: HashMap<*const MeshData, &SceneMesh> = previous
            .map_or_else(HashMap::new, |p| p.entries.iter().map(|e| (Arc::as_ptr(&e.source), e)).collect());
        let mut entries = Vec::with_capacity(meshes.len());
        let mut pending = VecDeque::new();
        for (index, mesh) in meshes.iter().enumerate() {
            let (gpu, resident) = match held.get(&Arc::as_ptr(mesh)) {
                Some(old) => (old.gpu.clone(), old.resident),
                None => (Arc::new(buffers(device, mesh)?), mesh.indices.is_empty()),
            };
            if !resident {
                pending.push_back(index);
            }
            entries.push(SceneMesh { source: mesh.clone(), gpu, resident });
        }
        Ok(SceneMeshes { entries, pending })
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
