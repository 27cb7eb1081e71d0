//! Scenes with a given number of lights, for the rows of `coal bench frame` that compare light
//! counts: the same scene object takes every count in turn (only lights change, so its uploaded
//! assets stay), and [`restore_lights`] gives it back its own.

use coal_engine::glam::Vec3;
use coal_engine::scene::{Light, LightKind, Transform};
use coal_runtime::scenes::LoadedScene;

/// Marks a light [`set_light_count`] added.
struct AddedLight;

/// A light of the scene's own that [`set_light_count`] switched off.
struct HiddenLight(Light);

/// Gives the scene back exactly its own lights: the added ones go, the hidden ones return.
pub fn restore_lights(scene: &mut LoadedScene) {
    let world = &mut scene.scene.world;
    let added: Vec<_> = world.query::<&AddedLight>().iter().map(|(e, _)| e).collect();
    for entity in added {
        let _ = world.despawn(entity);
    }
    let hidden: Vec<_> = world.query::<&HiddenLight>().iter().map(|(e, h)| (e, h.0)).collect();
    for (entity, light) in hidden {
        let _ = world.remove_one::<HiddenLight>(entity);
        let _ = world.insert_one(entity, light);
    }
}

/// Makes the scene hold exactly `count` lights. Fewer than it has: the first ones are kept,
/// shadow-casting directional lights first (the sun keeps its shadow map). More: every light
/// stays and shadowless point lights are added on a spiral over the scene's ground, so the
/// shadow passes are the same as the original scene's.
///
/// The added lights hover about their spacing above the ground and reach twice their spacing:
/// each point of the ground is lit by a handful of them whatever the count (the case clustered
/// shading is for), and together they keep about the brightness of one lamp.
pub fn set_light_count(scene: &mut LoadedScene, count: usize) {
    restore_lights(scene);
    let world = &mut scene.scene.world;
    let mut lights: Vec<_> = world.query::<&Light>().iter().map(|(e, l)| (e, *l)).collect();
    let rank = |l: &Light| (!l.casts_shadows, l.kind != LightKind::Directional);
    lights.sort_by_key(|(_, l)| rank(l));
    for (entity, light) in lights.iter().skip(count) {
        let _ = world.remove_one::<Light>(*entity);
        let _ = world.insert_one(*entity, HiddenLight(*light));
    }
    let added = count.saturating_sub(lights.len());
    if added == 0 {
        scene.update(0.0);
        return;
    }
    scene.update(0.0);
    let bounds = scene.frame(1.0).bounds();
    let (lo, hi) = if bounds.is_empty() { (Vec3::splat(-1.0), Vec3::ONE) } else { (bounds.min, bounds.max) };
    let center = (lo + hi) * 0.5;
    let half = (hi - lo) * 0.5 * 0.9;
    let area = (4.0 * half.x * half.z).max(1.0);
    let spacing = (area / added as f32).sqrt();
    let lift = spacing.min(((hi.y - lo.y) * 0.5).max(0.5));
    let range = 2.0 * spacing.max(lift);
    let intensity = 3.0 * (4.0 / added as f32).min(1.0);
    for i in 0..added {
        // Vogel's spiral: even coverage at any count, no two lights in the same place.
        let r = ((i as f32 + 0.5) / added as f32).sqrt();
        let theta = i as f32 * 2.399_963;
        let at =
            Vec3::new(center.x + half.x * r * theta.cos(), lo.y + lift, center.z + half.z * r * theta.sin());
        let hue = i as f32 / added as f32;
        let color = Vec3::new(
            0.6 + 0.4 * (hue * std::f32::consts::TAU).cos(),
            0.6 + 0.4 * ((hue + 1.0 / 3.0) * std::f32::consts::TAU).cos(),
            0.6 + 0.4 * ((hue + 2.0 / 3.0) * std::f32::consts::TAU).cos(),
        );
        let light = Light {
            kind: LightKind::Point,
            color,
            intensity,
            range,
            casts_shadows: false,
            ..Light::default()
        };
        let entity = scene.scene.spawn_light(light, Transform::from_translation(at));
        let _ = scene.scene.world.insert_one(entity, AddedLight);
    }
    scene.update(0.0);
}
