//! vkrt: a raw-Vulkan hardware ray-tracing renderer.
//!
//! Data flows one way: `scene` (CPU) -> `render::SceneGpu` (buffers, BLAS/TLAS) -> a technique
//! (`render::PathTracer`) -> an image -> `output` (EXR/PNG). `gpu` never imports `scene` or
//! `render`; `scene` never imports `gpu`.

pub mod denoise;
pub mod gpu;
pub mod graph;
pub mod image_error;
pub mod output;
pub mod process_memory;
pub mod render;
pub mod scene;
pub mod shaders;
pub mod stats;
pub mod viewer;
