//! The backend's error type: only what a caller cannot prevent.

use ash::vk;
use std::path::PathBuf;

/// Everything the Vulkan backend can fail with at run time.
///
/// Misuse (a wrong handle, a bad argument) is a panic, not a variant: callers cannot recover
/// from their own bugs, and an enum full of them hides the errors that matter.
#[derive(Debug, thiserror::Error)]
pub enum VkError {
    /// The Vulkan loader library could not be found or opened.
    #[error("cannot load the Vulkan loader: {0}")]
    Loading(String),
    /// A Vulkan call returned an error code.
    #[error("{call} failed: {result}")]
    Call {
        /// The Vulkan function that failed.
        call: &'static str,
        /// The code it returned.
        result: vk::Result,
    },
    /// The device was lost; `pass` names the last pass submitted before the loss.
    #[error("device lost (last pass submitted: {pass})")]
    DeviceLost {
        /// The pass whose work was submitted last.
        pass: String,
    },
    /// No physical device supports what Coal needs.
    #[error("no suitable Vulkan device: {0}")]
    NoDevice(String),
    /// A device memory allocation failed.
    #[error("cannot allocate {name}: {message}")]
    Allocation {
        /// Debug name of the resource being allocated.
        name: String,
        /// What gpu-allocator reported.
        message: String,
    },
    /// A shader failed to compile.
    #[error(transparent)]
    Shader(#[from] ShaderError),
    /// The render graph of a frame is invalid (a bug in how the frame was planned).
    #[error("render graph: {0}")]
    Graph(String),
    /// The frame asks for something this build cannot do yet.
    #[error("not supported: {0}")]
    Unsupported(String),
    /// The window system could not give a surface.
    #[error("cannot create a window surface: {0}")]
    Surface(String),
}

impl VkError {
    /// Wraps a `VkResult` error with the name of the call that produced it.
    pub(crate) fn call(call: &'static str) -> impl FnOnce(vk::Result) -> VkError {
        move |result| VkError::Call { call, result }
    }

    /// Whether the device is lost (nothing on it can go on).
    pub fn is_device_lost(&self) -> bool {
        matches!(
            self,
            VkError::DeviceLost { .. } | VkError::Call { result: vk::Result::ERROR_DEVICE_LOST, .. }
        )
    }

    /// A descriptor pool had no room left for the set asked of it (another pool may).
    pub(crate) fn is_pool_exhausted(&self) -> bool {
        matches!(
            self,
            VkError::Call {
                result: vk::Result::ERROR_OUT_OF_POOL_MEMORY | vk::Result::ERROR_FRAGMENTED_POOL,
                ..
            }
        )
    }
}

/// A GLSL compile error located in its source file.
#[derive(Debug, PartialEq, thiserror::Error)]
#[error("{}:{}: {message}", file.display(), line.map_or_else(|| "?".to_string(), |l| l.to_string()))]
pub struct ShaderError {
    /// The file the error is in (an included file when the error is inside it).
    pub file: PathBuf,
    /// 1-based line of the first error, when the compiler gave one.
    pub line: Option<u32>,
    /// The compiler's messages.
    pub message: String,
}

/// Shorthand for backend results.
pub type VkResult<T> = Result<T, VkError>;
