//! Techniques on top of gpu/: scene upload and the path tracer.

pub mod ao;
pub mod blue_noise;
pub mod gpu_types;
pub mod pathtrace_graph;
pub mod pathtracer;
pub mod scene_gpu;
pub mod textures;

pub use pathtracer::{Backend, PathTracer, PathTracerSettings, RenderStats, Vndf};
pub use scene_gpu::SceneGpu;
