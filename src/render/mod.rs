//! Techniques on gpu/ and graph/: the scene's upload (scene_gpu.rs, textures.rs), the
//! progressive path tracer (pathtracer.rs, pathtrace_graph.rs) and ray-traced ambient occlusion
//! (ao/).

pub mod ao;
pub mod blue_noise;
pub mod gpu_types;
pub mod pathtrace_graph;
pub mod pathtracer;
pub mod scene_gpu;
pub mod textures;

pub use pathtracer::{Backend, PathTracer, PathTracerSettings, RenderStats, Vndf};
pub use scene_gpu::SceneGpu;
