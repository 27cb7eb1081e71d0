//! Why a render graph does not compile. Each error names the pass that declared the bad use.

use super::resources::{Access, Format, ResourceId};

/// A render graph that cannot be scheduled, returned by [`RenderGraph::compile`](super::RenderGraph::compile).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum GraphError {
    /// A pass reads a transient resource before any pass wrote it: its contents are undefined.
    #[error("pass `{pass}` reads `{resource}`, which no pass has written (its contents are undefined)")]
    ReadBeforeWrite {
        /// The reading pass.
        pass: String,
        /// The resource's name.
        resource: String,
    },
    /// A pass writes through a handle whose version another write already superseded, so two
    /// passes would each claim to produce the same next version.
    #[error("pass `{pass}` writes `{resource}` through a stale handle: a later write already superseded it")]
    StaleWrite {
        /// The writing pass.
        pass: String,
        /// The resource's name.
        resource: String,
    },
    /// The passes' dependencies form a cycle (only reachable by reading an old version after
    /// it was overwritten).
    #[error("passes depend on each other in a cycle: {}", passes.join(" -> "))]
    Cycle {
        /// The passes along the cycle, each needing to run before the next (the last before the first).
        passes: Vec<String>,
    },
    /// An attachment access on an image of the wrong kind of format.
    #[error("pass `{pass}` uses `{resource}` as {access}, which its format {format} cannot be")]
    FormatMismatch {
        /// The pass declaring the access.
        pass: String,
        /// The image's name.
        resource: String,
        /// The offending access.
        access: Access,
        /// The image's format.
        format: Format,
    },
    /// No pass has a side effect, so culling would remove everything: the frame produces nothing.
    #[error("no pass has a side effect (present, readback): the graph has no output")]
    NoOutput,
    /// A handle made by another graph was used in this one.
    #[error("pass `{pass}` uses resource {} made by another render graph", resource.0)]
    ForeignHandle {
        /// The pass declaring the use.
        pass: String,
        /// The id the foreign handle carries.
        resource: ResourceId,
    },
    /// An access that cannot apply to this use: a read-only access passed to `write`, an image
    /// access on a buffer, or one pass using a resource in two different ways.
    #[error("pass `{pass}` uses `{resource}` as {access}: {reason}")]
    InvalidAccess {
        /// The pass declaring the use.
        pass: String,
        /// The resource's name.
        resource: String,
        /// The offending access.
        access: Access,
        /// What is wrong with it.
        reason: String,
    },
}
