//! Normals and MikkTSpace tangents, hardened against degenerate input.
//!
//! Guarantee: after these run, every normal and tangent is finite and unit
//! length, whatever the input (zero-area triangles, repeated vertices,
//! collapsed or missing texture coordinates, NaN-free but huge values).

use super::MeshData;
use bevy_mikktspace::{Geometry, TangentSpace};
use glam::{Vec3, Vec4};
use std::collections::HashMap;

/// Used where a vertex touches no triangle with a usable area.
const FALLBACK_NORMAL: Vec3 = Vec3::Y;

impl MeshData {
    /// Replaces every normal with an area-weighted smooth normal.
    ///
    /// Vertices at the same position share one normal, so UV seams (where
    /// the loader had to split vertices) stay smooth. Degenerate triangles
    /// contribute nothing; a vertex with no usable triangle gets +Y.
    pub fn generate_smooth_normals(&mut self) {
        let smooth = self.area_weighted_normals();
        for (v, n) in self.vertices.iter_mut().zip(smooth) {
            v.normal = n.to_array();
        }
    }

    /// Normalizes the existing normals and replaces the ones that cannot be
    /// normalized (zero, NaN, infinite) by the smooth normal.
    pub fn repair_normals(&mut self) {
        let broken = |n: [f32; 3]| Vec3::from(n).try_normalize().is_none();
        if !self.vertices.iter().any(|v| broken(v.normal)) {
            for v in &mut self.vertices {
                v.normal = Vec3::from(v.normal).normalize().to_array();
            }
            return;
        }
        let smooth = self.area_weighted_normals();
        for (v, s) in self.vertices.iter_mut().zip(smooth) {
            v.normal = Vec3::from(v.normal).try_normalize().unwrap_or(s).to_array();
        }
    }

    /// Computes MikkTSpace tangents from positions, normals and UVs.
    ///
    /// Vertices MikkTSpace gives no tangent (all their triangles have
    /// degenerate UVs) get [`MeshData::generate_fallback_tangents`]'s answer.
    /// Normals must already be unit length.
    pub fn generate_tangents(&mut self) {
        let mut geometry =
            MikkGeometry { triangles: self.triangles().collect(), mesh: self, tangents: Vec::new() };
        geometry.tangents = vec![None; geometry.mesh.vertices.len()];
        // The error type is uninhabited in bevy_mikktspace 1.x; on any future
        // error every vertex simply keeps the fallback below.
        let ok = bevy_mikktspace::generate_tangents(&mut geometry).is_ok();
        let tangents = std::mem::take(&mut geometry.tangents);
        for (v, t) in self.vertices.iter_mut().zip(tangents) {
            let n = Vec3::from(v.normal);
            v.tangent = t
                .filter(|_| ok)
                .and_then(|t| orthonormal_tangent(n, t))
                .unwrap_or_else(|| fallback_tangent(n))
                .to_array();
        }
    }

    /// Gives every vertex a tangent perpendicular to its normal, for meshes
    /// without texture coordinates (there is no texture space to follow, so
    /// only orthonormality matters).
    pub fn generate_fallback_tangents(&mut self) {
        for v in &mut self.vertices {
            v.tangent = fallback_tangent(Vec3::from(v.normal)).to_array();
        }
    }

    fn area_weighted_normals(&self) -> Vec<Vec3> {
        // Welding key: the position's bits, with -0.0 folded into 0.0.
        let key =
            |i: usize| Vec3::from(self.vertices[i].position).map(|c| c + 0.0).to_array().map(f32::to_bits);
        let mut sums: HashMap<[u32; 3], Vec3> = HashMap::with_capacity(self.vertices.len());
        for [a, b, c] in self.triangles() {
            let p = |i: usize| Vec3::from(self.vertices[i].position);
            // The unnormalized cross product is twice the area: weighting by
            // area for free. Zero-area and overflowing triangles are skipped.
            let face = (p(b) - p(a)).cross(p(c) - p(a));
            if !face.is_finite() || face == Vec3::ZERO {
                continue;
            }
            for i in [a, b, c] {
                *sums.entry(key(i)).or_insert(Vec3::ZERO) += face;
            }
        }
        (0..self.vertices.len())
            // Scaled by the largest component first: a subnormal sum (a triangle of 1e-20 m)
            // normalises to a vector of length 0.7 otherwise.
            .map(|i| {
                sums.get(&key(i))
                    .and_then(|s| (*s / s.abs().max_element()).try_normalize())
                    .unwrap_or(FALLBACK_NORMAL)
            })
            .collect()
    }
}

/// Gram-Schmidt `t` against the unit normal `n`; `None` when nothing usable is
/// left (non-finite, or parallel to the normal).
fn orthonormal_tangent(n: Vec3, t: Vec4) -> Option<Vec4> {
    let t3 = t.truncate();
    let t3 = (t3 - n * n.dot(t3)).try_normalize()?;
    let w = if t.w < 0.0 { -1.0 } else { 1.0 };
    Some(t3.extend(w))
}

/// A unit tangent perpendicular to `n`, right-handed.
fn fallback_tangent(n: Vec3) -> Vec4 {
    let n = n.try_normalize().unwrap_or(FALLBACK_NORMAL);
    n.any_orthonormal_vector().extend(1.0)
}

struct MikkGeometry<'a> {
    mesh: &'a MeshData,
    triangles: Vec<[usize; 3]>,
    tangents: Vec<Option<Vec4>>,
}

impl MikkGeometry<'_> {
    fn vertex(&self, face: usize, vert: usize) -> &super::Vertex {
        &self.mesh.vertices[self.triangles[face][vert]]
    }
}

impl Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.triangles.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertex(face, vert).position
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertex(face, vert).normal
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.vertex(face, vert).uv
    }

    fn set_tangent(&mut self, tangent_space: Option<TangentSpace>, face: usize, vert: usize) {
        // An index-shared vertex is written once per triangle using it; the
        // values agree unless MikkTSpace wanted to split the vertex, in which
        // case any one of them is as good as the index buffer allows.
        if let Some(ts) = tangent_space {
            let i = self.triangles[face][vert];
            self.tangents[i] = Some(Vec4::from(ts.tangent_encoded()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::assert_mesh_valid;
    use super::super::{MeshData, Vertex};
    use glam::Vec3;

    fn vertex(p: [f32; 3], uv: [f32; 2]) -> Vertex {
        Vertex::new(p, [0.0; 3], uv)
    }

    fn mesh(vertices: Vec<Vertex>, indices: Vec<u32>) -> MeshData {
        MeshData::new("test", vertices, indices, None)
    }

    #[test]
    fn smooth_normals_of_flat_quad_point_along_face_normal() {
        let mut m = MeshData::plane(2.0, 1.0);
        m.generate_smooth_normals();
        for v in &m.vertices {
            assert!(Vec3::from(v.normal).abs_diff_eq(Vec3::Y, 1e-6));
        }
    }

    #[test]
    fn smooth_normals_are_area_weighted() {
        // A big triangle facing +Z and a tiny one facing +X share vertex 0.
        let mut m = mesh(
            vec![
                vertex([0.0, 0.0, 0.0], [0.0; 2]),
                vertex([10.0, 0.0, 0.0], [0.0; 2]),
                vertex([0.0, 10.0, 0.0], [0.0; 2]),
                vertex([0.0, 0.1, 0.0], [0.0; 2]),
                vertex([0.0, 0.0, -0.1], [0.0; 2]),
            ],
            vec![0, 1, 2, 0, 3, 4],
        );
        m.generate_smooth_normals();
        let n = Vec3::from(m.vertices[0].normal);
        assert!(n.z > 0.99, "{n}");
    }

    #[test]
    fn degenerate_triangles_contribute_nothing_and_isolated_vertices_get_fallback() {
        let mut m = mesh(
            vec![
                vertex([0.0, 0.0, 0.0], [0.0; 2]),
                vertex([1.0, 0.0, 0.0], [0.0; 2]),
                vertex([0.0, 1.0, 0.0], [0.0; 2]),
                // Collinear and repeated-vertex triangles.
                vertex([2.0, 0.0, 0.0], [0.0; 2]),
                vertex([3.0, 0.0, 0.0], [0.0; 2]),
                vertex([4.0, 0.0, 0.0], [0.0; 2]),
            ],
            vec![0, 1, 2, 3, 4, 5, 3, 3, 3, 0, 0, 1],
        );
        m.generate_smooth_normals();
        assert!(Vec3::from(m.vertices[0].normal).abs_diff_eq(Vec3::Z, 1e-6));
        for v in &m.vertices[3..] {
            assert_eq!(Vec3::from(v.normal), Vec3::Y);
        }
        m.generate_tangents();
        assert_mesh_valid(&m);
    }

    #[test]
    fn repair_normals_keeps_good_normals_and_fixes_broken_ones() {
        let mut m = MeshData::plane(1.0, 1.0);
        m.vertices[0].normal = [0.0, 5.0, 0.0];
        m.vertices[1].normal = [0.0, 0.0, 0.0];
        m.vertices[2].normal = [f32::NAN, 0.0, 0.0];
        m.vertices[3].normal = [1.0, 0.0, 0.0];
        m.repair_normals();
        assert_eq!(m.vertices[0].normal, [0.0, 1.0, 0.0]);
        assert!(Vec3::from(m.vertices[1].normal).abs_diff_eq(Vec3::Y, 1e-6));
        assert!(Vec3::from(m.vertices[2].normal).abs_diff_eq(Vec3::Y, 1e-6));
        assert_eq!(m.vertices[3].normal, [1.0, 0.0, 0.0]);
    }

    #[test]
    fn tangents_follow_increasing_u() {
        let mut m = MeshData::plane(2.0, 1.0);
        m.generate_tangents();
        for v in &m.vertices {
            assert!(Vec3::from_slice(&v.tangent[..3]).abs_diff_eq(Vec3::X, 1e-5), "{v:?}");
        }
        assert_mesh_valid(&m);
    }

    #[test]
    fn handedness_sign_reconstructs_the_increasing_v_direction() {
        // The plane's v grows along +Z; cross(+Y, +X) is -Z, so w must be -1.
        let m = MeshData::plane(2.0, 1.0);
        for v in &m.vertices {
            let t = glam::Vec4::from(v.tangent);
            let bitangent = Vec3::from(v.normal).cross(t.truncate()) * t.w;
            assert!(bitangent.abs_diff_eq(Vec3::Z, 1e-5), "{v:?}");
        }
    }

    #[test]
    fn collapsed_uvs_still_give_finite_orthonormal_tangents() {
        let mut m = MeshData::cuboid(Vec3::ONE);
        for v in &mut m.vertices {
            v.uv = [0.5, 0.5];
        }
        m.generate_tangents();
        assert_mesh_valid(&m);
    }

    #[test]
    fn degenerate_geometry_still_gives_finite_orthonormal_tangents() {
        let mut m = mesh(
            vec![
                vertex([0.0, 0.0, 0.0], [0.0, 0.0]),
                vertex([0.0, 0.0, 0.0], [1.0, 0.0]),
                vertex([0.0, 0.0, 0.0], [0.0, 1.0]),
                vertex([1.0, 1.0, 1.0], [0.0, 0.0]),
            ],
            vec![0, 1, 2, 3, 3, 3],
        );
        m.generate_smooth_normals();
        m.generate_tangents();
        assert_mesh_valid(&m);
        m.generate_fallback_tangents();
        assert_mesh_valid(&m);
    }
}
