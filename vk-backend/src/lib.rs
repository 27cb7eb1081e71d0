//! coal-vk: Coal's Vulkan backend on ash.
//!
//! It owns everything that touches Vulkan: the instance and debug messenger, device selection,
//! memory (gpu-allocator), buffers, images and samplers described by `*Desc` values, run-time
//! GLSL compilation with a SPIR-V cache, pipelines and the on-disk pipeline cache, headless and
//! swapchain targets, readback, and the passes that record draws. It never decides *what* to
//! draw: that comes from coal-engine's frame description.
//!
//! Every object carries a debug name, destruction is deferred until the device has finished
//! the submissions that could use an object ([`Device::retire`]), and the validation layer
//! (with synchronization validation) can be switched on for any build.
#![warn(missing_docs)]
#![warn(unsafe_op_in_unsafe_fn)]

pub mod context;
pub mod dfg;
pub mod error;
pub mod gpu_scene;
pub mod graph;
pub mod harness;
pub mod instances;
pub mod passes;
pub mod pipelines;
pub mod readback;
pub mod renderer;
pub mod resources;
pub mod shaders;
mod streaming;
pub mod sync;
pub mod targets;
pub mod test_hooks;

pub use ash::vk;
pub use context::{create_device, Device, DeviceDesc, Instance, InstanceDesc, MessageLog, Validation};
pub use error::{ShaderError, VkError, VkResult};
pub use renderer::kinds::{plan_frame, plan_frame_profiled};
pub use shaders::{default_cache_dir, ShaderLibrary};
