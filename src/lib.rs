//! vkrt: a raw-Vulkan hardware ray-tracing renderer.
//!
//! Data flows one way: `scene` (CPU) -> `render::SceneGpu` (buffers, BLAS/TLAS) -> a technique
//! (`render::techniques`, composed by `render::compose` and driven by a `session`) -> an image -> `output` (EXR/PNG). `gpu` never imports `scene` or
//! `render`; `scene` never imports `gpu`.

pub mod compare;
pub mod denoise;
pub mod gpu;
pub mod graph;
pub mod output;
pub mod process_memory;
pub mod render;
pub mod scene;
pub mod session;
pub mod shaders;
pub mod viewer;
