//! Wavefront OBJ/MTL loading on top of tobj, with line-numbered errors.

mod libraries;
mod scan;

use crate::error::AssetError;
use crate::material::{self, Material};
use crate::math::Aabb;
use crate::mesh::{MeshData, Vertex};
use glam::Vec3;
use std::borrow::Cow;
use std::path::Path;

/// Everything drawable in one OBJ file.
#[derive(Clone, Debug)]
pub struct ObjModel {
    /// One mesh per OBJ object/group and material; never empty.
    pub meshes: Vec<MeshData>,
    /// Materials from the referenced MTL files; `MeshData::material` indexes here.
    pub materials: Vec<Material>,
    /// Union of the mesh bounds; finite.
    pub aabb: Aabb,
    /// Problems that did not stop the load (missing MTL, dropped triangles),
    /// each starting with the file (and line) it is about.
    pub warnings: Vec<String>,
}

impl ObjModel {
    /// The texture files its materials name, each once with the colour space
    /// `SceneAssets::add_obj` decodes it in (base colour sRGB; normal and opacity maps linear):
    /// what to decode ahead of adding the model, in parallel.
    pub fn texture_requests(&self) -> Vec<(std::path::PathBuf, crate::texture::ColorSpace)> {
        use crate::texture::ColorSpace;
        let mut requests = Vec::new();
        for m in &self.materials {
            let slots = [
                (&m.base_color_texture, ColorSpace::Srgb),
                (&m.normal_texture, ColorSpace::Linear),
                (&m.opacity_texture, ColorSpace::Linear),
            ];
            for (path, space) in slots {
                if let Some(p) = path.as_ref().filter(|p| !requests.contains(&((*p).clone(), space))) {
                    requests.push((p.clone(), space));
                }
            }
        }
        requests
    }
}

/// Loads an OBJ file and the MTL libraries it names.
///
/// Faces are triangulated as fans. Points and lines are ignored; a file with
/// no triangles left is [`AssetError::Empty`]. Triangles touching a
/// non-finite position are dropped with a warning. A malformed statement is
/// an [`AssetError::Parse`] naming the file and line.
pub fn load_obj(path: &Path) -> Result<ObjModel, AssetError> {
    load_obj_bytes(&crate::asset_file::read_asset_file(path)?, path)
}

/// [`load_obj`] on the file's contents, already read: `path` names the file in messages, and
/// its folder is where the MTL libraries it names are looked up.
pub fn load_obj_bytes(bytes: &[u8], path: &Path) -> Result<ObjModel, AssetError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = scan::line_of_offset(bytes, e.valid_up_to());
        AssetError::parse(path, Some(line), "not valid UTF-8 text")
    })?;
    let facts = scan::scan_obj(text).map_err(|e| AssetError::parse(path, Some(e.line), e.message))?;

    let mut warnings = Vec::new();
    for (line, what) in &facts.dangling_attribute_refs {
        warnings.push(format!(
            "{}:{line}: faces name {what}s but the file defines none; ignoring them",
            path.display()
        ));
    }
    let text = if let Some(&first) = facts.polyline_lines.first() {
        warnings.push(format!(
            "{}:{first}: ignoring {} line element(s) ('l')",
            path.display(),
            facts.polyline_lines.len()
        ));
        Cow::Owned(comment_out_polylines(text))
    } else {
        Cow::Borrowed(text)
    };

    let obj_dir = path.parent().unwrap_or(Path::new(""));
    let libraries = libraries::MaterialLibraries::new(obj_dir);
    // The update covers fields that exist only when another crate enables
    // tobj's `merging`/`reordering` features (cargo unifies features).
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let (models, tobj_materials) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |p| libraries.load(p))
        .map_err(|e| {
            let line = scan::locate_tobj_error(&text, e);
            AssetError::parse(path, line, e.to_string())
        })?;
    let (library_warnings, material_dirs) = libraries.finish();
    warnings.extend(library_warnings);

    // A library error was already turned into a warning by the loader.
    let materials: Vec<Material> = tobj_materials
        .unwrap_or_default()
        .iter()
        .enumerate()
        .map(|(i, m)| {
            material::from_mtl(m, material_dirs.get(i).map_or(obj_dir, |d| d.as_path()), &mut warnings)
        })
        .collect();
    warn_undefined_materials(path, &facts.used_materials, &materials, &mut warnings);

    let mut meshes = Vec::new();
    for model in &models {
        let context = format!("{}: object '{}'", path.display(), model.name);
        if let Some(mesh) = convert_mesh(model, materials.len(), &context, &mut warnings)
            .map_err(|message| AssetError::parse(path, None, message))?
        {
            meshes.push(mesh);
        }
    }
    if meshes.is_empty() {
        // Had triangles, lost them all to NaN/Inf: say so, since the
        // warnings explaining it are not returned with an error.
        if models.iter().any(|m| m.mesh.indices.len() >= 3) {
            return Err(AssetError::parse(path, None, "every triangle has a non-finite vertex position"));
        }
        return Err(AssetError::Empty { path: path.to_path_buf() });
    }
    let aabb = meshes.iter().fold(Aabb::EMPTY, |acc, m| acc.union(&m.aabb));
    Ok(ObjModel { meshes, materials, aabb, warnings })
}

/// tobj fills `l` polylines with three or more points as polygons; turning
/// them into comments keeps every line number intact.
fn comment_out_polylines(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 64);
    for line in text.split_inclusive('\n') {
        if line.split_whitespace().next() == Some("l") {
            out.push('#');
        }
        out.push_str(line);
    }
    out
}

fn warn_undefined_materials(
    path: &Path,
    used: &[(usize, String)],
    materials: &[Material],
    warnings: &mut Vec<String>,
) {
    let mut reported: Vec<&str> = Vec::new();
    for (line, name) in used {
        if !materials.iter().any(|m| &m.name == name) && !reported.contains(&name.as_str()) {
            reported.push(name);
            warnings.push(format!(
                "{}:{line}: material '{name}' is not defined; using the default",
                path.display()
            ));
        }
    }
}

/// Turns one tobj model into a mesh; `Ok(None)` when no triangle is left.
fn convert_mesh(
    model: &tobj::Model,
    material_count: usize,
    context: &str,
    warnings: &mut Vec<String>,
) -> Result<Option<MeshData>, String> {
    let m = &model.mesh;
    let n = m.positions.len() / 3;
    if let Some(&bad) = m.indices.iter().find(|&&i| i as usize >= n) {
        return Err(format!("{context}: face index {bad} out of range ({n} vertices)"));
    }
    // With single_index, tobj only pushes a normal/uv for corners that have
    // one, so a partial set no longer lines up with the positions.
    let has_normals = n > 0 && m.normals.len() == n * 3;
    let has_uvs = n > 0 && m.texcoords.len() == n * 2;
    if !m.normals.is_empty() && !has_normals {
        warnings.push(format!("{context}: normals on only some face corners; recomputing all"));
    }
    if !m.texcoords.is_empty() && !has_uvs {
        warnings.push(format!("{context}: texture coordinates on only some face corners; ignoring them"));
    }

    let mut bad_uvs = 0;
    let mut vertices: Vec<Vertex> = (0..n)
        .map(|i| {
            let mut uv = if has_uvs {
                // OBJ's v points up from the image's bottom row.
                [m.texcoords[2 * i], 1.0 - m.texcoords[2 * i + 1]]
            } else {
                [0.0; 2]
            };
            if !uv.iter().all(|c| c.is_finite()) {
                bad_uvs += 1;
                uv = [0.0; 2];
            }
            Vertex {
                position: [m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]],
                normal: if has_normals {
                    [m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2]]
                } else {
                    [0.0; 3]
                },
                uv,
                color: vertex_color(&m.vertex_color, i),
                ..Vertex::default()
            }
        })
        .collect();
    if bad_uvs > 0 {
        warnings.push(format!("{context}: {bad_uvs} non-finite texture coordinate(s) set to 0"));
    }

    let finite = |i: u32| Vec3::from(vertices[i as usize].position).is_finite();
    let total = m.indices.len() / 3;
    let mut indices: Vec<u32> =
        m.indices.chunks_exact(3).filter(|t| t.iter().all(|&i| finite(i))).flatten().copied().collect();
    let dropped = total - indices.len() / 3;
    if dropped > 0 {
        warnings.push(format!("{context}: dropped {dropped} triangle(s) with non-finite positions"));
        compact(&mut vertices, &mut indices);
    }
    if indices.is_empty() {
        return Ok(None);
    }

    let material = m.material_id.filter(|&i| i < material_count);
    let mut mesh = MeshData::new(model.name.clone(), vertices, indices, material);
    if has_normals {
        mesh.repair_normals();
    } else {
        mesh.generate_smooth_normals();
    }
    if has_uvs {
        mesh.generate_tangents();
    } else {
        mesh.generate_fallback_tangents();
    }
    Ok(Some(mesh))
}

/// Drops vertices no index refers to (the non-finite ones after filtering).
fn compact(vertices: &mut Vec<Vertex>, indices: &mut [u32]) {
    let mut remap = vec![u32::MAX; vertices.len()];
    let mut kept = Vec::with_capacity(vertices.len());
    for i in indices.iter_mut() {
        let slot = &mut remap[*i as usize];
        if *slot == u32::MAX {
            *slot = kept.len() as u32;
            kept.push(vertices[*i as usize]);
        }
        *i = *slot;
    }
    *vertices = kept;
}

#[cfg(test)]
mod tests;

/// The `v x y z r g b` colour of vertex `i` (linear, as the exporters that write it mean it),
/// or white when the file gives none or an unusable one.
fn vertex_color(colors: &[f32], i: usize) -> [u16; 4] {
    match colors.get(3 * i..3 * i + 3) {
        Some(&[r, g, b]) if [r, g, b].iter().all(|c| c.is_finite()) => {
            let unorm = |c: f32| (c.clamp(0.0, 1.0) * 65535.0).round() as u16;
            [unorm(r), unorm(g), unorm(b), u16::MAX]
        }
        _ => Vertex::WHITE,
    }
}
