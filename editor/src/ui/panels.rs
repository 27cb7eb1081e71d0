//! The tool panels: shadow maps, render settings, render graph, profiler, console and assets.

use super::{EditorState, ShadowCapture};
use crate::console::Level;
use coal_engine::material::LightModel;
use coal_engine::scene::ShadowFilter;
use coal_engine::settings::{DebugView, RenderPath, SkyMode, Tonemapper, DEFAULT_LIGHT_CLUSTERS};
use egui::{Color32, ColorImage, TextureHandle, TextureOptions};

/// The shadow-map panel's state: the displayed range and the textures made from the captures.
#[derive(Default)]
pub(crate) struct ShadowPanel {
    /// Depth fractions shown as black and as white; `None`: each map's own nearest and farthest
    /// drawn depth.
    pub range: Option<(f32, f32)>,
    textures: Vec<TextureHandle>,
    shown: Option<(u64, Option<(f32, f32)>)>,
    /// Set while the panel is on screen: the host captures the maps only then.
    pub wanted: bool,
}

/// A capture as an image: near black, far white within `range` (`None`: the capture's own
/// nearest and farthest depth), texels nothing was drawn into (cleared to the far plane, or
/// not finite) in dark blue.
pub fn shadow_image(capture: &ShadowCapture, range: Option<(f32, f32)>) -> ColorImage {
    let (lo, hi) = range.unwrap_or_else(|| {
        let drawn = capture.depth.iter().copied().filter(|d| d.is_finite() && *d < 1.0);
        drawn.fold((1.0f32, 0.0f32), |(lo, hi), d| (lo.min(d), hi.max(d)))
    });
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    let span = (hi - lo).max(1e-6);
    let pixels = capture
        .depth
        .iter()
        .map(|&d| {
            if !d.is_finite() || d >= 1.0 {
                Color32::from_rgb(10, 16, 40)
            } else {
                let v = ((d - lo) / span).clamp(0.0, 1.0);
                let g = (v * 255.0).round() as u8;
                Color32::from_gray(g)
            }
        })
        .collect();
    ColorImage { size: [capture.width, capture.height], source_size: egui::Vec2::ZERO, pixels }
}

pub(crate) fn shadow_maps(state: &mut EditorState, ui: &mut egui::Ui) {
    state.shadows.wanted = true;
    let mut auto = state.shadows.range.is_none();
    let (mut lo, mut hi) = state.shadows.range.unwrap_or((0.0, 1.0));
    ui.horizontal(|ui| {
        let shadows = ui
            .checkbox(&mut state.settings.shadows, "Shadows")
            .on_hover_text("Shadows on or off (also in Render settings)");
        state.frame.widgets.push(("shadows.enabled", shadows.rect.center()));
        ui.checkbox(&mut auto, "Auto range")
            .on_hover_text("Each map from its nearest to its farthest caster");
        ui.add_enabled_ui(!auto, |ui| {
            ui.label("Range");
            ui.add(egui::Slider::new(&mut lo, 0.0..=1.0).text("near"));
            ui.add(egui::Slider::new(&mut hi, 0.0..=1.0).text("far"));
        });
    });
    state.shadows.range = (!auto).then_some((lo, hi));
    let captures = &state.frame.shadow_maps;
    if captures.is_empty() {
        ui.label(no_shadow_maps_reason(state));
        return;
    }
    // The window host uploads the images itself; without one (tests) they become egui textures.
    let textures: Vec<egui::TextureId> = if state.frame.shadow_textures.len() == captures.len() {
        state.frame.shadow_textures.clone()
    } else {
        let key = (state.frame.shadow_generation, state.shadows.range);
        if state.shadows.shown != Some(key) || state.shadows.textures.len() != captures.len() {
            state.shadows.textures = captures
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    let image = shadow_image(c, state.shadows.range);
                    ui.ctx().load_texture(format!("shadow map {i}"), image, TextureOptions::NEAREST)
                })
                .collect();
            state.shadows.shown = Some(key);
        }
        state.shadows.textures.iter().map(|t| t.id()).collect()
    };
    egui::ScrollArea::both().show(ui, |ui| {
        ui.horizontal_wrapped(|ui| {
            // As many side by side as fit, down to a size that still shows the casters.
            let n = captures.len() as f32;
            let gap = ui.spacing().item_spacing.x;
            let w = ((ui.available_width() - gap * (n - 1.0)) / n).clamp(120.0, 480.0);
            for (capture, texture) in captures.iter().zip(textures) {
                ui.vertical(|ui| {
                    ui.set_max_width(w);
                    ui.add(egui::Label::new(&capture.label).truncate());
                    let h = w * capture.height as f32 / capture.width.max(1) as f32;
                    let image = ui.image((texture, egui::vec2(w, h)));
                    label_regions(ui, image.rect, &capture.regions);
                });
            }
        });
    });
}

/// Outlines each face's region of a shadow image shown in `rect`, and names its light where
/// the region is large enough to hold the name.
fn label_regions(ui: &egui::Ui, rect: egui::Rect, regions: &[(String, [f32; 4])]) {
    let painter = ui.painter_at(rect);
    let font = egui::FontId::proportional(10.0);
    for (label, [x0, y0, x1, y1]) in regions {
        let at = |x: f32, y: f32| rect.min + egui::vec2(x * rect.width(), y * rect.height());
        let region = egui::Rect::from_min_max(at(*x0, *y0), at(*x1, *y1));
        painter.rect_stroke(region, 0.0, egui::Stroke::new(1.0, Color32::YELLOW), egui::StrokeKind::Inside);
        if region.width() > 40.0 && region.height() > 14.0 {
            painter.text(
                region.min + egui::vec2(2.0, 1.0),
                egui::Align2::LEFT_TOP,
                label,
                font.clone(),
                Color32::YELLOW,
            );
        }
    }
}

/// Why this frame has no shadow map, most likely reason first.
fn no_shadow_maps_reason(state: &EditorState) -> &'static str {
    let world = &state.doc.scene.world;
    if !state.settings.shadows {
        "No shadow maps: shadows are off (Render settings)."
    } else if !world.query::<&coal_engine::scene::Light>().iter().any(|(_, l)| l.casts_shadows) {
        "No shadow maps: no light casts shadows (a light's Shadows box in the inspector)."
    } else {
        "No shadow maps this frame: no shadow caster is in a shadow-casting light's view."
    }
}

fn combo<T: PartialEq + Copy>(ui: &mut egui::Ui, label: &str, value: &mut T, options: &[(T, &str)]) {
    let current = options.iter().find(|(v, _)| v == value).map_or("?", |(_, n)| n);
    egui::ComboBox::from_label(label).selected_text(current).show_ui(ui, |ui| {
        for (v, name) in options {
            ui.selectable_value(value, *v, *name);
        }
    });
}

pub(crate) fn render_settings(state: &mut EditorState, ui: &mut egui::Ui) {
    let s = &mut state.settings;
    combo(ui, "Path", &mut s.path, &[(RenderPath::Forward, "forward"), (RenderPath::Deferred, "deferred")]);
    ui.checkbox(&mut s.shadows, "Shadows");
    combo(
        ui,
        "Shadow size",
        &mut s.shadow_size,
        &[
            (None, "per light"),
            (Some(512), "512"),
            (Some(1024), "1024"),
            (Some(2048), "2048"),
            (Some(4096), "4096"),
        ],
    );
    let filters: Vec<(Option<ShadowFilter>, &str)> =
        std::iter::once((None, "per light")).chain(ShadowFilter::ALL.map(|f| (Some(f), f.name()))).collect();
    combo(ui, "Shadow filter", &mut s.shadow_filter, &filters);
    combo(
        ui,
        "Shadow atlas",
        &mut s.shadow_atlas_size,
        &[(1024, "1024"), (2048, "2048"), (4096, "4096"), (8192, "8192")],
    );
    ui.add(egui::Slider::new(&mut s.shadow_distance, 1.0..=1000.0).logarithmic(true).text("Shadow distance"));
    ui.checkbox(&mut s.bloom, "Bloom");
    ui.add(egui::Slider::new(&mut s.bloom_threshold, 0.0..=10.0).text("Bloom threshold"));
    ui.add(egui::Slider::new(&mut s.bloom_intensity, 0.0..=1.0).text("Bloom intensity"));
    ui.add(egui::Slider::new(&mut s.bloom_levels, 0..=8).text("Bloom levels"));
    ui.add(egui::Slider::new(&mut s.exposure, 0.01..=16.0).logarithmic(true).text("Exposure"));
    combo(
        ui,
        "Tonemapper",
        &mut s.tonemapper,
        &[
            (Tonemapper::Aces, "aces"),
            (Tonemapper::Agx, "agx"),
            (Tonemapper::Reinhard, "reinhard"),
            (Tonemapper::None, "none"),
        ],
    );
    ui.add(egui::Slider::new(&mut s.blur, 0.0..=16.0).text("Blur"));
    ui.checkbox(&mut s.grayscale, "Grayscale");
    ui.checkbox(&mut s.grid, "Ground grid (editor view, not kept with the scene)");
    combo(ui, "Sky", &mut s.sky, &[(SkyMode::Auto, "auto"), (SkyMode::On, "on"), (SkyMode::Off, "off")]);
    combo(
        ui,
        "Light model",
        &mut s.light_model,
        &[
            (None, "per material"),
            (Some(LightModel::Pbr), "pbr"),
            (Some(LightModel::BlinnPhong), "blinn_phong"),
        ],
    );
    ui.checkbox(&mut s.energy_compensation, "Energy compensation");
    ui.checkbox(&mut s.force_passes, "Force every pass (no culling)");
    ui.checkbox(&mut s.instancing, "Instanced draws");
    combo(
        ui,
        "Light clusters",
        &mut s.light_clusters,
        &[
            (None, "off (every light at every pixel)"),
            (Some([8, 5, 12]), "8x5x12"),
            (Some([16, 9, 24]), "16x9x24"),
            (Some(DEFAULT_LIGHT_CLUSTERS), "32x18x48"),
            (Some([64, 36, 64]), "64x36x64"),
        ],
    );
    let mut heat = s.debug == DebugView::Clusters;
    if ui.checkbox(&mut heat, "Lights per pixel heat map (debug view, not kept)").changed() {
        s.debug = if heat { DebugView::Clusters } else { DebugView::None };
    }
    if ui.button("Reset to defaults").clicked() {
        // The grid and the debug view are view options, not render settings of the scene.
        *s = coal_engine::settings::RenderSettings { grid: s.grid, debug: s.debug, ..Default::default() };
    }
}

pub(crate) fn render_graph(state: &mut EditorState, ui: &mut egui::Ui) {
    state.graph_wanted = true;
    let info = &state.frame;
    if info.passes.is_empty() {
        ui.label("No frame rendered yet.");
        return;
    }
    ui.label(format!(
        "{} passes run, {} culled for this scene",
        info.passes.len(),
        info.culled.len() + info.omitted.len()
    ));
    egui::Grid::new("graph").striped(true).num_columns(5).show(ui, |ui| {
        ui.strong("Pass");
        ui.strong("Reads");
        ui.strong("Writes");
        ui.strong("Barriers");
        ui.strong("GPU ms");
        ui.end_row();
        for p in &info.passes {
            ui.label(&p.name);
            ui.label(p.reads.join(", "));
            ui.label(p.writes.join(", "));
            ui.label(p.barriers.to_string());
            let ms = info.gpu_ms.iter().find(|(n, _)| *n == p.name).map(|(_, ms)| *ms);
            ui.label(ms.map_or_else(|| "-".into(), |ms| format!("{ms:.2}")));
            ui.end_row();
        }
        for (name, why) in info.culled.iter().chain(&info.omitted) {
            ui.colored_label(Color32::GRAY, format!("{name} (culled)"));
            ui.colored_label(Color32::GRAY, why);
            ui.label("");
            ui.label("");
            ui.label("");
            ui.end_row();
        }
    });
}

pub(crate) fn profiler(state: &mut EditorState, ui: &mut egui::Ui) {
    let info = &state.frame;
    let last = info.frame_ms.back().copied().unwrap_or(0.0);
    let mean = if info.frame_ms.is_empty() {
        0.0
    } else {
        info.frame_ms.iter().sum::<f32>() / info.frame_ms.len() as f32
    };
    ui.horizontal(|ui| {
        ui.label(format!("frame {last:.1} ms (mean {mean:.1} ms over {})", info.frame_ms.len()));
        let label = if info.tracing { "Recording..." } else { "Record trace" };
        if ui.add_enabled(!info.tracing, egui::Button::new(label)).clicked() {
            let path = crate::files::timestamped("coal-editor-trace", "json");
            state.requests.push(super::Request::RecordTrace(path));
        }
    });
    // Frame-time graph, newest on the right, scaled to the slowest frame shown.
    let (rect, _) =
        ui.allocate_exact_size(egui::vec2(ui.available_width().max(50.0), 80.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_gray(20));
    let max = info.frame_ms.iter().copied().fold(1.0f32, f32::max);
    let n = info.frame_ms.len().max(2);
    let points: Vec<egui::Pos2> = info
        .frame_ms
        .iter()
        .enumerate()
        .map(|(i, ms)| {
            egui::pos2(
                rect.min.x + rect.width() * i as f32 / (n - 1) as f32,
                rect.max.y - rect.height() * (ms / max).clamp(0.0, 1.0),
            )
        })
        .collect();
    painter.add(egui::Shape::line(points, egui::Stroke::new(1.0, Color32::from_rgb(120, 200, 120))));
    painter.text(
        rect.left_top(),
        egui::Align2::LEFT_TOP,
        format!("{max:.0} ms"),
        egui::FontId::monospace(10.0),
        Color32::GRAY,
    );
    ui.columns(2, |cols| {
        cols[0].strong("GPU per pass (ms)");
        for (name, ms) in &info.gpu_ms {
            cols[0].label(format!("{name}: {ms:.2}"));
        }
        cols[1].strong("CPU per stage (ms)");
        for (name, ms) in &info.cpu_ms {
            cols[1].label(format!("{name}: {ms:.2}"));
        }
    });
    if !info.device.is_empty() {
        ui.label(format!("device: {}", info.device));
    }
}

pub(crate) fn console(state: &mut EditorState, ui: &mut egui::Ui) {
    ui.horizontal(|ui| {
        ui.add(
            egui::TextEdit::singleline(&mut state.console.filter).hint_text("Filter").desired_width(160.0),
        );
        let levels = [
            (None, "all"),
            (Some(Level::Info), "info+"),
            (Some(Level::Warn), "warn+"),
            (Some(Level::Error), "errors"),
        ];
        for (level, name) in levels {
            ui.selectable_value(&mut state.console.min_level, level, name);
        }
    });
    ui.separator();
    let mut select = None;
    egui::ScrollArea::vertical().stick_to_bottom(true).auto_shrink([false, false]).show(ui, |ui| {
        for entry in state.console.visible() {
            let color = match entry.level {
                Level::Debug => Color32::GRAY,
                Level::Info => ui.visuals().text_color(),
                Level::Warn => Color32::from_rgb(230, 190, 80),
                Level::Error => Color32::from_rgb(240, 100, 90),
            };
            let text = egui::RichText::new(format!("[{}] {}", entry.level.label(), entry.text)).color(color);
            match entry.entity {
                Some(e) => {
                    if ui.link(text).on_hover_text("Select the entity").clicked() {
                        select = Some(e);
                    }
                }
                None => {
                    ui.label(text);
                }
            }
        }
    });
    if let Some(e) = select {
        if state.doc.scene.world.contains(e) {
            state.doc.selection.set(Some(e));
        }
    }
}

pub(crate) fn assets(state: &mut EditorState, ui: &mut egui::Ui) {
    ui.label(format!("{}", state.assets_root.display()));
    ui.label("Drag an OBJ or a glTF into the viewport to place it.");
    ui.separator();
    let files = crate::files::walk(&state.assets_root, 3);
    let mut open = None;
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        for path in files {
            let name = path.strip_prefix(&state.assets_root).unwrap_or(&path).display().to_string();
            let is_obj = path.extension().is_some_and(|x| x.eq_ignore_ascii_case("obj"));
            let is_gltf = coal_engine::gltf::is_gltf_path(&path);
            let is_scene = name.ends_with(".scene.ron");
            if is_obj || is_gltf {
                let id = egui::Id::new(("asset", &name));
                let tag = if is_obj { "obj" } else { "gltf" };
                ui.dnd_drag_source(id, path.clone(), |ui| ui.label(format!("[{tag}] {name}")));
            } else if is_scene {
                if ui.link(format!("[scene] {name}")).on_hover_text("Open").clicked() {
                    open = Some(path.clone());
                }
            } else {
                ui.label(name);
            }
        }
    });
    if let Some(p) = open {
        state.open(p);
    }
}
