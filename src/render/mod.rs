//! Techniques on gpu/ and graph/: the scene's upload (scene_gpu.rs, textures.rs), the frame
//! runtime every front end owns one of (runtime/), and the techniques that add their passes
//! to its frames: the progressive path tracer (pathtrace.rs, tracing with tracer.rs; its settings
//! and headless front end in pathtracer.rs; its traversal ceiling in raw_rays.rs; its AOVs in
//! aov.rs) and ray-traced
//! ambient occlusion (ao/).

pub mod ao;
pub mod aov;
pub mod blue_noise;
pub mod gpu_types;
pub mod instance_order;
pub mod part;
pub mod pathtrace;
pub mod pathtracer;
pub mod raw_rays;
pub mod record;
pub mod runtime;
pub mod scene_gpu;
pub mod scene_layout;
pub mod state;
pub mod svgf;
pub mod textures;
pub mod tracer;

pub use pathtracer::{Backend, PathTracer, PathTracerSettings, RenderStats, SamplerKind, Vndf};
pub use scene_gpu::{tlas_order_spread, InstanceOrder, SceneGpu, UploadOptions};
