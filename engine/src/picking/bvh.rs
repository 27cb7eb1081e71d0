//! Per-mesh bounding volume hierarchies for exact ray/triangle picking, and their cache.

use super::slab::ray_aabb;
use super::triangle::ShearedRay;
use super::Ray;
use crate::frame::MeshId;
use crate::math::Aabb;
use crate::mesh::MeshData;
use glam::Vec3;
use std::collections::HashMap;

/// Leaves hold at most this many triangles (unless the build runs out of ways to split).
const MAX_LEAF_TRIANGLES: usize = 4;
/// Centroid bins per split; 12 is within a few percent of a full SAH sweep (Wald 2007, "On
/// fast Construction of SAH-based Bounding Volume Hierarchies").
const SAH_BINS: usize = 12;

/// The nearest triangle a ray hits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Triangle number: its indices are `mesh.indices[3 * triangle..3 * triangle + 3]`.
    pub triangle: usize,
    /// Weights of the triangle's three vertices, in index order; they sum to 1.
    pub barycentrics: Vec3,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    aabb: Aabb,
    /// Leaf: first entry in `MeshBvh::triangles`. Interior: index of the left child; the
    /// right child follows it.
    first: u32,
    /// Triangles in a leaf; 0 marks an interior node.
    count: u32,
}

/// A binned-SAH bounding volume hierarchy over one mesh's triangles.
///
/// It stores triangle numbers only, so it is used with the mesh it was built from.
/// Triangles with a non-finite vertex or exactly zero area are left out: they can never hit.
#[derive(Clone, Debug, Default)]
pub struct MeshBvh {
    nodes: Vec<Node>,
    triangles: Vec<u32>,
    /// The mesh's sizes at build time, to notice a mesh that changed under the cache.
    index_count: usize,
    vertex_count: usize,
}

#[derive(Clone, Copy)]
struct Primitive {
    aabb: Aabb,
    centroid: Vec3,
    triangle: u32,
}

fn triangle_positions(mesh: &MeshData, triangle: usize) -> Option<[Vec3; 3]> {
    let indices = mesh.indices.get(3 * triangle..3 * triangle + 3)?;
    let p = |i: u32| mesh.vertices.get(i as usize).map(|v| Vec3::from(v.position));
    Some([p(indices[0])?, p(indices[1])?, p(indices[2])?])
}

/// Half the surface area: the SAH only compares areas.
fn half_area(aabb: &Aabb) -> f32 {
    let e = aabb.extent();
    e.x * e.y + e.y * e.z + e.z * e.x
}

impl MeshBvh {
    /// Builds the hierarchy over `mesh`'s triangles.
    pub fn build(mesh: &MeshData) -> MeshBvh {
        let mut prims: Vec<Primitive> = (0..mesh.indices.len() / 3)
            .filter_map(|tri| {
                let [a, b, c] = triangle_positions(mesh, tri)?;
                let cross = (b - a).cross(c - a);
                let usable = a.is_finite() && b.is_finite() && c.is_finite() && cross != Vec3::ZERO;
                let aabb = Aabb::from_points([a, b, c]);
                usable.then_some(Primitive { aabb, centroid: aabb.center(), triangle: tri as u32 })
            })
            .collect();
        let mut bvh = MeshBvh {
            nodes: Vec::new(),
            triangles: Vec::new(),
            index_count: mesh.indices.len(),
            vertex_count: mesh.vertices.len(),
        };
        if prims.is_empty() {
            return bvh;
        }
        bvh.nodes.push(Node { aabb: Aabb::EMPTY, first: 0, count: 0 });
        // An explicit stack: a pathological mesh can't overflow the call stack.
        let mut pending = vec![(0usize, 0usize, prims.len())];
        while let Some((node, start, end)) = pending.pop() {
            let range = &mut prims[start..end];
            let aabb = range.iter().fold(Aabb::EMPTY, |acc, p| acc.union(&p.aabb));
            bvh.nodes[node].aabb = aabb;
            let split = if range.len() <= MAX_LEAF_TRIANGLES { None } else { split(range) };
            match split {
                Some(mid) => {
                    let left = bvh.nodes.len();
                    bvh.nodes[node].first = left as u32;
                    bvh.nodes.push(Node { aabb: Aabb::EMPTY, first: 0, count: 0 });
                    bvh.nodes.push(Node { aabb: Aabb::EMPTY, first: 0, count: 0 });
                    pending.push((left, start, start + mid));
                    pending.push((left + 1, start + mid, end));
                }
                None => {
                    bvh.nodes[node].first = start as u32;
                    bvh.nodes[node].count = range.len() as u32;
                }
            }
        }
        bvh.triangles = prims.iter().map(|p| p.triangle).collect();
        bvh
    }

    /// Number of triangles the hierarchy holds (degenerate ones are left out).
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Whether it was built from a mesh of `mesh`'s sizes (a cheap staleness check).
    pub fn matches(&self, mesh: &MeshData) -> bool {
        self.index_count == mesh.indices.len() && self.vertex_count == mesh.vertices.len()
    }

    /// The nearest triangle of `mesh` that `ray` hits at `t` in `[0, t_max]`.
    ///
    /// Children are visited nearest first and skipped once their entry lies beyond the best
    /// hit so far. Indices that don't fit `mesh` are skipped, never a panic.
    pub fn intersect(&self, mesh: &MeshData, ray: &Ray, t_max: f32) -> Option<TriangleHit> {
        self.intersect_where(mesh, ray, t_max, &|_| true)
    }

    /// [`MeshBvh::intersect`] counting only the hits `accept` takes (an alpha-masked surface
    /// is not there where its texture is cut away).
    pub fn intersect_where(
        &self,
        mesh: &MeshData,
        ray: &Ray,
        t_max: f32,
        accept: &dyn Fn(&TriangleHit) -> bool,
    ) -> Option<TriangleHit> {
        let root = self.nodes.first()?;
        let sheared = ShearedRay::new(ray);
        let mut best: Option<TriangleHit> = None;
        let mut t_best = t_max;
        let mut stack = Vec::with_capacity(64);
        if let Some((entry, _)) = ray_aabb(ray, &root.aabb, t_best) {
            stack.push((0usize, entry));
        }
        while let Some((index, entry)) = stack.pop() {
            if entry > t_best {
                continue;
            }
            let node = self.nodes[index];
            if node.count > 0 {
                let first = node.first as usize;
                for &triangle in &self.triangles[first..first + node.count as usize] {
                    let Some(positions) = triangle_positions(mesh, triangle as usize) else { continue };
                    if let Some((t, barycentrics)) = sheared.intersect(positions, t_best) {
                        let hit = TriangleHit { t, triangle: triangle as usize, barycentrics };
                        if accept(&hit) {
                            t_best = t;
                            best = Some(hit);
                        }
                    }
                }
                continue;
            }
            let left = node.first as usize;
            let hits = [left, left + 1]
                .map(|child| ray_aabb(ray, &self.nodes[child].aabb, t_best).map(|(t, _)| (child, t)));
            match hits {
                [Some(a), Some(b)] => {
                    // Pushed far first so the near child is popped next.
                    let (near, far) = if a.1 <= b.1 { (a, b) } else { (b, a) };
                    stack.push(far);
                    stack.push(near);
                }
                [Some(only), None] | [None, Some(only)] => stack.push(only),
                [None, None] => {}
            }
        }
        best
    }
}

/// Partitions `prims` for a binned-SAH split and returns the size of the left part, or
/// `None` for a leaf. Falls back to an object-median split when binning can't separate them
/// (coincident centroids, or every centroid in one bin), so leaves stay small.
fn split(prims: &mut [Primitive]) -> Option<usize> {
    let centroids = Aabb::from_points(prims.iter().map(|p| p.centroid));
    let extent = centroids.extent();
    let axis = extent.max_position();
    let mid = prims.len() / 2;
    let median_split = |prims: &mut [Primitive]| {
        prims.select_nth_unstable_by(mid, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
        Some(mid)
    };
    if extent[axis] <= 0.0 || !extent[axis].is_finite() {
        return median_split(prims);
    }
    let scale = SAH_BINS as f32 / extent[axis];
    let bin_of =
        |p: &Primitive| (((p.centroid[axis] - centroids.min[axis]) * scale) as usize).min(SAH_BINS - 1);
    let mut bins = [(0usize, Aabb::EMPTY); SAH_BINS];
    for p in prims.iter() {
        let bin = &mut bins[bin_of(p)];
        bin.0 += 1;
        bin.1 = bin.1.union(&p.aabb);
    }
    // Sweep from the right to get each suffix's area and count, then from the left.
    let mut right_cost = [0.0f32; SAH_BINS];
    let (mut count, mut aabb) = (0usize, Aabb::EMPTY);
    for i in (1..SAH_BINS).rev() {
        count += bins[i].0;
        aabb = aabb.union(&bins[i].1);
        right_cost[i] = count as f32 * half_area(&aabb);
    }
    let (mut count, mut aabb) = (0usize, Aabb::EMPTY);
    let mut best: Option<(usize, f32)> = None;
    for i in 1..SAH_BINS {
        count += bins[i - 1].0;
        aabb = aabb.union(&bins[i - 1].1);
        if count == 0 || count == prims.len() {
            continue;
        }
        let cost = count as f32 * half_area(&aabb) + right_cost[i];
        if best.is_none_or(|(_, c)| cost < c) {
            best = Some((i, cost));
        }
    }
    let Some((boundary, _)) = best else { return median_split(prims) };
    let mut left = 0;
    for i in 0..prims.len() {
        if bin_of(&prims[i]) < boundary {
            prims.swap(i, left);
            left += 1;
        }
    }
    Some(left)
}

/// Lazily built hierarchies, one per mesh, kept across frames.
#[derive(Clone, Debug, Default)]
pub struct BvhCache {
    bvhs: HashMap<MeshId, MeshBvh>,
}

impl BvhCache {
    /// An empty cache.
    pub fn new() -> BvhCache {
        BvhCache::default()
    }

    /// The hierarchy of mesh `id`, built on first use, and rebuilt when `mesh`'s sizes no
    /// longer match the cached one's.
    pub fn get_or_build(&mut self, id: MeshId, mesh: &MeshData) -> &MeshBvh {
        let bvh = self.bvhs.entry(id).or_insert_with(|| MeshBvh::build(mesh));
        if !bvh.matches(mesh) {
            *bvh = MeshBvh::build(mesh);
        }
        bvh
    }

    /// Drops mesh `id`'s hierarchy, for a mesh edited in place.
    pub fn invalidate(&mut self, id: MeshId) {
        self.bvhs.remove(&id);
    }

    /// Drops every hierarchy, for a new set of [`crate::frame::SceneAssets`].
    pub fn clear(&mut self) {
        self.bvhs.clear();
    }

    /// Number of hierarchies built.
    pub fn len(&self) -> usize {
        self.bvhs.len()
    }

    /// Whether no hierarchy is built yet.
    pub fn is_empty(&self) -> bool {
        self.bvhs.is_empty()
    }
}
