//! What an undo step is called, from the entity's state before and after it: "Move Crate",
//! "Intensity of Warm lamp", "Rename Box to Crate". And when two states are the same to the
//! eye: a drag that ends where it started (within float round-off) is no step at all.

use crate::document::EntityState;
use glam::{Quat, Vec3};

/// The step's name for an edit of one entity called `name` from `before` to `after`; `None`
/// when no single thing changed that has a name (the caller's label is used then).
pub(crate) fn step_name(name: &str, before: &EntityState, after: &EntityState) -> Option<String> {
    let mut changes = Vec::new();
    if before.name != after.name {
        let new = after.name.as_deref().unwrap_or("(no name)");
        changes.push(format!("Rename {name} to {new}"));
    }
    if before.parent != after.parent {
        // A reparent sets the local transform that keeps the world one: part of the same act.
        return Some(format!("Reparent {name}"));
    }
    if let (Some(a), Some(b)) = (&before.transform, &after.transform) {
        let moved = !vec_close(a.translation, b.translation);
        let turned = !quat_close(a.rotation, b.rotation);
        let scaled = !vec_close(a.scale, b.scale);
        match (moved, turned, scaled) {
            (false, false, false) => {}
            (true, false, false) => changes.push(format!("Move {name}")),
            (false, true, false) => changes.push(format!("Rotate {name}")),
            (false, false, true) => changes.push(format!("Scale {name}")),
            _ => changes.push(format!("Transform {name}")),
        }
    }
    let fields = component_fields(before, after);
    match fields.as_slice() {
        [] => {}
        [field] => changes.push(format!("{field} of {name}")),
        _ => changes.push(format!("Edit {name}")),
    }
    match changes.len() {
        1 => changes.pop(),
        0 => None,
        _ => Some(format!("Edit {name}")),
    }
}

/// The names of the component fields that differ (components present in both states).
fn component_fields(before: &EntityState, after: &EntityState) -> Vec<&'static str> {
    let mut fields = Vec::new();
    let mut field = |differs: bool, label: &'static str| {
        if differs {
            fields.push(label);
        }
    };
    if let (Some(a), Some(b)) = (&before.light, &after.light) {
        field(a.kind != b.kind, "Light type");
        field(!vec_close(a.color, b.color), "Colour");
        field(!close(a.intensity, b.intensity), "Intensity");
        field(!close(a.range, b.range), "Range");
        field(!close(a.inner_cone, b.inner_cone) || !close(a.outer_cone, b.outer_cone), "Cone");
        field(a.casts_shadows != b.casts_shadows, "Shadows");
        field(a.shadow != b.shadow, "Shadow settings");
    }
    if let (Some(a), Some(b)) = (&before.render, &after.render) {
        field(a.model != b.model, "Model");
        field(a.material_override != b.material_override, "Material");
        field(a.visible != b.visible, "Visibility");
        field(a.casts_shadows != b.casts_shadows, "Casts shadows");
        field(a.receives_shadows != b.receives_shadows, "Receives shadows");
    }
    if let (Some(a), Some(b)) = (&before.camera, &after.camera) {
        field(!close(a.fov_y, b.fov_y), "Field of view");
        field(!close(a.near, b.near), "Near plane");
        field(a.active != b.active, "Active camera");
    }
    if let (Some(a), Some(b)) = (&before.animation, &after.animation) {
        let same = vec_close(a.translation_rate, b.translation_rate)
            && vec_close(a.rotation_rate, b.rotation_rate)
            && vec_close(a.scale_rate, b.scale_rate);
        field(!same, "Animation");
    }
    if let (Some(a), Some(b)) = (&before.script, &after.script) {
        field(a.path() != b.path(), "Script");
    }
    fields
}

/// Whether two states differ by no more than float round-off (a colour through HSV and back, a
/// matrix decomposed and composed): what the user sees as no change.
pub(crate) fn same_to_the_eye(a: &EntityState, b: &EntityState) -> bool {
    let components_present = |s: &EntityState| {
        [
            s.transform.is_some(),
            s.animation.is_some(),
            s.render.is_some(),
            s.light.is_some(),
            s.camera.is_some(),
            s.script.is_some(),
        ]
    };
    let transforms = match (&a.transform, &b.transform) {
        (Some(x), Some(y)) => {
            vec_close(x.translation, y.translation)
                && quat_close(x.rotation, y.rotation)
                && vec_close(x.scale, y.scale)
        }
        (x, y) => x.is_none() && y.is_none(),
    };
    a.name == b.name
        && a.parent == b.parent
        && components_present(a) == components_present(b)
        && transforms
        && component_fields(a, b).is_empty()
}

/// Equal within round-off: a millionth, relative to the larger magnitude (absolute below 1).
fn close(a: f32, b: f32) -> bool {
    a == b || (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1.0)
}

fn vec_close(a: Vec3, b: Vec3) -> bool {
    close(a.x, b.x) && close(a.y, b.y) && close(a.z, b.z)
}

/// The same rotation (q and -q are one rotation).
fn quat_close(a: Quat, b: Quat) -> bool {
    let d = a.dot(b).abs();
    d.is_finite() && d >= 1.0 - 1e-6 || a == b
}

#[cfg(test)]
mod tests {
    use super::*;
    use coal_engine::scene::{Light, Transform};

    fn lamp() -> EntityState {
        EntityState {
            name: Some("Warm lamp".into()),
            transform: Some(Transform::IDENTITY),
            light: Some(Light { intensity: 3.0, ..Light::default() }),
            ..EntityState::default()
        }
    }

    #[test]
    fn a_step_is_named_after_the_one_thing_that_changed() {
        let before = lamp();
        let mut after = before.clone();
        after.light.as_mut().unwrap().intensity = 15.0;
        assert_eq!(step_name("Warm lamp", &before, &after).as_deref(), Some("Intensity of Warm lamp"));
        let mut moved = before.clone();
        moved.transform.as_mut().unwrap().translation.x = 1.0;
        assert_eq!(step_name("Warm lamp", &before, &moved).as_deref(), Some("Move Warm lamp"));
        let mut renamed = before.clone();
        renamed.name = Some("Hot lamp".into());
        assert_eq!(
            step_name("Warm lamp", &before, &renamed).as_deref(),
            Some("Rename Warm lamp to Hot lamp")
        );
        let mut both = moved.clone();
        both.light.as_mut().unwrap().intensity = 15.0;
        assert_eq!(step_name("Warm lamp", &before, &both).as_deref(), Some("Edit Warm lamp"));
        assert_eq!(step_name("Warm lamp", &before, &before), None);
    }

    #[test]
    fn round_off_is_no_change_but_a_real_nudge_is() {
        let before = lamp();
        let mut drift = before.clone();
        let l = drift.light.as_mut().unwrap();
        l.color *= 1.0 + 1e-7;
        drift.transform.as_mut().unwrap().rotation = -Quat::IDENTITY;
        assert!(same_to_the_eye(&before, &drift));
        let mut nudged = before.clone();
        nudged.light.as_mut().unwrap().color *= 0.99;
        assert!(!same_to_the_eye(&before, &nudged));
        let mut removed = before.clone();
        removed.light = None;
        assert!(!same_to_the_eye(&before, &removed));
    }
}
