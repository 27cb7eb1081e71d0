//! The `Script` component: which script file an entity runs, with its parameters.

use crate::plain::PlainValue;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The component that attaches a script file to an entity: the host runs the file's top level
/// and `start()` once for the entity, then `update(dt)` every frame.
#[derive(Clone, Debug)]
pub struct Script {
    pub(crate) path: Arc<Path>,
    pub(crate) params: Arc<PlainValue>,
}

impl Script {
    /// A script component for the file at `path` (relative paths are relative to the process's
    /// working directory; scripts attaching scripts resolve against their own folder).
    pub fn new(path: impl Into<PathBuf>) -> Script {
        Script::with_params(path.into(), PlainValue::Table(Vec::new()))
    }

    pub(crate) fn with_params(path: PathBuf, params: PlainValue) -> Script {
        Script { path: Arc::from(path), params: Arc::new(params) }
    }

    /// The script file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    pub(crate) fn params(&self) -> &PlainValue {
        &self.params
    }
}
