//! The alpha of a masked material at a ray hit, computed as the shaders do (factor times vertex
//! colour times the base colour texture, through the slot's UV set and transform), so a click
//! through a fence's gap reaches what lies behind it.

use super::TriangleHit;
use crate::frame::{MaterialAsset, SceneAssets, TextureSlot};
use crate::mesh::MeshData;
use crate::texture::sampling::Wrap;
use crate::texture::TextureData;

/// The alpha `m` has where `hit` lies on `mesh` (1 where anything is missing: an unreadable
/// surface is solid, so it stays pickable).
pub(super) fn alpha_at(assets: &SceneAssets, m: &MaterialAsset, mesh: &MeshData, hit: &TriangleHit) -> f32 {
    let corners = mesh.indices.get(3 * hit.triangle..3 * hit.triangle + 3);
    let Some(vertices) =
        corners.and_then(|c| c.iter().map(|&i| mesh.vertices.get(i as usize)).collect::<Option<Vec<_>>>())
    else {
        return 1.0;
    };
    let w = hit.barycentrics;
    let blend = |f: &dyn Fn(usize) -> f32| w.x * f(0) + w.y * f(1) + w.z * f(2);
    let vertex_alpha = blend(&|i| f32::from(vertices[i].color[3]) / 65535.0);
    let mut alpha = m.material.base_color[3] * vertex_alpha;
    let sampling = m.sampling(TextureSlot::BaseColor);
    if let Some(texture) = m.base_color_texture.and_then(|t| assets.textures.get(t)) {
        let set = |i: usize| if sampling.uv_set == 1 { vertices[i].uv1 } else { vertices[i].uv };
        let uv = [blend(&|i| set(i)[0]), blend(&|i| set(i)[1])];
        alpha *= texel_alpha(texture, sampling.transform.apply(uv), sampling.sampler.wrap);
    }
    if alpha.is_finite() {
        alpha
    } else {
        1.0
    }
}

/// The nearest first-level texel's alpha at `uv`, addressed as the sampler wraps.
fn texel_alpha(texture: &TextureData, uv: [f32; 2], wrap: [Wrap; 2]) -> f32 {
    let address = |c: f32, size: u32, wrap: Wrap| -> usize {
        let c = if c.is_finite() { c } else { 0.0 };
        let unit = match wrap {
            Wrap::Repeat => c.rem_euclid(1.0),
            Wrap::MirroredRepeat => {
                let m = c.rem_euclid(2.0);
                if m > 1.0 {
                    2.0 - m
                } else {
                    m
                }
            }
            Wrap::ClampToEdge => c.clamp(0.0, 1.0),
        };
        ((unit * size as f32) as usize).min(size as usize - 1)
    };
    let (x, y) = (address(uv[0], texture.width, wrap[0]), address(uv[1], texture.height, wrap[1]));
    let index = 4 * (y * texture.width as usize + x) + 3;
    texture.mips.first().and_then(|m| m.get(index)).map_or(1.0, |&a| f32::from(a) / 255.0)
}
