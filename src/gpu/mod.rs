//! Vulkan over ash. Knows nothing of scenes or techniques.

pub mod accel;
pub mod alloc;
pub mod commands;
pub mod context;
pub mod descriptors;
pub mod error;
pub mod frames;
pub mod graphics_pipeline;
pub mod memory;
pub mod pipeline;
pub mod rt_pipeline;
pub mod sampler;
pub mod specialization;
pub mod surface;
pub mod swapchain;
pub mod timestamps;
pub mod traffic;
pub mod uniforms;
mod validation;

pub use context::{Capabilities, Context, ContextOptions, DeviceReport, RayTracingPath};
pub use error::{GpuError, GpuResult};
pub use validation::ValidationLog;
