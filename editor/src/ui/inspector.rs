//! The inspector: every component of the selection, editable; "Add component" offers only what
//! the entity lacks and each component has a Remove button. Edits go through the document, so
//! each is undoable; a drag on one field merges into one step.

use super::EditorState;
use crate::console::Level;
use crate::document::{same_material, ComponentKind};
use coal_engine::frame::{MaterialAsset, ModelId, ModelSource};
use coal_engine::scene::{LightKind, ShadowFilter, Transform};
use egui::color_picker::Alpha;
use egui::{DragValue, Rgba};
use glam::{EulerRot, Quat, Vec3};

/// Draws the panel.
pub(crate) fn show(state: &mut EditorState, ui: &mut egui::Ui) {
    let Some(e) = state.doc.selection.primary() else {
        ui.label("Nothing selected. Click an entity in the viewport or the scene tree.");
        return;
    };
    let Some(before) = state.doc.state(e) else {
        let world = &state.doc.scene.world;
        state.doc.selection.retain(|e| world.contains(*e));
        return;
    };
    let others: Vec<hecs::Entity> =
        state.doc.selection.entities().iter().copied().filter(|o| *o != e).collect();
    let mut s = before.clone();
    let key = format!("inspector {:?}", e);

    ui.horizontal(|ui| {
        ui.label("Name");
        let mut name = s.name.clone().unwrap_or_default();
        if ui.text_edit_singleline(&mut name).changed() {
            s.name = (!name.is_empty()).then_some(name);
        }
    });
    ui.label(format!("Entity {} (generation {})", e.id(), e.to_bits().get() >> 32));
    if !others.is_empty() {
        let text = format!(
            "{} selected. These are {}'s fields; a field changed here changes in every selected entity \
             that has the component.",
            others.len() + 1,
            before.display_name(e)
        );
        ui.label(egui::RichText::new(text).italics());
    }
    let mut remove: Option<ComponentKind> = None;

    if let Some(t) = s.transform.as_mut() {
        section(ui, "Transform", &mut remove, ComponentKind::Transform, |ui| {
            ui.label("Local (relative to the parent)");
            transform_fields(ui, "local", t);
        });
        // World: edited through the hierarchy, so a parented entity gets the local transform
        // that lands it there. One entity's world place is not a field the others share.
        if let Some(world) = state.doc.world_transform(e).filter(|_| others.is_empty()) {
            if let Some(mut w) = coal_engine::scene::hierarchy::decompose(&world) {
                let old = w;
                ui.indent("world", |ui| {
                    ui.label("World");
                    transform_fields(ui, "world", &mut w);
                });
                if w != old {
                    let result = state.doc.set_world_transform(e, w.matrix(), Some(key.clone() + " world"));
                    state.report(result, "World transform");
                    return;
                }
            }
        }
    }
    if let Some(a) = s.animation.as_mut() {
        section(ui, "TRS animation", &mut remove, ComponentKind::Animation, |ui| {
            egui::Grid::new("anim").num_columns(2).show(ui, |ui| {
                ui.label("Translation / s");
                vec3(ui, &mut a.translation_rate, 0.01);
                ui.end_row();
                ui.label("Rotation deg / s");
                let mut deg = a.rotation_rate * (180.0 / std::f32::consts::PI);
                if vec3(ui, &mut deg, 0.5) {
                    a.rotation_rate = deg * (std::f32::consts::PI / 180.0);
                }
                ui.end_row();
                ui.label("Scale / s");
                vec3(ui, &mut a.scale_rate, 0.01);
                ui.end_row();
            });
        });
    }
    let mut material_edit: Option<(usize, MaterialAsset)> = None;
    if let Some(r) = s.render.as_mut() {
        let assets = &state.doc.scene.assets;
        section(ui, "Render", &mut remove, ComponentKind::Render, |ui| {
            let model_name = |m: ModelId| {
                assets
                    .models
                    .get(m.0 as usize)
                    .map_or_else(|| format!("missing model {}", m.0), |m| m.name.clone())
            };
            egui::ComboBox::from_label("Model").selected_text(model_name(r.model)).show_ui(ui, |ui| {
                for i in 0..assets.models.len() {
                    ui.selectable_value(&mut r.model, ModelId(i as u32), model_name(ModelId(i as u32)));
                }
            });
            let material_name = |m: Option<coal_engine::frame::MaterialId>| match m {
                None => "(the model's own)".to_string(),
                Some(m) => assets.materials.get(m.0 as usize).map_or_else(
                    || format!("missing material {}", m.0),
                    |a| format!("{}: {}", m.0, a.material.name),
                ),
            };
            egui::ComboBox::from_label("Material override")
                .selected_text(material_name(r.material_override))
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut r.material_override, None, material_name(None));
                    for i in 0..assets.materials.len() {
                        let id = Some(coal_engine::frame::MaterialId(i as u32));
                        ui.selectable_value(&mut r.material_override, id, material_name(id));
                    }
                });
            ui.checkbox(&mut r.visible, "Visible");
            ui.checkbox(&mut r.casts_shadows, "Casts shadows");
            ui.checkbox(&mut r.receives_shadows, "Receives shadows");
            // The materials this entity draws with.
            let mut used: Vec<usize> = match r.material_override {
                Some(m) => vec![m.0 as usize],
                None => assets
                    .models
                    .get(r.model.0 as usize)
                    .map(|m| m.parts.iter().map(|(_, mat)| mat.0 as usize).collect())
                    .unwrap_or_default(),
            };
            used.sort_unstable();
            used.dedup();
            for index in used {
                let Some(asset) = assets.materials.get(index) else { continue };
                let mut edited = asset.clone();
                egui::CollapsingHeader::new(format!("Material {index}: {}", asset.material.name))
                    .id_salt(("material", index))
                    .default_open(true)
                    .show(ui, |ui| {
                        super::material_fields::material_fields(ui, &mut edited, &assets.textures)
                    });
                if !same_material(&edited, asset) {
                    material_edit = Some((index, edited));
                }
            }
        });
    }
    if let Some(l) = s.light.as_mut() {
        let widgets = &mut state.frame.widgets;
        section(ui, "Light", &mut remove, ComponentKind::Light, |ui| light_fields(ui, l, widgets));
    }
    if let Some(c) = s.camera.as_mut() {
        section(ui, "Camera", &mut remove, ComponentKind::Camera, |ui| {
            egui::Grid::new("camera").num_columns(2).show(ui, |ui| {
                ui.label("Field of view");
                ui.drag_angle(&mut c.fov_y);
                c.fov_y = c.fov_y.clamp(1e-3, 3.1);
                ui.end_row();
                ui.label("Near plane");
                ui.add(DragValue::new(&mut c.near).speed(0.001).range(1e-4..=100.0));
                ui.end_row();
            });
            ui.checkbox(&mut c.active, "Active");
        });
    }
    let mut reload = false;
    if s.script.is_some() {
        let last_error = state
            .console
            .entries()
            .iter()
            .rev()
            .find(|l| l.entity == Some(e) && l.level == Level::Error)
            .map(|l| l.text.clone());
        let script = s.script.as_mut().map(|sc| sc.path().display().to_string()).unwrap_or_default();
        let mut path = script.clone();
        section(ui, "Script", &mut remove, ComponentKind::Script, |ui| {
            ui.horizontal(|ui| {
                ui.label("File");
                ui.text_edit_singleline(&mut path);
            });
            reload = ui
                .button("Reload")
                .on_hover_text("Restarts the scripts in play mode (a changed file also reloads by itself)")
                .clicked();
            match &last_error {
                Some(err) => ui.colored_label(egui::Color32::from_rgb(230, 90, 80), err),
                None => ui.label("No errors"),
            };
        });
        if path != script {
            s.script = Some(coal_lua::Script::new(path));
        }
    }

    ui.separator();
    let missing: Vec<ComponentKind> = ComponentKind::ALL.into_iter().filter(|k| !k.present(&s)).collect();
    let mut add = None;
    ui.add_enabled_ui(!missing.is_empty(), |ui| {
        ui.menu_button("Add component", |ui| {
            for k in &missing {
                if ui.button(k.label()).clicked() {
                    add = Some(*k);
                    ui.close();
                }
            }
        });
    });

    if let Some((index, asset)) = material_edit {
        let result = state.doc.set_material(index, asset, Some(format!("material {index}")));
        state.report(result, "Material");
    } else if !others.is_empty() && (s != before || remove.is_some() || add.is_some()) {
        // Added and removed components carry over like changed fields.
        if let Some(kind) = remove {
            kind.remove_from(&mut s);
        }
        if let Some(kind) = add {
            let model = first_model(state);
            kind.add_default_to(&mut s, model);
        }
        let result = state.doc.set_state_shared(e, s, &others, Some(key));
        state.report(result, "Edit");
    } else if let Some(kind) = remove {
        let result = state.doc.remove_component(e, kind);
        state.report(result, "Remove component");
    } else if let Some(kind) = add {
        let model = first_model(state);
        let result = state.doc.add_component(e, kind, model);
        state.report(result, "Add component");
    } else if s != before {
        let result = state.doc.set_state(e, s, "Edit component", Some(key));
        state.report(result, "Edit");
    } else if reload {
        state.restart_scripts();
    }
}

/// The light's fields: type, colour, intensity, range and cones where the type has them, and
/// the shadow settings when it casts shadows.
fn light_fields(
    ui: &mut egui::Ui,
    l: &mut coal_engine::scene::Light,
    widgets: &mut Vec<(&'static str, egui::Pos2)>,
) {
    egui::ComboBox::from_label("Type").selected_text(format!("{:?}", l.kind)).show_ui(ui, |ui| {
        for k in [LightKind::Directional, LightKind::Point, LightKind::Spot] {
            ui.selectable_value(&mut l.kind, k, format!("{k:?}"));
        }
    });
    ui.horizontal(|ui| {
        ui.label("Colour");
        let mut c = Rgba::from_rgb(l.color.x, l.color.y, l.color.z);
        if egui::color_picker::color_edit_button_rgba(ui, &mut c, Alpha::Opaque).changed() {
            l.color = Vec3::new(c.r(), c.g(), c.b());
        }
    });
    egui::Grid::new("light").num_columns(2).show(ui, |ui| {
        ui.label("Intensity");
        let field = ui.add(DragValue::new(&mut l.intensity).speed(0.05).range(0.0..=1e6));
        widgets.push(("light.intensity", field.rect.center()));
        ui.end_row();
        if l.kind != LightKind::Directional {
            ui.label("Range");
            ui.add(DragValue::new(&mut l.range).speed(0.05).range(0.0..=1e6));
            ui.end_row();
        }
        if l.kind == LightKind::Spot {
            ui.label("Inner cone");
            ui.drag_angle(&mut l.inner_cone);
            ui.end_row();
            ui.label("Outer cone");
            ui.drag_angle(&mut l.outer_cone);
            ui.end_row();
            l.inner_cone = l.inner_cone.clamp(0.0, std::f32::consts::FRAC_PI_2);
            l.outer_cone = l.outer_cone.clamp(l.inner_cone, std::f32::consts::FRAC_PI_2);
        }
    });
    ui.checkbox(&mut l.casts_shadows, "Casts shadows");
    if l.casts_shadows {
        let sh = &mut l.shadow;
        egui::Grid::new("shadow").num_columns(2).show(ui, |ui| {
            ui.label("Resolution");
            egui::ComboBox::from_id_salt("res").selected_text(sh.resolution.to_string()).show_ui(ui, |ui| {
                for r in [256, 512, 1024, 2048, 4096] {
                    ui.selectable_value(&mut sh.resolution, r, r.to_string());
                }
            });
            ui.end_row();
            ui.label("Filter");
            egui::ComboBox::from_id_salt("filter").selected_text(sh.filter.name()).show_ui(ui, |ui| {
                for f in ShadowFilter::ALL {
                    ui.selectable_value(&mut sh.filter, f, f.name());
                }
            });
            ui.end_row();
            ui.label("Constant bias");
            ui.add(DragValue::new(&mut sh.constant_bias).speed(0.05).range(0.0..=100.0));
            ui.end_row();
            ui.label("Slope bias");
            ui.add(DragValue::new(&mut sh.slope_bias).speed(0.05).range(0.0..=100.0));
            ui.end_row();
            ui.label("Normal offset (texels)");
            ui.add(DragValue::new(&mut sh.normal_offset).speed(0.05).range(0.0..=100.0));
            ui.end_row();
            ui.label("Source size");
            ui.add(DragValue::new(&mut sh.source_size).speed(0.01).range(0.0..=100.0));
            ui.end_row();
        });
        ui.checkbox(&mut sh.cull_front_faces, "Cull front faces");
    }
}

/// A model for a new render component: the first the scene has, else a cube.
fn first_model(state: &mut EditorState) -> ModelId {
    if state.doc.scene.assets.models.is_empty() {
        state.doc.assets_version += 1;
        return state.doc.scene.assets.add_primitive(ModelSource::Cube);
    }
    ModelId(0)
}

fn section(
    ui: &mut egui::Ui,
    title: &str,
    remove: &mut Option<ComponentKind>,
    kind: ComponentKind,
    body: impl FnOnce(&mut egui::Ui),
) {
    let id = ui.make_persistent_id(("section", title));
    egui::collapsing_header::CollapsingState::load_with_default_open(ui.ctx(), id, true)
        .show_header(ui, |ui| {
            ui.strong(title);
            if ui.small_button("Remove").on_hover_text(format!("Remove the {title} component")).clicked() {
                *remove = Some(kind);
            }
        })
        .body(body);
}

/// Three fields sharing the width there is (never narrower than a short number), so a narrow
/// panel shows them whole rather than cutting the last one off.
pub(super) fn vec3(ui: &mut egui::Ui, v: &mut Vec3, speed: f32) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        let gap = ui.spacing().item_spacing.x;
        let width = ((ui.available_width() - 2.0 * gap) / 3.0).clamp(52.0, 90.0);
        let height = ui.spacing().interact_size.y;
        for (c, label) in [(&mut v.x, "x"), (&mut v.y, "y"), (&mut v.z, "z")] {
            let field = DragValue::new(c).speed(speed).prefix(format!("{label} "));
            changed |= ui.add_sized([width, height], field).changed();
        }
    });
    changed
}

/// Translation, rotation in degrees (XYZ Euler) and scale.
fn transform_fields(ui: &mut egui::Ui, salt: &str, t: &mut Transform) {
    egui::Grid::new(salt).num_columns(2).show(ui, |ui| {
        ui.label("Translation");
        vec3(ui, &mut t.translation, 0.01);
        ui.end_row();
        ui.label("Rotation (deg)");
        let (x, y, z) = t.rotation.to_euler(EulerRot::XYZ);
        // + 0.0 turns the -0.0 a quaternion's Euler angles often have into 0.0.
        let mut deg = Vec3::new(x, y, z) * (180.0 / std::f32::consts::PI) + Vec3::ZERO;
        if vec3(ui, &mut deg, 0.5) {
            let r = deg * (std::f32::consts::PI / 180.0);
            let q = Quat::from_euler(EulerRot::XYZ, r.x, r.y, r.z).normalize();
            if q.is_finite() {
                t.rotation = q;
            }
        }
        ui.end_row();
        ui.label("Scale");
        vec3(ui, &mut t.scale, 0.01);
        ui.end_row();
    });
}
