//! vkrt: a raw-Vulkan hardware ray-tracing renderer.
pub mod output;
pub mod scene;
