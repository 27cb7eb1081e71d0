//! The TRS animation system: moves, spins and scales every [`Transform`] with a
//! [`TrsAnimation`] by its rates times the frame time.

use super::components::{Transform, TrsAnimation};
use super::Scene;
use glam::Quat;
use hecs::World;
use rayon::prelude::*;

/// Entities per rayon task (see `propagate::BATCH`).
const BATCH: u32 = 4096;

impl Scene {
    /// Advances every [`TrsAnimation`] by `dt` seconds (see [`animate_world`]).
    pub fn animate(&mut self, dt: f32) {
        animate_world(&self.world, dt);
    }
}

/// Advances every [`TrsAnimation`] by `dt` seconds, in parallel on the current rayon pool.
///
/// Reads `TrsAnimation` and writes `Transform` only, so it can run beside systems that touch
/// neither (hecs checks the borrows at run time). A non-finite `dt` does nothing, and each of
/// the three steps is skipped for an entity when it (or its result) is not finite, so one bad
/// rate never poisons a transform.
pub fn animate_world(world: &World, dt: f32) {
    if !dt.is_finite() {
        return;
    }
    let mut query = world.query::<(&mut Transform, &TrsAnimation)>();
    let batches: Vec<_> = query.iter_batched(BATCH).collect();
    batches.into_par_iter().for_each(|batch| {
        for (_, (transform, animation)) in batch {
            step(transform, animation, dt);
        }
    });
}

/// One animation step of one transform.
pub fn step(transform: &mut Transform, animation: &TrsAnimation, dt: f32) {
    let translation = transform.translation + animation.translation_rate * dt;
    if translation.is_finite() {
        transform.translation = translation;
    }
    let angle = animation.rotation_rate * dt;
    if angle.is_finite() && angle != glam::Vec3::ZERO {
        // Renormalising every step keeps rounding from drifting |q| away from 1 over millions
        // of frames (and repairs a rotation that was set slightly off unit).
        let rotation = (transform.rotation * Quat::from_scaled_axis(angle)).normalize();
        if rotation.is_finite() {
            transform.rotation = rotation;
        }
    }
    let scale = transform.scale + animation.scale_rate * dt;
    if scale.is_finite() {
        transform.scale = scale;
    }
}
