//! coal-bench: the benchmarks behind `coal bench ...`. Each renders or loads through the same
//! code as the command it measures (coal-runtime's scene loading, update thread and headless
//! loop; the editor's window for `editor` and `soak --editor`), then returns a report of what it
//! measured as median (min-max) over rounds, the variants it compares alternating.
//!
//! It must assert no time (tests smoke-run every benchmark at a tiny size and check its rows)
//! and must not reach into the renderer's internals beyond its public API, with one exception:
//! `record`'s floor is raw ash calls on a command pool of its own, the cost every display list
//! is measured against.
#![warn(missing_docs)]
#![warn(unsafe_op_in_unsafe_fn)]

pub mod assets;
mod command;
pub mod editor;
pub mod frame;
pub mod hierarchy;
pub mod pipelines;
pub mod quality;
pub mod record;
pub mod session;
pub mod soak;
pub mod trace;

pub use command::BenchCommand;
