//! The node hierarchy, with the lights (`KHR_lights_punctual`) and cameras nodes carry.

use crate::light::LightKind;
use crate::scene::{CameraComponent, Light, Transform};
use glam::{Mat4, Quat, Vec3};
use gltf::khr_lights_punctual::Kind;

/// One glTF node, placed relative to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfNode {
    /// The node's name, or `node N`.
    pub name: String,
    /// Index of the parent in [`super::GltfModel::nodes`]; parents come before their children.
    pub parent: Option<usize>,
    /// Local transform (a matrix node decomposed into TRS; shear is lost).
    pub transform: Transform,
    /// Indices into [`super::GltfModel::meshes`]: the primitives of the node's mesh.
    pub meshes: Vec<usize>,
    /// The glTF mesh it draws (an index into [`super::GltfModel::mesh_names`]).
    pub mesh: Option<usize>,
    /// A `KHR_lights_punctual` light, in Coal's units (see [`convert_light`]).
    pub light: Option<Light>,
    /// A perspective camera.
    pub camera: Option<CameraComponent>,
}

/// The nodes of the default scene (or the first, or every root when the file has no scenes),
/// parents first. `primitives[m]` lists the converted meshes of glTF mesh `m`. A node reached
/// twice (a cycle, or one node under two parents) is an error.
pub(super) fn collect_nodes(
    doc: &gltf::Document,
    primitives: &[Vec<usize>],
    warnings: &mut Vec<String>,
) -> Result<Vec<GltfNode>, String> {
    let count = doc.nodes().len();
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            let mut is_child = vec![false; count];
            doc.nodes().flat_map(|n| n.children()).for_each(|c| is_child[c.index()] = true);
            doc.nodes().filter(|n| !is_child[n.index()]).collect()
        }
    };
    let mut seen = vec![false; count];
    let mut out = Vec::new();
    // An explicit stack: a hostile chain of a million nodes must not overflow the call stack.
    let mut stack: Vec<(gltf::Node, Option<usize>)> = roots.into_iter().rev().map(|n| (n, None)).collect();
    let mut orthographic = 0;
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut seen[node.index()], true) {
            return Err(format!(
                "node {} is reached twice in the hierarchy (a cycle, or two parents)",
                node.index()
            ));
        }
        let camera = node.camera().and_then(|c| match c.projection() {
            gltf::camera::Projection::Perspective(p) => Some(convert_camera(&p)),
            gltf::camera::Projection::Orthographic(_) => {
                orthographic += 1;
                None
            }
        });
        out.push(GltfNode {
            name: node.name().map_or_else(|| format!("node {}", node.index()), str::to_owned),
            parent,
            transform: local_transform(&node)?,
            meshes: node.mesh().and_then(|m| primitives.get(m.index())).cloned().unwrap_or_default(),
            mesh: node.mesh().map(|m| m.index()),
            light: node.light().map(|l| convert_light(&l)),
            camera,
        });
        let me = out.len() - 1;
        stack.extend(node.children().collect::<Vec<_>>().into_iter().rev().map(|c| (c, Some(me))));
    }
    if orthographic > 0 {
        warnings.push(format!(
            "{orthographic} orthographic camera(s) not imported (Coal's cameras are perspective)"
        ));
    }
    // The first camera is the one frames are rendered from.
    for c in out.iter_mut().filter_map(|n| n.camera.as_mut()).skip(1) {
        c.active = false;
    }
    Ok(out)
}

/// The node's TRS; non-finite values are an error, since they would reach the GPU.
fn local_transform(node: &gltf::Node) -> Result<Transform, String> {
    let (translation, rotation, scale) = match node.transform() {
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            (Vec3::from(translation), Quat::from_array(rotation), Vec3::from(scale))
        }
        gltf::scene::Transform::Matrix { matrix } => {
            let (s, r, t) = Mat4::from_cols_array_2d(&matrix).to_scale_rotation_translation();
            (t, r, s)
        }
    };
    if !(translation.is_finite() && rotation.is_finite() && scale.is_finite()) {
        return Err(format!("node {} has a non-finite transform", node.index()));
    }
    let rotation = if rotation.length_squared() > 1e-12 { rotation.normalize() } else { Quat::IDENTITY };
    Ok(Transform { translation, rotation, scale })
}

/// Coal's light from a glTF one. Coal has no physical camera: its lights are radiance
/// multipliers lit through `exposure` with inverse-square falloff. glTF intensities pass
/// through unchanged (lux for a directional light, candela for point and spot lights), so
/// one Coal unit is one lux at the surface either way and the file's lights keep their
/// balance. A light without a range reaches where its intensity falls to 1/256:
/// `16 * sqrt(intensity)` metres, at least 1.
pub fn convert_light(light: &gltf::khr_lights_punctual::Light) -> Light {
    let finite = |x: f32, or: f32| if x.is_finite() { x } else { or };
    let intensity = finite(light.intensity(), 1.0).max(0.0);
    let range = light.range().map(|r| finite(r, 0.0)).filter(|&r| r > 0.0);
    let mut out = Light {
        kind: LightKind::Point,
        color: Vec3::from(light.color().map(|c| finite(c, 1.0).max(0.0))),
        intensity,
        range: range.unwrap_or_else(|| (16.0 * intensity.sqrt()).max(1.0)),
        ..Light::default()
    };
    match light.kind() {
        Kind::Directional => out.kind = LightKind::Directional,
        Kind::Point => {}
        Kind::Spot { inner_cone_angle, outer_cone_angle } => {
            let outer =
                finite(outer_cone_angle, std::f32::consts::FRAC_PI_4).clamp(0.0, std::f32::consts::FRAC_PI_2);
            out.kind = LightKind::Spot;
            out.outer_cone = outer;
            out.inner_cone = finite(inner_cone_angle, 0.0).clamp(0.0, outer);
        }
    }
    out
}

/// A perspective camera; glTF's aspect ratio is dropped (Coal's follows the image).
fn convert_camera(p: &gltf::camera::Perspective) -> CameraComponent {
    let default = CameraComponent::default();
    let fov = p.yfov();
    let near = p.znear();
    CameraComponent {
        fov_y: if fov.is_finite() && fov > 0.0 && fov < std::f32::consts::PI { fov } else { default.fov_y },
        near: if near.is_finite() && near > 0.0 { near } else { default.near },
        active: true,
    }
}
