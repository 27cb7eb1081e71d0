//! Transient memory aliasing: transient resources whose lifetimes in the compiled graph do not
//! overlap may share memory. Lifetimes come from the schedule; a greedy placement (largest
//! first, each at the lowest offset free over its lifetime) packs them into one block.
//!
//! The Vulkan executor places images by their real memory requirements; `coal graph` uses the
//! same placement with sizes estimated from formats.

use super::compile::CompiledGraph;
use super::resources::{Format, ImageDesc, ResourceId};

/// When a transient resource is alive: the first and last pass (indices into
/// [`CompiledGraph::passes`]) that use it, inclusive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lifetime {
    /// The resource.
    pub resource: ResourceId,
    /// First pass that uses it.
    pub first: usize,
    /// Last pass that uses it.
    pub last: usize,
}

impl Lifetime {
    /// Whether the two are alive in a common pass.
    pub fn overlaps(&self, other: &Lifetime) -> bool {
        self.first <= other.last && other.first <= self.last
    }
}

/// A resource to place: its lifetime, size and alignment in bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AliasRequest {
    /// When it is alive.
    pub lifetime: Lifetime,
    /// Bytes it needs.
    pub size: u64,
    /// Required alignment of its offset (a power of two; 0 is read as 1).
    pub align: u64,
}

/// Where one resource lives in the shared block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Placement {
    /// The request placed.
    pub request: AliasRequest,
    /// Its offset in the block.
    pub offset: u64,
}

impl Placement {
    fn end(&self) -> u64 {
        self.offset + self.request.size
    }

    /// Whether the two share any byte of the block.
    pub fn shares_memory(&self, other: &Placement) -> bool {
        self.offset < other.end() && other.offset < self.end()
    }
}

/// A placement of every request in one block.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AliasPlan {
    /// Every request, at its offset, in the order given.
    pub placements: Vec<Placement>,
    /// Size of the block: the end of the furthest placement.
    pub bytes: u64,
    /// What the requests would take each in its own memory.
    pub unaliased_bytes: u64,
}

impl AliasPlan {
    /// Groups of resources that share memory, chained through overlapping placements (two
    /// members whose bytes overlap are never alive together; two that only share a third
    /// member's bytes may be), largest first; resources alone in their memory are left out.
    pub fn groups(&self) -> Vec<Vec<Placement>> {
        let n = self.placements.len();
        let mut group: Vec<usize> = (0..n).collect();
        fn root(group: &mut [usize], mut i: usize) -> usize {
            while group[i] != i {
                group[i] = group[group[i]];
                i = group[i];
            }
            i
        }
        for a in 0..n {
            for b in a + 1..n {
                if self.placements[a].shares_memory(&self.placements[b]) {
                    let (ra, rb) = (root(&mut group, a), root(&mut group, b));
                    group[ra] = rb;
                }
            }
        }
        let mut groups: Vec<Vec<Placement>> = Vec::new();
        let mut index_of_root = vec![usize::MAX; n];
        for i in 0..n {
            let r = root(&mut group, i);
            if index_of_root[r] == usize::MAX {
                index_of_root[r] = groups.len();
                groups.push(Vec::new());
            }
            groups[index_of_root[r]].push(self.placements[i]);
        }
        groups.retain(|g| g.len() > 1);
        for g in &mut groups {
            g.sort_by_key(|p| p.request.lifetime.first);
        }
        groups.sort_by_key(|g| std::cmp::Reverse(g.iter().map(|p| p.end()).max().unwrap_or(0)));
        groups
    }

    /// Earlier occupants of `resource`'s memory: the placements it shares bytes with that are
    /// alive before it. Its first use must wait for their last uses.
    pub fn predecessors(&self, resource: ResourceId) -> Vec<Placement> {
        let Some(me) = self.placements.iter().find(|p| p.request.lifetime.resource == resource) else {
            return Vec::new();
        };
        (self.placements.iter())
            .filter(|p| p.request.lifetime.last < me.request.lifetime.first && p.shares_memory(me))
            .copied()
            .collect()
    }
}

/// Places every request at the lowest aligned offset where it overlaps, in memory, no placed
/// request alive at the same time. Largest first (ties: earliest first use), which keeps big
/// targets at the bottom of the block and lets short-lived small ones fill the gaps.
pub fn place(requests: &[AliasRequest]) -> AliasPlan {
    let mut order: Vec<usize> = (0..requests.len()).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(requests[i].size), requests[i].lifetime.first, i));
    let mut placed: Vec<Option<Placement>> = vec![None; requests.len()];
    for &i in &order {
        let request = requests[i];
        let align = request.align.max(1);
        let mut busy: Vec<(u64, u64)> = (placed.iter().flatten())
            .filter(|p| p.request.lifetime.overlaps(&request.lifetime))
            .map(|p| (p.offset, p.end()))
            .collect();
        busy.sort_unstable();
        let mut offset = 0u64;
        for (start, end) in busy {
            if offset + request.size <= start {
                break;
            }
            offset = offset.max(end.div_ceil(align) * align);
        }
        placed[i] = Some(Placement { request, offset });
    }
    let placements: Vec<Placement> = placed.into_iter().flatten().collect();
    AliasPlan {
        bytes: placements.iter().map(Placement::end).max().unwrap_or(0),
        unaliased_bytes: requests.iter().map(|r| r.size).sum(),
        placements,
    }
}

/// Bytes per texel of a format.
fn texel_bytes(format: Format) -> u64 {
    match format {
        Format::Rgba16Float => 8,
        Format::Rgba32Float => 16,
        Format::Rgba8Srgb | Format::Rgba8Unorm | Format::Bgra8Srgb | Format::R32Float => 4,
        Format::Rg16Float | Format::Depth32Float => 4,
    }
}

/// The size of an image of `desc` at `output`, estimated from its texel size (every mip and
/// layer, no padding): what `coal graph` shows when no device gives the real requirements.
pub fn estimated_bytes(desc: &ImageDesc, output: (u32, u32)) -> u64 {
    let (w, h) = desc.size.resolve(output);
    let mips: u64 =
        (0..desc.mips.max(1)).map(|m| u64::from((w >> m).max(1)) * u64::from((h >> m).max(1))).sum();
    mips * u64::from(desc.layers.max(1)) * texel_bytes(desc.format)
}

impl CompiledGraph {
    /// Lifetimes of the transient images, in the order of [`CompiledGraph::images`] (an image
    /// used through subresource handles lives from the first to the last use of any of them;
    /// the handles themselves get no lifetime of their own).
    /// `keep_alive` images stay alive to the end of the frame (read after it: a capture).
    pub fn transient_lifetimes(&self, keep_alive: &[ResourceId]) -> Vec<Lifetime> {
        let end = self.passes.len().saturating_sub(1);
        let is_view = |id: &ResourceId| self.subresources.iter().any(|(v, _)| v == id);
        (self.images.iter())
            .filter(|(id, _, imported)| !imported && !is_view(id))
            .filter_map(|(id, _, _)| {
                // The image or any of its subresources.
                let mine = |r: &ResourceId| {
                    r == id || self.subresources.iter().any(|(v, s)| v == r && s.image == *id)
                };
                let uses = |p: &super::CompiledPass| {
                    p.reads.iter().chain(&p.writes).any(|(r, _)| mine(r))
                        || p.barriers.iter().any(|b| mine(&b.resource))
                };
                let first = self.passes.iter().position(uses)?;
                let last = self.passes.iter().rposition(uses)?;
                let last = if keep_alive.contains(id) { end } else { last };
                Some(Lifetime { resource: *id, first, last })
            })
            .collect()
    }

    /// The transient images placed by [`place`] with sizes [`estimated_bytes`] at `output`
    /// (256-byte alignment), for printing.
    pub fn estimated_aliasing(&self, output: (u32, u32)) -> AliasPlan {
        let lifetimes = self.transient_lifetimes(&[]);
        let requests: Vec<AliasRequest> = (lifetimes.iter())
            .filter_map(|l| {
                let desc = self.images.iter().find(|(id, _, _)| *id == l.resource)?;
                Some(AliasRequest { lifetime: *l, size: estimated_bytes(&desc.1, output), align: 256 })
            })
            .collect();
        place(&requests)
    }
}

impl CompiledGraph {
    /// The estimated aliasing at `output` as text: memory with and without aliasing, then one
    /// line per group of images sharing memory, each image with its passes (what `coal graph`
    /// prints).
    pub fn describe_aliasing(&self, output: (u32, u32)) -> String {
        let plan = self.estimated_aliasing(output);
        let mib = |bytes: u64| bytes as f64 / (1 << 20) as f64;
        let mut out = format!(
            "transient memory at {}x{} (estimated from formats): {:.1} MiB without aliasing, {:.1} MiB aliased\n",
            output.0,
            output.1,
            mib(plan.unaliased_bytes),
            mib(plan.bytes)
        );
        for (i, group) in plan.groups().iter().enumerate() {
            let end = group.iter().map(|p| p.offset + p.request.size).max().unwrap_or(0);
            let start = group.iter().map(|p| p.offset).min().unwrap_or(0);
            let members: Vec<String> = (group.iter())
                .map(|p| {
                    let l = p.request.lifetime;
                    let name = self.resource_name(l.resource).unwrap_or("?");
                    format!("{name} [passes {}-{}]", l.first, l.last)
                })
                .collect();
            out += &format!("  group {} ({:.1} MiB): {}\n", i + 1, mib(end - start), members.join(", "));
        }
        out
    }
}
