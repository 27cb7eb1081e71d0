//! The inspector's edits of a multiple selection: the fields the user changed on the active
//! entity are carried over to every other selected entity, field by field (one axis of a
//! position, one light's intensity), so what differs between them and was not touched stays.

use crate::document::EntityState;
use glam::Vec3;

/// Sets in `other` what differs between `before` and `after` (the active entity's edit): a
/// component removed goes, one added is added where missing, and a changed field of a
/// component both have is copied.
pub(crate) fn carry_over(before: &EntityState, after: &EntityState, other: &mut EntityState) {
    component(&before.transform, &after.transform, &mut other.transform, |b, a, o| {
        vec3(b.translation, a.translation, &mut o.translation);
        field(b.rotation, a.rotation, &mut o.rotation);
        vec3(b.scale, a.scale, &mut o.scale);
    });
    component(&before.animation, &after.animation, &mut other.animation, |b, a, o| {
        vec3(b.translation_rate, a.translation_rate, &mut o.translation_rate);
        vec3(b.rotation_rate, a.rotation_rate, &mut o.rotation_rate);
        vec3(b.scale_rate, a.scale_rate, &mut o.scale_rate);
    });
    component(&before.render, &after.render, &mut other.render, |b, a, o| {
        field(b.model, a.model, &mut o.model);
        field(b.material_override, a.material_override, &mut o.material_override);
        field(b.visible, a.visible, &mut o.visible);
        field(b.casts_shadows, a.casts_shadows, &mut o.casts_shadows);
        field(b.receives_shadows, a.receives_shadows, &mut o.receives_shadows);
    });
    component(&before.light, &after.light, &mut other.light, |b, a, o| {
        field(b.kind, a.kind, &mut o.kind);
        // A colour is one pick, not three numbers.
        field(b.color, a.color, &mut o.color);
        field(b.intensity, a.intensity, &mut o.intensity);
        field(b.range, a.range, &mut o.range);
        field(b.inner_cone, a.inner_cone, &mut o.inner_cone);
        field(b.outer_cone, a.outer_cone, &mut o.outer_cone);
        field(b.casts_shadows, a.casts_shadows, &mut o.casts_shadows);
        let (b, a, o) = (&b.shadow, &a.shadow, &mut o.shadow);
        field(b.resolution, a.resolution, &mut o.resolution);
        field(b.constant_bias, a.constant_bias, &mut o.constant_bias);
        field(b.slope_bias, a.slope_bias, &mut o.slope_bias);
        field(b.normal_offset, a.normal_offset, &mut o.normal_offset);
        field(b.filter, a.filter, &mut o.filter);
        field(b.cull_front_faces, a.cull_front_faces, &mut o.cull_front_faces);
        field(b.source_size, a.source_size, &mut o.source_size);
    });
    component(&before.camera, &after.camera, &mut other.camera, |b, a, o| {
        field(b.fov_y, a.fov_y, &mut o.fov_y);
        field(b.near, a.near, &mut o.near);
        field(b.active, a.active, &mut o.active);
    });
    let script_path = |s: &Option<coal_lua::Script>| s.as_ref().map(|s| s.path().to_path_buf());
    if script_path(&before.script) != script_path(&after.script) {
        other.script = after.script.clone();
    }
}

/// Carries over one component: removed, added, or its changed fields through `fields`.
fn component<T: Clone>(
    before: &Option<T>,
    after: &Option<T>,
    other: &mut Option<T>,
    fields: impl FnOnce(&T, &T, &mut T),
) {
    match (before, after, other.as_mut()) {
        (Some(_), None, _) => *other = None,
        (None, Some(a), None) => *other = Some(a.clone()),
        (Some(b), Some(a), Some(o)) => fields(b, a, o),
        _ => {}
    }
}

fn field<T: PartialEq + Copy>(before: T, after: T, other: &mut T) {
    if before != after {
        *other = after;
    }
}

fn vec3(before: Vec3, after: Vec3, other: &mut Vec3) {
    field(before.x, after.x, &mut other.x);
    field(before.y, after.y, &mut other.y);
    field(before.z, after.z, &mut other.z);
}

#[cfg(test)]
mod tests {
    use super::*;
    use coal_engine::scene::{Light, Render, Transform};
    use glam::Vec3;

    fn lamp(x: f32, intensity: f32) -> EntityState {
        EntityState {
            transform: Some(Transform::from_translation(Vec3::new(x, 1.0, 2.0))),
            light: Some(Light { intensity, range: 5.0 + x, ..Light::default() }),
            ..EntityState::default()
        }
    }

    #[test]
    fn only_the_touched_fields_carry_over() {
        let before = lamp(0.0, 3.0);
        let mut after = before.clone();
        after.light.as_mut().unwrap().intensity = 7.0;
        after.transform.as_mut().unwrap().translation.y = 4.0;
        let mut other = lamp(9.0, 1.0);
        carry_over(&before, &after, &mut other);
        let (t, l) = (other.transform.unwrap(), other.light.unwrap());
        assert_eq!(t.translation, Vec3::new(9.0, 4.0, 2.0), "y set, x kept");
        assert_eq!((l.intensity, l.range), (7.0, 14.0), "intensity set, range kept");
    }

    #[test]
    fn components_added_and_removed_carry_over_and_missing_ones_stay_missing() {
        let before = lamp(0.0, 3.0);
        let mut after = before.clone();
        after.light = None;
        after.render = Some(Render::new(coal_engine::frame::ModelId(2)));
        let mut other = lamp(1.0, 1.0);
        carry_over(&before, &after, &mut other);
        assert!(other.light.is_none());
        assert_eq!(other.render.unwrap().model.0, 2);
        // An entity without a transform does not get one from a moved one.
        let mut after = before.clone();
        after.transform.as_mut().unwrap().translation.x = 3.0;
        let mut bare = EntityState::default();
        carry_over(&before, &after, &mut bare);
        assert!(bare.transform.is_none());
    }
}
