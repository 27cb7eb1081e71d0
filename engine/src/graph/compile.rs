//! Compiling a graph: validate, cull by walking back from the side effects, order, and compute
//! the barriers before each pass.

use super::builder::{PassDecl, PassId, PassKind, RenderGraph, ResourceDesc};
use super::error::GraphError;
use super::resources::{Access, BufferDesc, ImageDesc, ResourceId};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A synchronisation point the executor records before a pass: the resource goes from its
/// previous use to this pass's use (a layout transition and/or a memory dependency).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Barrier {
    /// The resource.
    pub resource: ResourceId,
    /// The previous access: `None` means undefined contents (first use of a transient), so the
    /// executor may transition from `VK_IMAGE_LAYOUT_UNDEFINED`; an imported resource's first use
    /// comes from the access it was imported with.
    pub from: Option<Access>,
    /// This pass's access.
    pub to: Access,
}

/// A pass that survived culling, in execution order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CompiledPass {
    /// Its declaration index.
    pub id: PassId,
    /// Its name.
    pub name: String,
    /// What it does.
    pub kind: PassKind,
    /// Resources it reads, with the access, in declaration order.
    pub reads: Vec<(ResourceId, Access)>,
    /// Resources it writes, with the access, in declaration order.
    pub writes: Vec<(ResourceId, Access)>,
    /// Barriers to record before it, redundant ones already dropped.
    pub barriers: Vec<Barrier>,
}

/// A pass that culling removed, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CulledPass {
    /// Its name.
    pub name: String,
    /// What it would have done.
    pub kind: PassKind,
    /// Why it is not needed, e.g. "nothing reads its outputs".
    pub reason: String,
}

/// A scheduled frame: what a Vulkan executor records.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CompiledGraph {
    /// Kept passes in execution order.
    pub passes: Vec<CompiledPass>,
    /// Culled passes in declaration order.
    pub culled: Vec<CulledPass>,
    /// Images used by a kept pass, plus every imported image; `true` marks imported ones.
    pub images: Vec<(ResourceId, ImageDesc, bool)>,
    /// Buffers used by a kept pass, plus every imported buffer.
    pub buffers: Vec<(ResourceId, BufferDesc)>,
    /// Each imported resource's access at the end of the frame (its initial access if no kept
    /// pass touches it), so the executor knows the layout it leaves it in.
    pub final_accesses: Vec<(ResourceId, Access)>,
    /// Every resource's name, indexed by id, for printing.
    pub(super) names: Vec<String>,
}

impl CompiledGraph {
    /// Names of the kept passes in execution order: what tests assert per scene.
    pub fn pass_names(&self) -> Vec<&str> {
        self.passes.iter().map(|p| p.name.as_str()).collect()
    }

    /// The name a resource was described with; `None` for an id from another graph.
    pub fn resource_name(&self, id: ResourceId) -> Option<&str> {
        self.names.get(id.0 as usize).map(String::as_str)
    }

    /// An imported resource's access at the end of the frame; `None` for transients.
    pub fn final_access(&self, id: ResourceId) -> Option<Access> {
        self.final_accesses.iter().find(|(r, _)| *r == id).map(|&(_, a)| a)
    }
}

impl RenderGraph {
    /// Validates the graph, culls what no side effect needs, orders the rest (declaration order
    /// among independent passes) and computes each pass's barriers.
    pub fn compile(self) -> Result<CompiledGraph, GraphError> {
        if let Some(error) = self.errors.into_iter().next() {
            return Err(error);
        }
        if !self.passes.iter().any(|p| p.side_effect) {
            return Err(GraphError::NoOutput);
        }
        let producer = |r: ResourceId, version: u32| -> Option<usize> {
            version
                .checked_sub(1)
                .and_then(|v| self.resources[r.0 as usize].producers.get(v as usize))
                .copied()
        };

        // A write keeps the previous contents (attachments load, blends), so it needs the pass that
        // produced them just as a read does.
        let needs: Vec<Vec<usize>> = (0..self.passes.len())
            .map(|p| {
                let mut deps: Vec<usize> = (self.passes[p].uses.iter())
                    .flat_map(|u| {
                        [u.read, u.write.map(|w| w.0)].into_iter().flatten().map(|v| (u.resource, v))
                    })
                    .filter_map(|(r, v)| producer(r, v))
                    .filter(|&q| q != p)
                    .collect();
                deps.sort_unstable();
                deps.dedup();
                deps
            })
            .collect();

        // Granite-style: walk back from the passes with side effects; whatever is not reached
        // has no consumer.
        let mut kept = vec![false; self.passes.len()];
        let mut stack: Vec<usize> = (0..self.passes.len()).filter(|&p| self.passes[p].side_effect).collect();
        while let Some(p) = stack.pop() {
            if !std::mem::replace(&mut kept[p], true) {
                stack.extend(needs[p].iter().copied().filter(|&q| !kept[q]));
            }
        }
        let culled = (0..self.passes.len())
            .filter(|&p| !kept[p])
            .map(|p| CulledPass {
                name: self.passes[p].name.clone(),
                kind: self.passes[p].kind.clone(),
                reason: cull_reason(&self.passes, &needs, p),
            })
            .collect();

        // Ordering edges among kept passes: producer before consumer, and a reader of a version
        // before the write that replaces it (write-after-read on the same memory).
        let mut after: Vec<Vec<usize>> = vec![Vec::new(); self.passes.len()];
        for p in (0..self.passes.len()).filter(|&p| kept[p]) {
            for &q in &needs[p] {
                after[q].push(p);
            }
            for u in &self.passes[p].uses {
                if let Some(w) = u
                    .read
                    .and_then(|v| producer(u.resource, v.saturating_add(1)))
                    .filter(|&w| w != p && kept[w])
                {
                    after[p].push(w);
                }
            }
        }
        let order = topological_order(&kept, &after).map_err(|cycle| GraphError::Cycle {
            passes: cycle.into_iter().map(|p| self.passes[p].name.clone()).collect(),
        })?;

        // Barriers from each resource's previous use; imported resources start from the access
        // they were handed in with, transients from undefined.
        let mut state: Vec<Option<(Access, bool)>> =
            self.resources.iter().map(|r| r.imported.map(|a| (a, a.is_write()))).collect();
        let mut used = vec![false; self.resources.len()];
        let passes = order
            .iter()
            .map(|&p| {
                let decl = &self.passes[p];
                let mut barriers = Vec::new();
                for u in &decl.uses {
                    let writes = u.write.is_some();
                    let slot = &mut state[u.resource.0 as usize];
                    used[u.resource.0 as usize] = true;
                    // Only a read following a read in the same layout is free: the barrier before
                    // the first reader already made the data visible to every later one.
                    let redundant = matches!(*slot, Some((a, false)) if !writes && a == u.access);
                    if !redundant {
                        barriers.push(Barrier {
                            resource: u.resource,
                            from: slot.map(|s| s.0),
                            to: u.access,
                        });
                    }
                    *slot = Some((u.access, writes));
                }
                let list = |pick: fn(&super::builder::Use) -> bool| {
                    decl.uses.iter().filter(|u| pick(u)).map(|u| (u.resource, u.access)).collect()
                };
                CompiledPass {
                    id: PassId(p as u32),
                    name: decl.name.clone(),
                    kind: decl.kind.clone(),
                    reads: list(|u| u.read.is_some()),
                    writes: list(|u| u.write.is_some()),
                    barriers,
                }
            })
            .collect();

        let mut images = Vec::new();
        let mut buffers = Vec::new();
        let mut final_accesses = Vec::new();
        for (i, r) in self.resources.iter().enumerate() {
            let id = ResourceId(i as u32);
            if let Some(initial) = r.imported {
                final_accesses.push((id, state[i].map_or(initial, |s| s.0)));
            }
            if !used[i] && r.imported.is_none() {
                continue;
            }
            match &r.desc {
                ResourceDesc::Image(desc) => images.push((id, desc.clone(), r.imported.is_some())),
                ResourceDesc::Buffer(desc) => buffers.push((id, desc.clone())),
            }
        }
        let names = self.resources.iter().map(|r| r.desc.name().to_owned()).collect();
        Ok(CompiledGraph { passes, culled, images, buffers, final_accesses, names })
    }
}

/// Why pass `p` was culled, naming its culled consumers so a propagated cull is explained.
fn cull_reason(passes: &[PassDecl], needs: &[Vec<usize>], p: usize) -> String {
    if passes[p].uses.iter().all(|u| u.write.is_none()) {
        return "it writes nothing and has no side effect".into();
    }
    let readers: Vec<&str> =
        (0..passes.len()).filter(|&q| needs[q].contains(&p)).map(|q| passes[q].name.as_str()).collect();
    if readers.is_empty() {
        "nothing reads its outputs".into()
    } else {
        format!("its outputs are read only by culled passes: {}", readers.join(", "))
    }
}

/// Kahn's algorithm over the kept passes, always taking the lowest declaration index that is
/// ready, so independent passes keep the order they were declared in. On a cycle, returns the
/// passes along one cycle, each to run before the next.
fn topological_order(kept: &[bool], after: &[Vec<usize>]) -> Result<Vec<usize>, Vec<usize>> {
    let mut indegree = vec![0usize; kept.len()];
    for &q in after.iter().flatten() {
        indegree[q] += 1;
    }
    let mut ready: BinaryHeap<Reverse<usize>> =
        (0..kept.len()).filter(|&p| kept[p] && indegree[p] == 0).map(Reverse).collect();
    let mut order = Vec::new();
    while let Some(Reverse(p)) = ready.pop() {
        order.push(p);
        for &q in &after[p] {
            indegree[q] -= 1;
            if indegree[q] == 0 {
                ready.push(Reverse(q));
            }
        }
    }
    if order.len() == kept.iter().filter(|&&k| k).count() {
        return Ok(order);
    }
    // Every unscheduled pass has an unscheduled predecessor; walking predecessors must repeat.
    let stuck = |p: usize| kept[p] && indegree[p] > 0;
    let predecessor = |q: usize| (0..kept.len()).find(|&p| stuck(p) && after[p].contains(&q));
    let mut path = vec![(0..kept.len()).find(|&p| stuck(p)).unwrap_or_default()];
    while let Some(p) = path.last().and_then(|&q| predecessor(q)) {
        if let Some(start) = path.iter().position(|&q| q == p) {
            let mut cycle = path.split_off(start);
            cycle.reverse();
            return Err(cycle);
        }
        path.push(p);
    }
    Err(path)
}
