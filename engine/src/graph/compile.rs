//! Compiling a graph: validate, cull by walking back from the side effects, order, and compute
//! the barriers before each pass.

use super::builder::{PassDecl, PassId, RenderGraph, ResourceDesc, Use};
use super::error::GraphError;
use super::kind::PassKind;
use super::resources::{Access, BufferDesc, ImageDesc, LoadOp, PassType, ResourceId, StoreOp, Subresource};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A synchronisation point the executor records before a pass: the resource goes from its
/// previous use to this pass's use (a layout transition and/or a memory dependency).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Barrier {
    /// The resource.
    pub resource: ResourceId,
    /// The previous access, which gives the layout to transition from: `None` means undefined
    /// contents (first use of a transient), so the executor may transition from
    /// `VK_IMAGE_LAYOUT_UNDEFINED`; an imported resource's first use comes from the access it
    /// was imported with.
    pub from: Option<Access>,
    /// This pass's access.
    pub to: Access,
    /// The earlier uses this one must wait for: the latest write (whose results must become
    /// visible), and, when this use writes or changes the layout, every read since that write.
    /// Empty when nothing earlier in the frame touched the resource.
    pub after: Vec<PriorUse>,
}

/// An earlier use of a resource that a barrier waits for: its access and where it ran.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PriorUse {
    /// How the resource was used.
    pub access: Access,
    /// The pass type that used it.
    pub pass_type: PassType,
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
    /// Where it runs (graphics, compute, transfer).
    pub pass_type: PassType,
    /// Resources it reads, with the access, in declaration order.
    pub reads: Vec<(ResourceId, Access)>,
    /// Resources it writes, with the access, in declaration order.
    pub writes: Vec<(ResourceId, Access)>,
    /// Barriers to record before it, redundant ones already dropped.
    pub barriers: Vec<Barrier>,
    /// Its colour and depth attachments in declaration order, with the load and store
    /// operations the graph derived for them.
    pub attachments: Vec<Attachment>,
    /// The part of the attachments it renders to, `x, y, width, height` (`None`: all of them).
    pub render_area: Option<[u32; 4]>,
}

/// One attachment of a pass and what happens to its contents at the pass's start and end.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Attachment {
    /// The image.
    pub resource: ResourceId,
    /// `ColorAttachment` or `DepthAttachment`.
    pub access: Access,
    /// What it holds when the pass begins.
    pub load: LoadOp,
    /// Whether its contents are kept when the pass ends.
    pub store: StoreOp,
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
    /// Culled passes in declaration order, then the passes the planner left out
    /// ([`RenderGraph::omit`](super::RenderGraph::omit)).
    pub culled: Vec<CulledPass>,
    /// Images used by a kept pass, plus every imported image; `true` marks imported ones.
    pub images: Vec<(ResourceId, ImageDesc, bool)>,
    /// Buffers used by a kept pass, plus every imported buffer.
    pub buffers: Vec<(ResourceId, BufferDesc)>,
    /// The images in `images` that are subresources (one mip and layer) of another image there.
    pub subresources: Vec<(ResourceId, Subresource)>,
    /// Each imported resource's access at the end of the frame (its initial access if no kept
    /// pass touches it), so the executor knows the layout it leaves it in.
    pub final_accesses: Vec<(ResourceId, Access)>,
    /// The history images: each one's two halves, which the executor swaps every frame.
    pub histories: Vec<HistoryPair>,
    /// Every resource's name, indexed by id, for printing.
    pub(super) names: Vec<String>,
}

/// A history image of a compiled graph.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HistoryPair {
    /// What the last frame wrote.
    pub previous: ResourceId,
    /// What this frame writes.
    pub current: ResourceId,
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
    /// among independent passes) and computes each pass's barriers and attachment operations.
    pub fn compile(self) -> Result<CompiledGraph, GraphError> {
        if let Some(error) = self.errors.first() {
            return Err(error.clone());
        }
        let writes_history = self.resources.iter().any(|r| r.history_of.is_some() && !r.producers.is_empty());
        if !self.passes.iter().any(|p| p.side_effect) && !writes_history {
            return Err(GraphError::NoOutput);
        }
        let needs = self.dependencies();
        let kept = self.kept(&needs);
        let culled = (0..self.passes.len())
            .filter(|&p| !kept[p])
            .map(|p| CulledPass {
                name: self.passes[p].name.clone(),
                kind: self.passes[p].kind,
                reason: cull_reason(&self.passes, &needs, p),
            })
            .chain(self.omitted.iter().cloned())
            .collect();
        let order = self.order(&kept, &needs)?;
        let mut schedule = Schedule::new(&self);
        let passes = order.iter().map(|&p| self.compiled_pass(p, &kept, &mut schedule)).collect();
        Ok(self.finish(passes, culled, &schedule))
    }

    /// The pass that produced `version` of `resource`, if any (version 0 is the initial contents).
    fn producer(&self, resource: ResourceId, version: u32) -> Option<usize> {
        let producers = &self.resources[resource.0 as usize].producers;
        version.checked_sub(1).and_then(|v| producers.get(v as usize)).copied()
    }

    /// For each pass, the passes it needs, sorted. A write keeps the previous contents
    /// (attachments load, blends), so it needs the pass that produced them just as a read does.
    fn dependencies(&self) -> Vec<Vec<usize>> {
        (0..self.passes.len())
            .map(|p| {
                let mut deps: Vec<usize> = (self.passes[p].uses.iter())
                    .flat_map(|u| {
                        [u.read, u.write.map(|w| w.0)].into_iter().flatten().map(|v| (u.resource, v))
                    })
                    .filter_map(|(r, v)| self.producer(r, v))
                    .filter(|&q| q != p)
                    .collect();
                deps.sort_unstable();
                deps.dedup();
                deps
            })
            .collect()
    }

    /// Granite-style culling: walk back from the passes with side effects; whatever is not
    /// reached has no consumer.
    fn kept(&self, needs: &[Vec<usize>]) -> Vec<bool> {
        let mut kept = vec![false; self.passes.len()];
        let mut stack: Vec<usize> = (0..self.passes.len()).filter(|&p| self.passes[p].side_effect).collect();
        // The next frame reads a history image's current half: its last writer is an output.
        for r in self.resources.iter().filter(|r| r.history_of.is_some()) {
            stack.extend(r.producers.last().copied());
        }
        while let Some(p) = stack.pop() {
            if !std::mem::replace(&mut kept[p], true) {
                stack.extend(needs[p].iter().copied().filter(|&q| !kept[q]));
            }
        }
        kept
    }

    /// Execution order of the kept passes. Edges: producer before consumer, and a reader of a
    /// version before the write that replaces it (write-after-read on the same memory).
    fn order(&self, kept: &[bool], needs: &[Vec<usize>]) -> Result<Vec<usize>, GraphError> {
        let mut after: Vec<Vec<usize>> = vec![Vec::new(); self.passes.len()];
        for p in (0..self.passes.len()).filter(|&p| kept[p]) {
            for &q in &needs[p] {
                after[q].push(p);
            }
            for u in &self.passes[p].uses {
                if let Some(w) = u
                    .read
                    .and_then(|v| self.producer(u.resource, v.saturating_add(1)))
                    .filter(|&w| w != p && kept[w])
                {
                    after[p].push(w);
                }
            }
        }
        topological_order(kept, &after).map_err(|cycle| GraphError::Cycle {
            passes: cycle.into_iter().map(|p| self.passes[p].name.clone()).collect(),
        })
    }

    /// Pass `p` as scheduled: its barriers from each resource's previous use (advancing
    /// `schedule`), and the load and store operations of its attachments.
    fn compiled_pass(&self, p: usize, kept: &[bool], schedule: &mut Schedule) -> CompiledPass {
        let decl = &self.passes[p];
        let barriers = (decl.uses.iter())
            .filter_map(|u| {
                let is_buffer = matches!(self.resources[u.resource.0 as usize].desc, ResourceDesc::Buffer(_));
                let prior = PriorUse { access: u.access, pass_type: decl.pass_type };
                schedule.advance(u.resource, prior, u.write.is_some(), is_buffer)
            })
            .collect();
        let list = |pick: fn(&Use) -> bool| -> Vec<(ResourceId, Access)> {
            decl.uses.iter().filter(|u| pick(u)).map(|u| (u.resource, u.access)).collect()
        };
        let attachments = (decl.uses.iter())
            .filter(|u| matches!(u.access, Access::ColorAttachment | Access::DepthAttachment))
            .filter_map(|u| Some((u, u.write?)))
            .map(|(u, (first, produced))| Attachment {
                resource: u.resource,
                access: u.access,
                load: self.load_op(u, first, decl.render_area.is_some()),
                store: self.store_op(u.resource, produced, kept),
            })
            .collect();
        CompiledPass {
            id: PassId(p as u32),
            name: decl.name.clone(),
            kind: decl.kind,
            pass_type: decl.pass_type,
            reads: list(|u| u.read.is_some()),
            writes: list(|u| u.write.is_some()),
            barriers,
            attachments,
            render_area: decl.render_area,
        }
    }

    /// Load: the previous contents when an earlier pass wrote them (or this pass reads them, as
    /// a blend does, or the resource came in with them), unless the pass clears its own render
    /// `area` of them; else the declared clear; else nothing.
    fn load_op(&self, u: &Use, first: u32, area: bool) -> LoadOp {
        let clears_area = area && u.clear.is_some();
        if u.read.is_some() || (first > 0 && !clears_area) {
            LoadOp::Load
        } else {
            u.clear.map_or(LoadOp::DontCare, LoadOp::Clear)
        }
    }

    /// Store: only if a kept pass reads the version produced (or writes over it, loading it),
    /// or the outside reads it (imported resources).
    fn store_op(&self, resource: ResourceId, produced: u32, kept: &[bool]) -> StoreOp {
        let entry = &self.resources[resource.0 as usize];
        let consumed = (0..self.passes.len()).filter(|&q| kept[q]).any(|q| {
            (self.passes[q].uses.iter()).any(|u| {
                u.resource == resource
                    && (u.read == Some(produced) || u.write.is_some_and(|w| w.0 == produced))
            })
        });
        if consumed || entry.imported.is_some() {
            StoreOp::Store
        } else {
            StoreOp::DontCare
        }
    }

    /// The compiled graph: passes and culled passes, with the resources kept passes use.
    fn finish(
        &self,
        passes: Vec<CompiledPass>,
        culled: Vec<CulledPass>,
        schedule: &Schedule,
    ) -> CompiledGraph {
        let mut images = Vec::new();
        let mut buffers = Vec::new();
        let mut final_accesses = Vec::new();
        let mut subresources = Vec::new();
        // An image is used when any of its subresources is.
        let mut used = schedule.used.clone();
        for (i, r) in self.resources.iter().enumerate() {
            if let Some(view) = r.view_of.filter(|_| schedule.used[i]) {
                used[view.image.0 as usize] = true;
            }
        }
        for (i, r) in self.resources.iter().enumerate() {
            let id = ResourceId(i as u32);
            if let Some(initial) = r.imported {
                final_accesses.push((id, schedule.states[i].latest.unwrap_or(initial)));
            }
            if !used[i] && r.imported.is_none() {
                continue;
            }
            if let Some(view) = r.view_of {
                subresources.push((id, view));
            }
            match &r.desc {
                ResourceDesc::Image(desc) => images.push((id, desc.clone(), r.imported.is_some())),
                ResourceDesc::Buffer(desc) => buffers.push((id, desc.clone())),
            }
        }
        let names = self.resources.iter().map(|r| r.desc.name().to_owned()).collect();
        let histories = (self.resources.iter().enumerate())
            .filter_map(|(i, r)| Some(HistoryPair { previous: r.history_of?, current: ResourceId(i as u32) }))
            .collect();
        CompiledGraph { passes, culled, images, buffers, subresources, final_accesses, histories, names }
    }
}

/// Each resource's synchronisation state while passes are scheduled in order: imported
/// resources start from the access they were handed in with, transients from undefined.
struct Schedule {
    states: Vec<ResourceState>,
    /// Whether a kept pass used the resource.
    used: Vec<bool>,
}

/// What a resource's next use has to wait for.
#[derive(Clone, Default)]
struct ResourceState {
    /// The latest access (an image's layout); `None` while undefined.
    latest: Option<Access>,
    /// The latest write.
    write: Option<PriorUse>,
    /// Distinct reads since the latest write.
    reads: Vec<PriorUse>,
    /// The read whose barrier last changed the image's layout since the write: the transition
    /// is ordered only before that read's stage, so another stage's read waits for it too.
    transition: Option<PriorUse>,
}

impl Schedule {
    fn new(graph: &RenderGraph) -> Self {
        Self {
            states: (graph.resources.iter())
                .map(|r| ResourceState { latest: r.imported, ..ResourceState::default() })
                .collect(),
            used: vec![false; graph.resources.len()],
        }
    }

    /// Records `use_` of `resource` (a write if `writes`) and returns the barrier it needs, if
    /// any. A read needs none after a read of the same access on the same pass type: the
    /// barrier before that read already made the data visible there. Buffers have no layout,
    /// so a buffer read only waits for the latest write.
    fn advance(
        &mut self,
        resource: ResourceId,
        use_: PriorUse,
        writes: bool,
        is_buffer: bool,
    ) -> Option<Barrier> {
        self.used[resource.0 as usize] = true;
        let state = &mut self.states[resource.0 as usize];
        let same_layout = is_buffer || state.latest == Some(use_.access);
        let from = state.latest;
        let mut after: Vec<PriorUse> = state.write.into_iter().collect();
        if writes {
            after.append(&mut state.reads);
            state.write = Some(use_);
            state.transition = None;
        } else {
            let nothing_to_wait_for = state.write.is_none() && state.transition.is_none();
            if same_layout && (state.reads.contains(&use_) || nothing_to_wait_for) {
                return None;
            }
            if same_layout {
                after.extend(state.transition);
            } else {
                after.extend(state.reads.iter().copied());
                state.transition = (!is_buffer).then_some(use_);
            }
            if !state.reads.contains(&use_) {
                state.reads.push(use_);
            }
        }
        after.dedup();
        state.latest = Some(use_.access);
        Some(Barrier { resource, from, to: use_.access, after })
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
