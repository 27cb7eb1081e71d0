//! Measuring transform propagation: time per thread count and memory per entity.

use super::components::{Parent, Render, Transform, WorldBounds, WorldTransform};
use super::Scene;
use crate::frame::{MaterialAsset, MaterialId, MeshId, ModelSource};
use crate::math::Aabb;
use crate::mesh::MeshData;
use glam::{Quat, Vec3};
use std::fmt;
use std::time::Instant;

/// Timed propagations per thread count by default (after warm-up runs).
pub const DEFAULT_RUNS: usize = 9;
/// Untimed runs first, so page faults and the pool's thread start-up stay out of the figures.
const WARM_UP: usize = 2;

/// Propagation timings for one scene at several thread counts.
#[derive(Clone, Debug, PartialEq)]
pub struct TransformBench {
    /// Entities in the scene.
    pub entities: usize,
    /// Hierarchy depth (levels per chain).
    pub depth: usize,
    /// Timed propagations per thread count.
    pub runs: usize,
    /// Resident memory added by building the scene, per entity; `None` where the platform
    /// does not report it (see [`bench_transforms`]).
    pub bytes_per_entity: Option<f64>,
    /// One row per thread count, in the order asked for.
    pub rows: Vec<BenchRow>,
}

/// One thread count's timing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchRow {
    /// Threads in the rayon pool.
    pub threads: usize,
    /// Median wall time of one propagation, milliseconds.
    pub ms: f64,
    /// Min, median and max of the propagation's wall time, milliseconds.
    pub spread: crate::bench_stats::Spread,
    /// The same per entity, nanoseconds.
    pub ns_per_entity: f64,
    /// The 1-thread time divided by this one (`None` without a 1-thread row).
    pub speedup: Option<f64>,
}

/// Builds a scene of `entities` rendered entities in chains of `depth` (each chain a root and
/// `depth - 1` descendants, every entity with `Transform`, `WorldTransform`, `WorldBounds`,
/// `Render` of one shared cube, and `Parent` except the roots), then times
/// [`Scene::propagate_transforms`] inside a rayon pool of each size in `threads`.
///
/// `bytes_per_entity` is the growth of the process's resident set (Linux `VmRSS`) while the
/// entities are spawned, divided by their count: component storage, hecs's entity table and
/// archetype slack (the two archetypes are reserved at their exact size first), but not the
/// shared cube or propagation's temporary arrays (freed after each run). Other threads
/// allocating at the same time would inflate it, so run it alone.
pub fn bench_transforms(entities: usize, depth: usize, threads: &[usize], runs: usize) -> TransformBench {
    let runs = runs.max(1);
    let depth = depth.max(1);
    let mut scene = Scene::default();
    scene.assets.meshes.push(MeshData::cuboid(Vec3::splat(0.5)).into());
    scene.assets.materials.push(MaterialAsset::default());
    let cube = scene.assets.add_model("cube", vec![(MeshId(0), MaterialId(0))], ModelSource::Cube);

    let before = resident_bytes();
    let roots = entities.div_ceil(depth);
    scene.world.reserve::<(Transform, WorldTransform, WorldBounds, Render)>(roots as u32);
    scene
        .world
        .reserve::<(Transform, WorldTransform, WorldBounds, Render, Parent)>((entities - roots) as u32);
    let mut previous = None;
    for i in 0..entities {
        let level = i % depth;
        // Small offsets and turns per level, so every product is a real rotation.
        let transform = Transform {
            translation: Vec3::new(1.0, 0.1 * level as f32, (i / depth) as f32 * 0.01),
            rotation: Quat::from_rotation_y(0.1 + 0.01 * level as f32),
            scale: Vec3::splat(0.95),
        };
        let components = (transform, WorldTransform::default(), WorldBounds(Aabb::EMPTY), Render::new(cube));
        let e = match previous.filter(|_| level != 0) {
            Some(parent) => {
                scene.world.spawn((components.0, components.1, components.2, components.3, Parent(parent)))
            }
            None => scene.world.spawn(components),
        };
        previous = Some(e);
    }
    let after = resident_bytes();
    let bytes_per_entity = match (before, after) {
        (Some(b), Some(a)) if entities > 0 => Some(a.saturating_sub(b) as f64 / entities as f64),
        _ => None,
    };

    let mut pools = Vec::new();
    for &t in threads {
        match rayon::ThreadPoolBuilder::new().num_threads(t.max(1)).build() {
            Ok(pool) => pools.push((t.max(1), pool)),
            Err(error) => tracing::warn!(threads = t, %error, "cannot build a rayon pool; row skipped"),
        }
    }
    for (_, pool) in &pools {
        for _ in 0..WARM_UP {
            scene.propagate_transforms_in(pool);
        }
    }
    // The thread counts take turns run by run, so a noisy moment of the machine hits all alike.
    let mut times: Vec<Vec<f64>> = vec![Vec::with_capacity(runs); pools.len()];
    for _ in 0..runs {
        for ((_, pool), out) in pools.iter().zip(&mut times) {
            let start = Instant::now();
            scene.propagate_transforms_in(pool);
            out.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    let mut rows: Vec<BenchRow> = Vec::new();
    for ((threads, _), times) in pools.iter().zip(&times) {
        let spread = crate::bench_stats::Spread::of(times);
        rows.push(BenchRow {
            threads: *threads,
            ms: spread.median,
            spread,
            ns_per_entity: spread.median * 1e6 / entities.max(1) as f64,
            speedup: None,
        });
    }
    if let Some(single) = rows.iter().find(|r| r.threads == 1).map(|r| r.ms) {
        for row in &mut rows {
            row.speedup = Some(single / row.ms);
        }
    }
    TransformBench { entities, depth, runs, bytes_per_entity, rows }
}

/// The process's resident set in bytes (Linux `/proc/self/status`), or `None` elsewhere.
fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

impl fmt::Display for TransformBench {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "transform propagation: {} entities, depth {}, {} runs per thread count, alternating; \
             ms: median (min-max)",
            self.entities, self.depth, self.runs
        )?;
        let bytes = self.bytes_per_entity.map_or_else(|| String::from("n/a"), |b| format!("{b:.0}"));
        writeln!(
            f,
            "{:>7} {:>24} {:>12} {:>14}  1 thread over this",
            "threads", "ms/prop", "ns/entity", "bytes/entity"
        )?;
        let single = self.rows.iter().find(|r| r.threads == 1).map(|r| r.spread);
        for row in &self.rows {
            let speedup = match single {
                Some(one) if row.threads != 1 => crate::bench_stats::ratio(&row.spread, &one),
                _ => String::from("-"),
            };
            writeln!(
                f,
                "{:>7} {:>24} {:>12.1} {:>14}  {speedup}",
                row.threads,
                row.spread.to_string(),
                row.ns_per_entity,
                bytes
            )?;
        }
        Ok(())
    }
}
