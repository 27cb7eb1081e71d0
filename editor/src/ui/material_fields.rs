//! The inspector's material section: factors, light model, alpha mode and a texture per slot.

use super::inspector::vec3;
use coal_engine::frame::MaterialAsset;
use coal_engine::LightModel;
use egui::color_picker::Alpha;
use egui::Rgba;
use glam::Vec3;

/// The fields of `m`, edited in place.
pub(super) fn material_fields(
    ui: &mut egui::Ui,
    m: &mut MaterialAsset,
    textures: &[std::sync::Arc<coal_engine::TextureData>],
) {
    ui.horizontal(|ui| {
        ui.label("Base colour");
        let [r, g, b, a] = m.material.base_color;
        let mut c = Rgba::from_rgba_unmultiplied(r, g, b, a);
        if egui::color_picker::color_edit_button_rgba(ui, &mut c, Alpha::OnlyBlend).changed() {
            let [r, g, b, a] = c.to_rgba_unmultiplied();
            m.material.base_color = [r, g, b, a];
        }
    });
    egui::Grid::new(("mat", m.material.name.as_str())).num_columns(2).show(ui, |ui| {
        ui.label("Metallic");
        ui.add(egui::Slider::new(&mut m.material.metallic, 0.0..=1.0));
        ui.end_row();
        ui.label("Roughness");
        ui.add(egui::Slider::new(&mut m.material.roughness, 0.045..=1.0));
        ui.end_row();
        ui.label("Emissive");
        let mut em = Vec3::from_array(m.material.emissive);
        if vec3(ui, &mut em, 0.01) {
            m.material.emissive = em.max(Vec3::ZERO).to_array();
        }
        ui.end_row();
        ui.label("Light model");
        egui::ComboBox::from_id_salt("light model")
            .selected_text(format!("{:?}", m.material.light_model))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut m.material.light_model, LightModel::Pbr, "Pbr");
                ui.selectable_value(&mut m.material.light_model, LightModel::BlinnPhong, "BlinnPhong");
            });
        ui.end_row();
        alpha_fields(ui, &mut m.material);
        texture_slots(ui, m, textures);
    });
}

/// Alpha mode (with the mask's cutoff) and double-sidedness, in the material grid.
fn alpha_fields(ui: &mut egui::Ui, m: &mut coal_engine::material::Material) {
    use coal_engine::material::AlphaMode;
    ui.label("Alpha");
    ui.horizontal(|ui| {
        let name = match m.alpha_mode {
            AlphaMode::Opaque => "Opaque",
            AlphaMode::Mask { .. } => "Mask",
            AlphaMode::Blend => "Blend",
        };
        egui::ComboBox::from_id_salt("alpha mode").selected_text(name).show_ui(ui, |ui| {
            let cutoff = m.alpha_cutoff().unwrap_or(AlphaMode::DEFAULT_CUTOFF);
            ui.selectable_value(&mut m.alpha_mode, AlphaMode::Opaque, "Opaque");
            if ui.selectable_label(matches!(m.alpha_mode, AlphaMode::Mask { .. }), "Mask").clicked() {
                m.alpha_mode = AlphaMode::mask(cutoff);
            }
            ui.selectable_value(&mut m.alpha_mode, AlphaMode::Blend, "Blend");
        });
        if let AlphaMode::Mask { cutoff } = &mut m.alpha_mode {
            ui.add(egui::Slider::new(cutoff, 0.0..=1.0).text("cutoff"));
        }
    });
    ui.end_row();
    ui.label("Double-sided");
    ui.checkbox(&mut m.double_sided, "");
    ui.end_row();
}

/// A texture picker per slot, in the material grid.
fn texture_slots(
    ui: &mut egui::Ui,
    m: &mut MaterialAsset,
    textures: &[std::sync::Arc<coal_engine::TextureData>],
) {
    for (label, slot) in [
        ("Base colour texture", &mut m.base_color_texture),
        ("Metallic-roughness", &mut m.metallic_roughness_texture),
        ("Normal map", &mut m.normal_texture),
        ("Occlusion", &mut m.occlusion_texture),
        ("Emissive texture", &mut m.emissive_texture),
    ] {
        ui.label(label);
        let name = |t: Option<usize>| match t {
            None => "(none)".to_string(),
            Some(i) => textures.get(i).map_or_else(|| format!("missing {i}"), |t| t.name.clone()),
        };
        egui::ComboBox::from_id_salt(label).selected_text(name(*slot)).show_ui(ui, |ui| {
            ui.selectable_value(slot, None, name(None));
            for i in 0..textures.len() {
                ui.selectable_value(slot, Some(i), name(Some(i)));
            }
        });
        ui.end_row();
    }
}
