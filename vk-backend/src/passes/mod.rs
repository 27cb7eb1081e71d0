//! The passes that record draws.

pub mod forward;

pub use forward::ForwardPass;
