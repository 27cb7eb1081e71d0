//! Triangle meshes in the vertex layout the renderer uploads as is.

mod primitives;
mod tangent_space;

use crate::math::Aabb;
use glam::Vec3;

/// One vertex as the GPU reads it: 64 bytes, tightly packed, no padding.
///
/// Texture coordinates have their origin at the top-left of the image (row 0
/// of the decoded pixels); the OBJ loader flips OBJ's bottom-left `v` to match.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Unit object-space normal.
    pub normal: [f32; 3],
    /// Texture coordinate, origin top-left.
    pub uv: [f32; 2],
    /// Unit MikkTSpace tangent in `xyz`; `w` is the handedness sign (+1 or -1):
    /// `bitangent = cross(normal, tangent.xyz) * tangent.w`.
    pub tangent: [f32; 4],
    /// The second texture coordinate set (glTF `TEXCOORD_1`: light maps, occlusion), origin
    /// top-left; zero when the source has none.
    pub uv1: [f32; 2],
    /// Linear RGBA vertex colour as 16-bit unsigned normalised values, multiplying the base
    /// colour; white when the source has none.
    pub color: [u16; 4],
}

impl Vertex {
    /// The colour of a vertex whose source gives none: white, so it changes nothing.
    pub const WHITE: [u16; 4] = [u16::MAX; 4];

    /// A vertex at `position` with `normal` and `uv`; no tangent yet, white, `uv1` zero.
    pub fn new(position: [f32; 3], normal: [f32; 3], uv: [f32; 2]) -> Vertex {
        Vertex { position, normal, uv, ..Vertex::default() }
    }
}

impl Default for Vertex {
    fn default() -> Self {
        Vertex {
            position: [0.0; 3],
            normal: [0.0; 3],
            uv: [0.0; 2],
            tangent: [0.0; 4],
            uv1: [0.0; 2],
            color: Vertex::WHITE,
        }
    }
}

/// An indexed triangle list with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshData {
    /// Name from the source file (OBJ object/group) or the generator.
    pub name: String,
    /// Vertices; every normal and tangent is finite and unit length.
    pub vertices: Vec<Vertex>,
    /// Three indices per triangle, counter-clockwise front faces, all in range.
    pub indices: Vec<u32>,
    /// Bounds of `vertices`.
    pub aabb: Aabb,
    /// Index into the owning model's materials, if any.
    pub material: Option<usize>,
}

impl MeshData {
    /// A mesh from finished vertices; computes the bounds.
    ///
    /// Indices are trusted here; loaders validate them before calling this.
    pub fn new(
        name: impl Into<String>,
        vertices: Vec<Vertex>,
        indices: Vec<u32>,
        material: Option<usize>,
    ) -> MeshData {
        let mut mesh = MeshData { name: name.into(), vertices, indices, aabb: Aabb::EMPTY, material };
        mesh.recompute_aabb();
        mesh
    }

    /// Recomputes [`MeshData::aabb`] from the vertex positions.
    pub fn recompute_aabb(&mut self) {
        self.aabb = Aabb::from_points(self.vertices.iter().map(|v| Vec3::from(v.position)));
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Vertex index triples; a trailing partial triangle is skipped and
    /// out-of-range indices are filtered, so callers never index out of bounds.
    pub(crate) fn triangles(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        let n = self.vertices.len();
        self.indices.chunks_exact(3).filter_map(move |t| {
            let tri = [t[0] as usize, t[1] as usize, t[2] as usize];
            tri.iter().all(|&i| i < n).then_some(tri)
        })
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    use super::*;

    /// Asserts the invariants every produced mesh must hold.
    pub fn assert_mesh_valid(mesh: &MeshData) {
        assert_eq!(mesh.indices.len() % 3, 0, "{}: partial triangle", mesh.name);
        for &i in &mesh.indices {
            assert!((i as usize) < mesh.vertices.len(), "{}: index {i} out of range", mesh.name);
        }
        for v in &mesh.vertices {
            let p = Vec3::from(v.position);
            let n = Vec3::from(v.normal);
            let t = glam::Vec4::from(v.tangent);
            assert!(p.is_finite() && n.is_finite() && t.is_finite(), "{}: {v:?}", mesh.name);
            assert!(v.uv.iter().all(|c| c.is_finite()), "{}: {v:?}", mesh.name);
            assert!((n.length() - 1.0).abs() < 1e-3, "{}: normal not unit {v:?}", mesh.name);
            assert!((t.truncate().length() - 1.0).abs() < 1e-3, "{}: tangent {v:?}", mesh.name);
            assert!(t.w == 1.0 || t.w == -1.0, "{}: handedness {v:?}", mesh.name);
            assert!(n.dot(t.truncate()).abs() < 1e-3, "{}: tangent not orthogonal {v:?}", mesh.name);
        }
        if !mesh.vertices.is_empty() {
            assert!(mesh.aabb.min.is_finite() && mesh.aabb.max.is_finite());
        }
    }

    /// Asserts each non-degenerate triangle winds counter-clockwise around its
    /// vertex normals.
    pub fn assert_counter_clockwise(mesh: &MeshData) {
        for [a, b, c] in mesh.triangles() {
            let p = |i: usize| Vec3::from(mesh.vertices[i].position);
            let face = (p(b) - p(a)).cross(p(c) - p(a));
            if face.length_squared() < 1e-12 {
                continue;
            }
            let n = Vec3::from(mesh.vertices[a].normal)
                + Vec3::from(mesh.vertices[b].normal)
                + Vec3::from(mesh.vertices[c].normal);
            assert!(face.dot(n) > 0.0, "{}: triangle {a},{b},{c} winds clockwise", mesh.name);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn vertex_is_64_tightly_packed_bytes() {
        assert_eq!(std::mem::size_of::<super::Vertex>(), 64);
        assert_eq!(std::mem::offset_of!(super::Vertex, color), 56);
    }
}
