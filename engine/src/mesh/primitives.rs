//! Procedural meshes: counter-clockwise front faces in a right-handed, Y-up
//! world, texture origin at the top-left.

use super::{MeshData, Vertex};
use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

fn vertex(position: Vec3, normal: Vec3, uv: Vec2) -> Vertex {
    Vertex::new(position.to_array(), normal.to_array(), uv.to_array())
}

/// Non-finite or negative sizes become their absolute value or zero, so a
/// bad argument yields a degenerate but valid mesh rather than NaN.
fn sanitize(x: f32) -> f32 {
    if x.is_finite() {
        x.abs()
    } else {
        0.0
    }
}

impl MeshData {
    /// A `size` x `size` square in the XZ plane at y = 0, centred on the
    /// origin, facing +Y; the texture repeats `uv_repeat` times across it.
    pub fn plane(size: f32, uv_repeat: f32) -> MeshData {
        let h = sanitize(size) * 0.5;
        let r = if uv_repeat.is_finite() { uv_repeat } else { 1.0 };
        // u grows along +X, v along +Z, so the image reads upright when the
        // plane is seen from above with -Z away from the viewer.
        let corners = [(-h, -h, 0.0, 0.0), (-h, h, 0.0, r), (h, h, r, r), (h, -h, r, 0.0)];
        let vertices = corners
            .iter()
            .map(|&(x, z, u, v)| vertex(Vec3::new(x, 0.0, z), Vec3::Y, Vec2::new(u, v)))
            .collect();
        let mut mesh = MeshData::new("plane", vertices, vec![0, 1, 2, 0, 2, 3], None);
        mesh.generate_tangents();
        mesh
    }

    /// A box centred on the origin, 24 vertices so each face has its own
    /// outward normal and a full 0..1 texture.
    pub fn cuboid(half_extents: Vec3) -> MeshData {
        let e = half_extents.map(sanitize);
        // (normal, u axis, v axis) with u x v = normal, so the quad
        // (-u-v, +u-v, +u+v, -u+v) is counter-clockwise seen from outside.
        let faces = [
            (Vec3::X, Vec3::NEG_Z, Vec3::Y),
            (Vec3::NEG_X, Vec3::Z, Vec3::Y),
            (Vec3::Y, Vec3::X, Vec3::NEG_Z),
            (Vec3::NEG_Y, Vec3::X, Vec3::Z),
            (Vec3::Z, Vec3::X, Vec3::Y),
            (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
        ];
        let mut vertices = Vec::with_capacity(24);
        let mut indices = Vec::with_capacity(36);
        for (n, u, v) in faces {
            let base = vertices.len() as u32;
            for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let p = (n + u * su + v * sv) * e;
                // Image v runs downwards, opposite to the face's v axis.
                let uv = Vec2::new((su + 1.0) * 0.5, (1.0 - sv) * 0.5);
                vertices.push(vertex(p, n, uv));
            }
            indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
        }
        let mut mesh = MeshData::new("cuboid", vertices, indices, None);
        mesh.generate_tangents();
        mesh
    }

    /// A latitude/longitude sphere centred on the origin. `segments` (around
    /// Y, at least 3) and `rings` (pole to pole, at least 2) are clamped.
    ///
    /// The seam column is duplicated so u runs 0..1 without wrapping; the
    /// pole rows get one triangle per segment (no zero-area triangles).
    pub fn uv_sphere(radius: f32, segments: u32, rings: u32) -> MeshData {
        let radius = sanitize(radius);
        // Caps keep the vertex count well inside u32 indices.
        let segments = segments.clamp(3, 4096);
        let rings = rings.clamp(2, 4096);
        let mut vertices = Vec::with_capacity(((segments + 1) * (rings + 1)) as usize);
        for ring in 0..=rings {
            let v = ring as f32 / rings as f32;
            let theta = v * PI;
            for seg in 0..=segments {
                let u = seg as f32 / segments as f32;
                let phi = u * TAU;
                // phi turns from +Z towards +X, so u grows to the right when
                // the sphere is seen from +Z.
                let n = Vec3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos());
                vertices.push(vertex(n * radius, n, Vec2::new(u, v)));
            }
        }
        let row = segments + 1;
        let mut indices = Vec::with_capacity((segments * (rings - 1) * 6) as usize);
        for ring in 0..rings {
            for seg in 0..segments {
                let a = ring * row + seg;
                let b = a + row;
                let (c, d) = (b + 1, a + 1);
                if ring != 0 {
                    indices.extend([a, b, d]);
                }
                if ring != rings - 1 {
                    indices.extend([d, b, c]);
                }
            }
        }
        let mut mesh = MeshData::new("uv_sphere", vertices, indices, None);
        mesh.generate_tangents();
        mesh
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{assert_counter_clockwise, assert_mesh_valid};
    use super::*;

    #[test]
    fn plane_faces_up_and_winds_counter_clockwise_from_above() {
        let m = MeshData::plane(4.0, 2.0);
        assert_mesh_valid(&m);
        assert_counter_clockwise(&m);
        assert_eq!(m.aabb.min, Vec3::new(-2.0, 0.0, -2.0));
        assert_eq!(m.aabb.max, Vec3::new(2.0, 0.0, 2.0));
        assert!(m.vertices.iter().all(|v| v.normal == [0.0, 1.0, 0.0]));
        assert!(m.vertices.iter().any(|v| v.uv == [2.0, 2.0]));
    }

    #[test]
    fn cuboid_has_24_vertices_outward_normals_and_ccw_faces() {
        let e = Vec3::new(1.0, 2.0, 3.0);
        let m = MeshData::cuboid(e);
        assert_eq!(m.vertices.len(), 24);
        assert_eq!(m.triangle_count(), 12);
        assert_mesh_valid(&m);
        assert_counter_clockwise(&m);
        for v in &m.vertices {
            let p = Vec3::from(v.position);
            assert!(p.dot(Vec3::from(v.normal)) > 0.0, "normal points inwards: {v:?}");
        }
        assert_eq!(m.aabb.max, e);
        assert_eq!(m.aabb.min, -e);
    }

    #[test]
    fn uv_sphere_is_valid_ccw_and_on_its_radius() {
        let m = MeshData::uv_sphere(2.0, 16, 8);
        assert_mesh_valid(&m);
        assert_counter_clockwise(&m);
        for v in &m.vertices {
            assert!((Vec3::from(v.position).length() - 2.0).abs() < 1e-5);
        }
        assert_eq!(m.triangle_count(), 16 * (8 - 1) * 2);
    }

    #[test]
    fn generators_survive_nonsense_arguments() {
        for m in [
            MeshData::plane(f32::NAN, f32::INFINITY),
            MeshData::cuboid(Vec3::new(-1.0, f32::NAN, 0.0)),
            MeshData::uv_sphere(-1.0, 0, 0),
            MeshData::uv_sphere(f32::INFINITY, 1, 1),
        ] {
            assert_mesh_valid(&m);
        }
    }
}
