//! The UI pass's display list: triangles in points with a texture and a clip rectangle each,
//! and the texture updates the frame's graph uploads before the pass draws.
//!
//! It is what an immediate-mode UI (the editor's egui) tessellates to, in plain data the backend
//! records without knowing the UI library. Positions are in points, top-left origin; colours are
//! premultiplied sRGB; textures are premultiplied sRGB RGBA8.

/// One UI vertex, laid out as the UI shader reads it (20 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct UiVertex {
    /// Position in points.
    pub pos: [f32; 2],
    /// Texture coordinate, 0..1.
    pub uv: [f32; 2],
    /// Premultiplied sRGB colour.
    pub color: [u8; 4],
}

/// The image a UI mesh samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UiTexture {
    /// A texture the UI uploads itself (the font atlas, images), by the UI's id.
    Managed(u64),
    /// This frame's rendered scene: the graph's output image.
    Viewport,
}

/// Triangles sharing a texture and a clip rectangle.
#[derive(Clone, Debug, PartialEq)]
pub struct UiMesh {
    /// Visible region in points: min x, min y, max x, max y.
    pub clip: [f32; 4],
    /// What the triangles sample.
    pub texture: UiTexture,
    /// Index range in [`UiFrame::indices`].
    pub indices: std::ops::Range<u32>,
    /// Added to every index of the range (the mesh's first vertex in [`UiFrame::vertices`]).
    pub base_vertex: u32,
}

/// How a UI texture is filtered.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UiFilter {
    /// Bilinear.
    #[default]
    Linear,
    /// Nearest texel (pixel art, shadow-map texels).
    Nearest,
}

/// New texels for a managed texture: the whole texture (`pos: None`, which also (re)creates it
/// at `size`) or a patch at `pos`.
#[derive(Clone, Debug, PartialEq)]
pub struct UiTextureUpdate {
    /// The texture.
    pub id: u64,
    /// Where the patch goes; `None` replaces the whole texture.
    pub pos: Option<[u32; 2]>,
    /// Width and height of `rgba`, in texels.
    pub size: [u32; 2],
    /// Premultiplied sRGB RGBA8 texels, row by row.
    pub rgba: Vec<u8>,
    /// Sampling filter (for a whole-texture update; patches keep the texture's).
    pub filter: UiFilter,
}

/// A whole UI frame: what the UI pass draws and what it uploads first.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UiFrame {
    /// Physical pixels per point.
    pub pixels_per_point: f32,
    /// Draw order.
    pub meshes: Vec<UiMesh>,
    /// Every mesh's vertices.
    pub vertices: Vec<UiVertex>,
    /// Every mesh's indices, relative to its `base_vertex`.
    pub indices: Vec<u32>,
    /// Texture updates, applied in order before drawing.
    pub updates: Vec<UiTextureUpdate>,
    /// Textures no longer used, freed once no frame in flight samples them.
    pub frees: Vec<u64>,
}

impl UiFrame {
    /// Drops what would make the UI pass read out of bounds or draw garbage: meshes whose index
    /// range or indices leave the buffers, clip rectangles with a NaN (an infinite side is
    /// fine: it is cut to the window), updates whose texel count
    /// does not match their size. Returns how many items were dropped.
    pub fn sanitize(&mut self) -> usize {
        let before = self.meshes.len() + self.updates.len();
        let (vertices, indices) = (self.vertices.len() as u64, &self.indices);
        self.meshes.retain(|m| {
            let range = m.indices.start as usize..m.indices.end as usize;
            !m.clip.iter().any(|c| c.is_nan())
                && range.start <= range.end
                && indices
                    .get(range)
                    .is_some_and(|ix| ix.iter().all(|&i| u64::from(i) + u64::from(m.base_vertex) < vertices))
        });
        self.updates.retain(|u| {
            let texels = u64::from(u.size[0]) * u64::from(u.size[1]);
            texels > 0 && u.rgba.len() as u64 == texels * 4
        });
        before - self.meshes.len() - self.updates.len()
    }

    /// The distinct textures this frame updates, in first-update order: the graph imports each
    /// as one image written by the upload pass.
    pub fn updated_textures(&self) -> Vec<u64> {
        let mut ids = Vec::new();
        for u in &self.updates {
            if !ids.contains(&u.id) {
                ids.push(u.id);
            }
        }
        ids
    }

    /// Appends a later frame's changes to ones not yet drawn (a frame skipped because the
    /// window had no image must not lose its texture updates); the later drawing replaces this
    /// one's.
    pub fn merge(&mut self, later: UiFrame) {
        let mut updates = std::mem::take(&mut self.updates);
        let mut frees = std::mem::take(&mut self.frees);
        updates.extend(later.updates);
        frees.extend(later.frees);
        *self = UiFrame { updates, frees, ..later };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(indices: std::ops::Range<u32>, base_vertex: u32) -> UiMesh {
        UiMesh { clip: [0.0, 0.0, 10.0, 10.0], texture: UiTexture::Viewport, indices, base_vertex }
    }

    #[test]
    fn sanitize_drops_meshes_that_leave_the_buffers_and_malformed_updates() {
        let mut ui = UiFrame {
            pixels_per_point: 1.0,
            vertices: vec![UiVertex::default(); 4],
            indices: vec![0, 1, 2, 1, 2, 3],
            meshes: vec![mesh(0..3, 0), mesh(3..6, 1), mesh(0..9, 0), mesh(0..3, 0)],
            ..UiFrame::default()
        };
        ui.meshes[3].clip[2] = f32::NAN;
        let update = |size: [u32; 2], n: usize| UiTextureUpdate {
            id: 1,
            pos: None,
            size,
            rgba: vec![0; n],
            filter: UiFilter::Linear,
        };
        ui.updates = vec![update([2, 2], 16), update([2, 2], 15), update([0, 0], 0)];
        assert_eq!(ui.sanitize(), 5);
        // The second mesh's last index, 3 + 1, is past the four vertices.
        assert_eq!(ui.meshes, vec![mesh(0..3, 0)]);
        assert_eq!(ui.updates.len(), 1);
    }

    #[test]
    fn merge_keeps_every_update_and_the_latest_drawing() {
        let update =
            |id| UiTextureUpdate { id, pos: None, size: [1, 1], rgba: vec![0; 4], filter: UiFilter::Nearest };
        let mut pending =
            UiFrame { updates: vec![update(1), update(2)], frees: vec![7], ..UiFrame::default() };
        let later = UiFrame {
            pixels_per_point: 2.0,
            meshes: vec![mesh(0..0, 0)],
            updates: vec![update(1)],
            ..UiFrame::default()
        };
        pending.merge(later);
        assert_eq!(pending.updates.len(), 3);
        assert_eq!(pending.updated_textures(), vec![1, 2]);
        assert_eq!(pending.frees, vec![7]);
        assert_eq!(pending.pixels_per_point, 2.0);
        assert_eq!(pending.meshes.len(), 1);
    }
}
