//! glTF primitives -> [`MeshData`]: triangle lists, normals, tangents, two UV sets and vertex
//! colours.

use super::buffers::{read_floats, read_indices, Buffers};
use crate::mesh::{MeshData, Vertex};
use glam::Vec3;
use gltf::mesh::{Mode, Semantic};

/// What the primitives carried that a [`Vertex`] has no room for, reported once per file.
#[derive(Default)]
pub(super) struct DroppedAttributes {
    /// Attribute names seen and not imported (`TEXCOORD_1`, `COLOR_0`, ...).
    pub names: std::collections::BTreeSet<String>,
    /// Primitives skipped for being points or lines.
    pub non_triangle_primitives: usize,
    /// Primitives with morph targets (their base shape is imported).
    pub morphed_meshes: Vec<String>,
}

/// Converts every triangle primitive of `mesh` (points and lines are counted in `dropped`).
pub(super) fn convert_mesh(
    mesh: &gltf::Mesh,
    buffers: &Buffers,
    dropped: &mut DroppedAttributes,
) -> Result<Vec<MeshData>, String> {
    let name = mesh.name().map_or_else(|| format!("mesh {}", mesh.index()), str::to_owned);
    let mut out = Vec::new();
    for primitive in mesh.primitives() {
        let context = format!("mesh '{name}' primitive {}", primitive.index());
        if primitive.morph_targets().len() > 0 && !dropped.morphed_meshes.contains(&name) {
            dropped.morphed_meshes.push(name.clone());
        }
        for (semantic, _) in primitive.attributes() {
            if !matches!(
                semantic,
                Semantic::Positions
                    | Semantic::Normals
                    | Semantic::Tangents
                    | Semantic::TexCoords(0 | 1)
                    | Semantic::Colors(0)
            ) {
                dropped.names.insert(semantic.to_string());
            }
        }
        let name = format!("{name}/{}", primitive.index());
        let mesh =
            convert_primitive(&primitive, buffers, name, dropped).map_err(|e| format!("{context}: {e}"))?;
        out.extend(mesh);
    }
    Ok(out)
}

/// The primitive's triangles as a list (strips and fans unrolled, non-indexed ones numbered),
/// or `None` for points and lines. Indices are not yet checked against the vertex count.
fn triangle_indices(
    primitive: &gltf::Primitive,
    vertex_count: usize,
    buffers: &Buffers,
) -> Result<Option<Vec<u32>>, String> {
    let order = match primitive.indices() {
        Some(accessor) => read_indices(&accessor, buffers)?,
        // `vertex_count` is what the position accessor really held, not its declared count.
        None => (0..vertex_count.min(u32::MAX as usize) as u32).collect(),
    };
    Ok(match primitive.mode() {
        Mode::Triangles => Some(order.chunks_exact(3).flatten().copied().collect()),
        // Every other strip triangle is flipped so all keep the first one's winding.
        Mode::TriangleStrip => Some(
            order
                .windows(3)
                .enumerate()
                .flat_map(|(i, w)| if i % 2 == 0 { [w[0], w[1], w[2]] } else { [w[1], w[0], w[2]] })
                .collect(),
        ),
        Mode::TriangleFan => {
            Some(order.get(1..).unwrap_or_default().windows(2).flat_map(|w| [order[0], w[0], w[1]]).collect())
        }
        Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip => None,
    })
}

/// One primitive as a mesh; `Ok(None)` when it has no triangles (or is points or lines).
fn convert_primitive(
    primitive: &gltf::Primitive,
    buffers: &Buffers,
    name: String,
    dropped: &mut DroppedAttributes,
) -> Result<Option<MeshData>, String> {
    let positions =
        read_floats::<3>(&primitive.get(&Semantic::Positions).ok_or("has no POSITION attribute")?, buffers)?;
    let n = positions.len();
    let Some(indices) = triangle_indices(primitive, n, buffers)? else {
        dropped.non_triangle_primitives += 1;
        return Ok(None);
    };
    if let Some(bad) = indices.iter().find(|&&i| i as usize >= n) {
        return Err(format!("index {bad} out of range ({n} vertices)"));
    }
    if let Some(i) = positions.iter().position(|p| !Vec3::from(*p).is_finite()) {
        return Err(format!("vertex {i} has a non-finite position {:?}", positions[i]));
    }
    let optional = |semantic: Semantic| primitive.get(&semantic);
    let normals = optional(Semantic::Normals).map(|a| read_floats::<3>(&a, buffers)).transpose()?;
    let tangents = optional(Semantic::Tangents).map(|a| read_floats::<4>(&a, buffers)).transpose()?;
    let uvs = optional(Semantic::TexCoords(0)).map(|a| read_floats::<2>(&a, buffers)).transpose()?;
    let uvs1 = optional(Semantic::TexCoords(1)).map(|a| read_floats::<2>(&a, buffers)).transpose()?;
    let colors = optional(Semantic::Colors(0)).map(|a| read_colors(&a, buffers)).transpose()?;
    for (what, len) in [
        ("NORMAL", normals.as_ref().map(Vec::len)),
        ("TANGENT", tangents.as_ref().map(Vec::len)),
        ("TEXCOORD_0", uvs.as_ref().map(Vec::len)),
        ("TEXCOORD_1", uvs1.as_ref().map(Vec::len)),
        ("COLOR_0", colors.as_ref().map(Vec::len)),
    ] {
        if len.is_some_and(|len| len != n) {
            return Err(format!("{what} has {} elements but POSITION has {n}", len.unwrap_or(0)));
        }
    }
    if indices.is_empty() {
        return Ok(None);
    }
    let finite_uv = |set: &Option<Vec<[f32; 2]>>, i: usize| {
        set.as_ref().map_or([0.0; 2], |u| u[i]).map(|c| if c.is_finite() { c } else { 0.0 })
    };
    let vertices: Vec<Vertex> = (0..n)
        .map(|i| Vertex {
            position: positions[i],
            normal: normals.as_ref().map_or([0.0; 3], |v| usable_normal(v[i])),
            uv: finite_uv(&uvs, i),
            tangent: tangents.as_ref().map_or([0.0; 4], |t| t[i]),
            uv1: finite_uv(&uvs1, i),
            color: colors.as_ref().map_or(Vertex::WHITE, |c| unorm16(c[i])),
        })
        .collect();
    let material = primitive.material().index();
    let mut mesh = MeshData::new(name, vertices, indices, material);
    if normals.is_some() {
        mesh.repair_normals();
    } else {
        // glTF: "When normals are not specified, client implementations MUST calculate flat
        // normals", so every triangle gets vertices of its own.
        mesh = flat_shaded(mesh);
    }
    let usable = |t: &[f32; 4]| t[3].is_finite() && Vec3::new(t[0], t[1], t[2]).try_normalize().is_some();
    let good_tangents = tangents.as_ref().is_some_and(|t| t.iter().all(usable));
    if good_tangents && normals.is_some() {
        for v in &mut mesh.vertices {
            let t = Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2]).normalize();
            v.tangent = t.extend(if v.tangent[3] < 0.0 { -1.0 } else { 1.0 }).to_array();
        }
    } else {
        if uvs.is_some() {
            mesh.generate_tangents();
        } else {
            mesh.generate_fallback_tangents();
        }
    }
    Ok(Some(mesh))
}

/// `COLOR_0`: RGB or RGBA, floats or normalised integers; RGB gets alpha 1.
fn read_colors(accessor: &gltf::Accessor, buffers: &Buffers) -> Result<Vec<[f32; 4]>, String> {
    if accessor.dimensions() == gltf::accessor::Dimensions::Vec3 {
        Ok(read_floats::<3>(accessor, buffers)?.into_iter().map(|[r, g, b]| [r, g, b, 1.0]).collect())
    } else {
        read_floats::<4>(accessor, buffers)
    }
}

/// A linear colour as the vertex stores it; non-finite components become 1 (no tint).
fn unorm16(c: [f32; 4]) -> [u16; 4] {
    c.map(|x| if x.is_finite() { (x.clamp(0.0, 1.0) * 65535.0).round() as u16 } else { u16::MAX })
}

/// `n`, or zero (which `repair_normals` replaces by the smooth normal) when it is too short
/// to normalise exactly: a subnormal normal normalises to a vector of length 0.7, not 1.
fn usable_normal(n: [f32; 3]) -> [f32; 3] {
    if Vec3::from(n).length_squared() > 1e-12 {
        n
    } else {
        [0.0; 3]
    }
}

/// The mesh unwelded, each triangle's corners carrying its face normal.
fn flat_shaded(mesh: MeshData) -> MeshData {
    let mut vertices = Vec::with_capacity(mesh.indices.len());
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| mesh.vertices[i as usize]);
        let (pa, pb, pc) = (Vec3::from(a.position), Vec3::from(b.position), Vec3::from(c.position));
        // Scaled by its largest component first, so a subnormal cross product (a tiny
        // triangle) still normalises to unit length; a degenerate triangle gets +Y.
        let face = (pb - pa).cross(pc - pa);
        let normal = (face / face.abs().max_element()).normalize_or(Vec3::Y).to_array();
        vertices.extend([a, b, c].map(|v| Vertex { normal, ..v }));
    }
    let indices = (0..vertices.len() as u32).collect();
    MeshData::new(mesh.name, vertices, indices, mesh.material)
}
