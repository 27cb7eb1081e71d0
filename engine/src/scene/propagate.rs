//! Transform propagation: [`WorldTransform`] for every entity with a [`Transform`], parents
//! before children, and [`WorldBounds`] for every entity with a [`Render`].
//!
//! Each propagation rebuilds the hierarchy as flat arrays (no cache to invalidate: commands,
//! scene loading and scripts may all insert `Parent` directly): a sequential copy of each
//! entity's transform and parent, an O(n) depth walk and a counting sort by depth. Then one
//! depth level at a time is computed, each level in parallel (a level only reads the finished
//! level above; local matrices are built there too), and the results are written back in
//! parallel over hecs archetype batches, with the bounds and the [`Degenerate`] check. All of
//! it runs on the current rayon pool, so [`Scene::propagate_transforms_in`] (or
//! `pool.install`) picks the thread count.

use super::components::{Degenerate, Name, Parent, Render, Transform, WorldBounds, WorldTransform};
use super::Scene;
use crate::frame::SceneAssets;
use crate::math::Aabb;
use glam::{Mat3, Mat4};
use hecs::{Entity, World};
use rayon::prelude::*;

/// No node (a root's parent).
const NONE: u32 = u32::MAX;
/// Entities per hecs batch handed to one rayon task: large enough that the task overhead
/// (about a microsecond) vanishes next to the matrix work, small enough to split 100k entities
/// over many threads.
const BATCH: u32 = 4096;
/// The same bound for plain slices.
const MIN_LEN: usize = 2048;

/// What one propagation did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PropagationReport {
    /// Entities whose world transform was computed.
    pub updated: usize,
    /// Number of depth levels (roots are level 0; 0 for an empty scene).
    pub levels: usize,
    /// Entities flagged [`Degenerate`] by this propagation (each is warned about once).
    pub newly_degenerate: Vec<Entity>,
    /// Entities whose [`Degenerate`] flag this propagation cleared.
    pub recovered: Vec<Entity>,
    /// Parent loops found (only possible by inserting `Parent` directly); each was cut at one
    /// entity, which was treated as a root.
    pub cycles_broken: usize,
}

impl Scene {
    /// Computes every [`WorldTransform`] and [`WorldBounds`] on the current rayon pool, adding
    /// the components where missing, and flags or clears [`Degenerate`].
    ///
    /// The flat arrays are kept per calling thread for the next call (about 100 bytes per
    /// entity of the largest scene propagated on that thread).
    pub fn propagate_transforms(&mut self) -> PropagationReport {
        insert_missing_outputs(&mut self.world);
        let (mut report, flips) = propagate_world(&self.world, &self.assets);
        apply_degenerate_flags(&mut self.world, flips, &mut report);
        report
    }

    /// [`Scene::propagate_transforms`] on `pool` (for measuring how it scales with threads).
    pub fn propagate_transforms_in(&mut self, pool: &rayon::ThreadPool) -> PropagationReport {
        pool.install(|| self.propagate_transforms())
    }
}

/// Whether the renderer can use `m` as an object-to-world matrix: finite, with a normal matrix
/// (the cofactor, see `DrawItem::normal_matrix`) that is finite, and a determinant that is
/// exactly zero (a legal zero scale) or within `f32`'s normal range.
///
/// The determinant is taken in `f64` so that uniform scales like 1e-20 (det 1e-60, which `f32`
/// rounds to 0) and 1e20 (det 1e60, `f32` infinity) are caught instead of becoming a silent
/// zero or infinite normal matrix.
pub fn world_matrix_is_usable(m: &Mat4) -> bool {
    if !m.is_finite() {
        return false;
    }
    let m3 = Mat3::from_mat4(*m);
    let cofactor_finite = m3.y_axis.cross(m3.z_axis).is_finite()
        && m3.z_axis.cross(m3.x_axis).is_finite()
        && m3.x_axis.cross(m3.y_axis).is_finite();
    let det = m3.as_dmat3().determinant().abs();
    cofactor_finite && det <= f32::MAX as f64 && (det == 0.0 || det >= f32::MIN_POSITIVE as f64)
}

/// One entity with a transform, as gathered from the world.
#[derive(Clone, Copy)]
struct Node {
    local: Transform,
    entity: Entity,
    parent: Option<Entity>,
}

/// The hierarchy flattened and sorted by depth. Kept between propagations (per thread, see
/// [`SCRATCH`]) so a frame reuses last frame's arrays instead of faulting in and zeroing
/// megabytes of fresh memory.
#[derive(Default)]
struct Levels {
    /// Entities with a transform, in query order.
    nodes: Vec<Node>,
    /// Entity id -> index into `nodes` (the generation is checked against `nodes`).
    slot: Vec<u32>,
    /// Node index -> parent node index, or [`NONE`].
    parent: Vec<u32>,
    /// Node index -> depth (roots 0).
    depth: Vec<u32>,
    /// Node indices sorted by depth (stable, so a level keeps query order).
    order: Vec<u32>,
    /// Node index -> position in `order`.
    pos_of: Vec<u32>,
    /// Where each level starts in `order`, plus the end.
    level_starts: Vec<usize>,
    /// World matrices, one vector per level, in `order`.
    worlds: Vec<Vec<Mat4>>,
    /// Walk stack of the depth computation.
    path: Vec<usize>,
    cycles_broken: usize,
}

thread_local! {
    /// The calling thread's propagation arrays; a nested propagation on the same thread (none
    /// in the engine) falls back to fresh ones.
    static SCRATCH: std::cell::RefCell<Levels> = std::cell::RefCell::default();
}

impl Levels {
    fn node_of(&self, entity: Entity) -> Option<usize> {
        let i = *self.slot.get(entity.id() as usize)? as usize;
        (self.nodes.get(i)?.entity == entity).then_some(i)
    }

    /// The world matrix of node `node`.
    fn world(&self, node: usize) -> Mat4 {
        let pos = self.pos_of[node] as usize;
        let level = self.depth[node] as usize;
        self.worlds[level][pos - self.level_starts[level]]
    }

    fn gather(&mut self, world: &World) {
        // Sequential: a plain copy of 64 bytes per entity; the matrix work, which threads can
        // share, happens per level below.
        let mut query = world.query::<(&Transform, Option<&Parent>)>();
        self.nodes.clear();
        self.nodes.extend(query.iter().map(|(entity, (t, p))| Node {
            local: *t,
            entity,
            parent: p.map(|p| p.0),
        }));
        let nodes = &self.nodes;
        let n = nodes.len();

        let max_id = nodes.iter().map(|n| n.entity.id() as usize).max().map_or(0, |m| m + 1);
        self.slot.clear();
        self.slot.resize(max_id, NONE);
        for (i, node) in nodes.iter().enumerate() {
            self.slot[node.entity.id() as usize] = i as u32;
        }
        let slot = &self.slot;
        let lookup = |e: Entity| -> u32 {
            match slot.get(e.id() as usize) {
                Some(&i) if i != NONE && nodes[i as usize].entity == e => i,
                // Despawned, or without a Transform: the child is a root.
                _ => NONE,
            }
        };
        self.parent.clear();
        self.parent
            .par_extend(nodes.par_iter().with_min_len(MIN_LEN).map(|node| node.parent.map_or(NONE, lookup)));
        self.compute_depths();

        // Counting sort by depth.
        let depth = &self.depth;
        let levels = depth.iter().copied().max().map_or(0, |d| d as usize + 1);
        self.level_starts.clear();
        self.level_starts.resize(levels + 1, 0);
        for &d in depth {
            self.level_starts[d as usize + 1] += 1;
        }
        for l in 0..levels {
            self.level_starts[l + 1] += self.level_starts[l];
        }
        let mut cursor = self.level_starts.clone();
        self.order.clear();
        self.order.resize(n, 0);
        self.pos_of.clear();
        self.pos_of.resize(n, 0);
        for (i, &d) in depth.iter().enumerate() {
            let pos = cursor[d as usize];
            cursor[d as usize] += 1;
            self.order[pos] = i as u32;
            self.pos_of[i] = pos as u32;
        }
    }

    /// Depth by walking up to the first ancestor of known depth, then assigning on the way
    /// back: every node is visited a bounded number of times, so this is O(n) for any shape.
    fn compute_depths(&mut self) {
        const UNKNOWN: u32 = u32::MAX;
        const VISITING: u32 = u32::MAX - 1;
        let (depth, parent, path) = (&mut self.depth, &mut self.parent, &mut self.path);
        depth.clear();
        depth.resize(parent.len(), UNKNOWN);
        self.cycles_broken = 0;
        for start in 0..parent.len() {
            if depth[start] != UNKNOWN {
                continue;
            }
            let mut at = start;
            loop {
                depth[at] = VISITING;
                path.push(at);
                let p = parent[at];
                if p == NONE {
                    break;
                }
                match depth[p as usize] {
                    VISITING => {
                        // A loop through `at`: cut it here rather than spin forever.
                        parent[at] = NONE;
                        self.cycles_broken += 1;
                        break;
                    }
                    UNKNOWN => at = p as usize,
                    _ => break,
                }
            }
            while let Some(node) = path.pop() {
                let p = parent[node];
                depth[node] = if p == NONE { 0 } else { depth[p as usize] + 1 };
            }
        }
    }

    /// Fills `worlds`, one level at a time; a level only reads the finished one above it.
    fn compute_worlds(&mut self) {
        let levels = self.level_starts.len().saturating_sub(1);
        self.worlds.resize_with(levels, Vec::new);
        for level in 0..levels {
            let (start, end) = (self.level_starts[level], self.level_starts[level + 1]);
            let (done, rest) = self.worlds.split_at_mut(level);
            let out = &mut rest[0];
            out.clear();
            let above = done.last().map_or(&[][..], |v| v.as_slice());
            let above_start = if level == 0 { 0 } else { self.level_starts[level - 1] };
            let (order, nodes, parent, pos_of) = (&self.order, &self.nodes, &self.parent, &self.pos_of);
            // An indexed parallel iterator writes straight into the vector's spare capacity.
            out.par_extend((start..end).into_par_iter().with_min_len(MIN_LEN).map(|pos| {
                let node = order[pos] as usize;
                let local = nodes[node].local.matrix();
                match parent[node] {
                    NONE => local,
                    p => above[pos_of[p as usize] as usize - above_start] * local,
                }
            }));
        }
        // Drop levels deeper than this frame's hierarchy so their memory goes back.
        self.worlds.truncate(levels);
    }
}

/// Adds `WorldTransform` to every entity with a `Transform` and `WorldBounds` to every entity
/// with a `Render` that lacks them, so propagation can write them in place (a structural change
/// has to happen outside the parallel part, and is free when nothing is missing).
fn insert_missing_outputs(world: &mut World) {
    let missing: Vec<Entity> = world
        .query::<()>()
        .with::<&Transform>()
        .without::<&WorldTransform>()
        .iter()
        .map(|(e, _)| e)
        .collect();
    for e in missing {
        let _ = world.insert_one(e, WorldTransform::default());
    }
    let missing: Vec<Entity> =
        world.query::<()>().with::<&Render>().without::<&WorldBounds>().iter().map(|(e, _)| e).collect();
    for e in missing {
        let _ = world.insert_one(e, WorldBounds(Aabb::EMPTY));
    }
}

/// Computes the world transforms and bounds and writes them into the components; returns the
/// entities whose [`Degenerate`] flag must flip (`true`: now degenerate), which needs `&mut`.
fn propagate_world(world: &World, assets: &SceneAssets) -> (PropagationReport, Vec<(Entity, bool)>) {
    SCRATCH.with(|scratch| match scratch.try_borrow_mut() {
        Ok(mut levels) => propagate_with(world, assets, &mut levels),
        Err(_) => propagate_with(world, assets, &mut Levels::default()),
    })
}

fn propagate_with(
    world: &World,
    assets: &SceneAssets,
    levels: &mut Levels,
) -> (PropagationReport, Vec<(Entity, bool)>) {
    levels.gather(world);
    levels.compute_worlds();
    let levels = &*levels;

    let mut query = world
        .query::<(&mut WorldTransform, Option<&mut WorldBounds>, Option<&Render>, Option<&Degenerate>)>()
        .with::<&Transform>();
    let batches: Vec<_> = query.iter_batched(BATCH).collect();
    let flips: Vec<(Entity, bool)> = batches
        .into_par_iter()
        .flat_map_iter(|batch| {
            batch.filter_map(|(entity, (world_transform, bounds, render, flagged))| {
                let m = levels.world(levels.node_of(entity)?);
                world_transform.0 = m;
                let usable = world_matrix_is_usable(&m);
                if let (Some(bounds), Some(render)) = (bounds, render) {
                    let model = assets.models.get(render.model.0 as usize);
                    bounds.0 = match model {
                        // Picking and culling read the bounds: an unusable matrix must not
                        // leave NaN or infinity there.
                        Some(model) if usable => model.aabb.transformed(&m),
                        _ => Aabb::EMPTY,
                    };
                }
                (usable == flagged.is_some()).then_some((entity, !usable))
            })
        })
        .collect();
    let report = PropagationReport {
        updated: levels.nodes.len(),
        levels: levels.worlds.len(),
        cycles_broken: levels.cycles_broken,
        ..PropagationReport::default()
    };
    (report, flips)
}

/// Sets or clears [`Degenerate`], warning once per entity as it becomes degenerate.
fn apply_degenerate_flags(world: &mut World, flips: Vec<(Entity, bool)>, report: &mut PropagationReport) {
    if report.cycles_broken > 0 {
        tracing::warn!(
            count = report.cycles_broken,
            "parent loops in the hierarchy; cut and treated as roots"
        );
    }
    for (entity, degenerate) in flips {
        if degenerate {
            let name = world.get::<&Name>(entity).map(|n| n.0.clone()).unwrap_or_default();
            tracing::warn!(
                ?entity,
                name,
                "world transform is not finite or its determinant leaves f32 range; not drawn"
            );
            let _ = world.insert_one(entity, Degenerate);
            report.newly_degenerate.push(entity);
        } else {
            let _ = world.remove_one::<Degenerate>(entity);
            report.recovered.push(entity);
        }
    }
}
