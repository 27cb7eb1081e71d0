//! egui's output as the engine's UI display list ([`coal_engine::ui::UiFrame`]), which the
//! frame's graph uploads and draws in its UI pass.

use coal_engine::ui::{UiFilter, UiFrame, UiMesh, UiTexture, UiTextureUpdate, UiVertex};

/// The egui texture id the viewport panel shows: the frame's rendered scene.
pub const VIEWPORT_TEXTURE: egui::TextureId = egui::TextureId::User(0);

/// The UI frame of tessellated `primitives` (no texture changes: see [`texture_changes`]).
pub fn ui_frame(primitives: &[egui::ClippedPrimitive], pixels_per_point: f32) -> UiFrame {
    let mut ui = UiFrame { pixels_per_point, ..UiFrame::default() };
    for primitive in primitives {
        let egui::epaint::Primitive::Mesh(mesh) = &primitive.primitive else { continue };
        let Some(texture) = texture(mesh.texture_id) else { continue };
        if mesh.indices.is_empty() {
            continue;
        }
        let clip = primitive.clip_rect;
        let start = ui.indices.len() as u32;
        let base_vertex = ui.vertices.len() as u32;
        ui.vertices.extend(mesh.vertices.iter().map(|v| UiVertex {
            pos: [v.pos.x, v.pos.y],
            uv: [v.uv.x, v.uv.y],
            color: v.color.to_array(),
        }));
        ui.indices.extend_from_slice(&mesh.indices);
        ui.meshes.push(UiMesh {
            clip: [clip.min.x, clip.min.y, clip.max.x, clip.max.y],
            texture,
            indices: start..ui.indices.len() as u32,
            base_vertex,
        });
    }
    ui
}

/// egui's texture changes as a UI frame that draws nothing; `delta` is left empty (egui
/// counts the changes as applied: hand them to the renderer at once, so no error on the way to
/// the draw loses them).
pub fn texture_changes(delta: &mut egui::TexturesDelta) -> UiFrame {
    let mut ui = UiFrame::default();
    for (id, image) in delta.set.iter().flat_map(|(id, deltas)| deltas.iter().map(move |d| (id, d))) {
        let egui::TextureId::Managed(id) = *id else { continue };
        let egui::ImageData::Color(color) = &image.image;
        let filter = match image.options.magnification {
            egui::TextureFilter::Nearest => UiFilter::Nearest,
            egui::TextureFilter::Linear => UiFilter::Linear,
        };
        ui.updates.push(UiTextureUpdate {
            id,
            pos: image.pos.map(|[x, y]| [x as u32, y as u32]),
            size: [color.size[0] as u32, color.size[1] as u32],
            rgba: color.pixels.iter().flat_map(|c| c.to_array()).collect(),
            filter,
        });
    }
    ui.frees = delta
        .free
        .iter()
        .filter_map(|id| match id {
            egui::TextureId::Managed(id) => Some(*id),
            egui::TextureId::User(_) => None,
        })
        .collect();
    delta.clear();
    ui
}

/// The engine's name for an egui texture; `None` for user textures Coal did not register.
fn texture(id: egui::TextureId) -> Option<UiTexture> {
    match id {
        egui::TextureId::Managed(id) => Some(UiTexture::Managed(id)),
        VIEWPORT_TEXTURE => Some(UiTexture::Viewport),
        egui::TextureId::User(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_real_egui_frame_converts_to_meshes_within_the_buffers_and_the_font_atlas_upload() {
        let ctx = egui::Context::default();
        let output = ctx.run_ui(egui::RawInput::default(), |ui| {
            ui.label("Coal");
            ui.image(egui::load::SizedTexture::new(VIEWPORT_TEXTURE, egui::vec2(64.0, 32.0)));
        });
        let mut delta = output.textures_delta;
        let mut ui = texture_changes(&mut delta);
        assert!(delta.is_empty());
        let primitives = ctx.tessellate(output.shapes, output.pixels_per_point);
        ui.merge(ui_frame(&primitives, output.pixels_per_point));
        assert_eq!(ui.sanitize(), 0, "egui's own output is well formed");
        assert!(ui.meshes.iter().any(|m| m.texture == UiTexture::Viewport), "the viewport image is drawn");
        assert!(ui.meshes.iter().any(|m| matches!(m.texture, UiTexture::Managed(_))), "text is drawn");
        // The first frame uploads the whole font atlas, texel for texel.
        let atlas = ui.updates.iter().find(|u| u.pos.is_none()).expect("the font atlas");
        assert_eq!(atlas.rgba.len() as u32, atlas.size[0] * atlas.size[1] * 4);
    }

    #[test]
    fn unknown_user_textures_are_not_drawn() {
        let mesh = egui::epaint::Mesh { texture_id: egui::TextureId::User(7), ..Default::default() };
        let mut mesh = mesh;
        mesh.add_triangle(0, 0, 0);
        mesh.vertices.push(Default::default());
        let primitive = egui::ClippedPrimitive {
            clip_rect: egui::Rect::EVERYTHING,
            primitive: egui::epaint::Primitive::Mesh(mesh),
        };
        let ui = ui_frame(&[primitive], 1.0);
        assert!(ui.meshes.is_empty());
    }
}
