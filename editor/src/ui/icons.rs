//! Lights and cameras have no mesh to see or click: each gets an icon in the viewport (a light
//! in its colour, a camera as a small body and lens), which a click picks before the meshes
//! behind it; the selected light shows its reach (a point light's range as three circles, a
//! spot's cone, a directional light's direction).

use super::EditorState;
use coal_engine::scene::{CameraComponent, Light, LightKind};
use egui::{Color32, Painter, Pos2, Rect, Shape, Stroke};
use glam::{Mat4, Vec3};

/// Icon radius in points; a click this close to an icon's centre picks it.
pub(crate) const ICON_RADIUS: f32 = 8.0;

/// One icon on screen.
struct Icon {
    entity: hecs::Entity,
    at: Pos2,
    kind: IconKind,
}

enum IconKind {
    Light(Color32),
    Camera,
}

/// Every light's and camera's icon in the viewport at `rect`, nearest the camera last.
fn icons(state: &EditorState, rect: Rect, view_proj: &Mat4) -> Vec<Icon> {
    let world = &state.doc.scene.world;
    let mut icons: Vec<(f32, Icon)> = Vec::new();
    let mut add = |entity, kind| {
        let Some(p) = state.doc.world_transform(entity).map(|m| m.w_axis.truncate()) else { return };
        let clip = *view_proj * p.extend(1.0);
        if let Some(at) = super::viewport::project(view_proj, rect, p).filter(|at| rect.contains(*at)) {
            icons.push((clip.w, Icon { entity, at, kind }));
        }
    };
    for (e, light) in world.query::<&Light>().iter() {
        add(e, IconKind::Light(light_colour(light.color)));
    }
    for (e, _) in world.query::<&CameraComponent>().iter() {
        add(e, IconKind::Camera);
    }
    icons.sort_by(|a, b| b.0.total_cmp(&a.0));
    icons.into_iter().map(|(_, icon)| icon).collect()
}

/// A light's colour at full brightness (its hue, whatever its intensity).
fn light_colour(c: Vec3) -> Color32 {
    let c = if c.is_finite() { c.max(Vec3::ZERO) } else { Vec3::ONE };
    let c = c / c.max_element().max(1e-6);
    let byte = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    Color32::from_rgb(byte(c.x), byte(c.y), byte(c.z))
}

/// Draws the icons, and the selected light's reach.
pub(crate) fn draw(state: &EditorState, painter: &Painter, rect: Rect, view_proj: &Mat4) {
    for &e in state.doc.selection.entities() {
        if let (Ok(light), Some(world)) =
            (state.doc.scene.world.get::<&Light>(e), state.doc.world_transform(e))
        {
            draw_reach(painter, rect, view_proj, &light, &world);
        }
    }
    let outline = Stroke::new(1.5, Color32::from_gray(20));
    for icon in icons(state, rect, view_proj) {
        let selected = state.doc.selection.contains(icon.entity);
        let ring = Stroke::new(
            2.0,
            if selected { Color32::from_rgb(255, 170, 40) } else { Color32::from_gray(235) },
        );
        match icon.kind {
            IconKind::Light(colour) => {
                for k in 0..8 {
                    let a = k as f32 * std::f32::consts::FRAC_PI_4;
                    let d = egui::vec2(a.cos(), a.sin());
                    painter
                        .line_segment([icon.at + d * ICON_RADIUS, icon.at + d * (ICON_RADIUS + 4.0)], ring);
                }
                painter.circle(icon.at, ICON_RADIUS, colour, outline);
                painter.circle_stroke(icon.at, ICON_RADIUS + 1.5, ring);
            }
            IconKind::Camera => {
                let body = Rect::from_center_size(icon.at + egui::vec2(-2.0, 0.0), egui::vec2(12.0, 9.0));
                painter.rect_filled(body, 1.5, Color32::from_gray(60));
                painter.rect_stroke(body, 1.5, ring, egui::StrokeKind::Outside);
                let lens = [
                    icon.at + egui::vec2(4.0, 0.0),
                    icon.at + egui::vec2(9.0, -4.5),
                    icon.at + egui::vec2(9.0, 4.5),
                ];
                painter.add(Shape::convex_polygon(lens.to_vec(), Color32::from_gray(60), ring));
            }
        }
    }
}

/// The icon under `pos`, if any: the nearest the camera of those within reach.
pub(crate) fn pick(state: &EditorState, rect: Rect, view_proj: &Mat4, pos: Pos2) -> Option<hecs::Entity> {
    let icons = icons(state, rect, view_proj);
    icons.iter().rev().find(|icon| icon.at.distance(pos) <= ICON_RADIUS + 2.0).map(|icon| icon.entity)
}

/// A point light's range as three great circles, a spot's cone out to its range, a directional
/// light's direction as a line.
fn draw_reach(painter: &Painter, rect: Rect, view_proj: &Mat4, light: &Light, world: &Mat4) {
    let stroke = Stroke::new(1.0, Color32::from_rgba_unmultiplied(255, 210, 120, 200));
    let origin = world.w_axis.truncate();
    let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Y);
    let (side, up) = forward.any_orthonormal_pair();
    let line = |points: Vec<Vec3>| {
        let screen: Option<Vec<Pos2>> =
            points.iter().map(|p| super::viewport::project(view_proj, rect, *p)).collect();
        if let Some(screen) = screen {
            painter.add(Shape::line(screen, stroke));
        }
    };
    let circle = |centre: Vec3, a: Vec3, b: Vec3, radius: f32| {
        (0..=48)
            .map(|k| {
                let t = k as f32 / 48.0 * std::f32::consts::TAU;
                centre + (a * t.cos() + b * t.sin()) * radius
            })
            .collect::<Vec<_>>()
    };
    let range = if light.range.is_finite() && light.range > 0.0 { light.range } else { 1.0 };
    match light.kind {
        LightKind::Point => {
            for (a, b) in [(Vec3::X, Vec3::Y), (Vec3::Y, Vec3::Z), (Vec3::Z, Vec3::X)] {
                line(circle(origin, a, b, range));
            }
        }
        LightKind::Spot => {
            let half = light.outer_cone.clamp(0.0, 1.5);
            let (centre, radius) = (origin + forward * range * half.cos(), range * half.sin());
            let rim = circle(centre, side, up, radius);
            for p in rim.iter().step_by(12) {
                line(vec![origin, *p]);
            }
            line(rim);
        }
        LightKind::Directional => line(vec![origin, origin + forward * 2.0]),
    }
}
