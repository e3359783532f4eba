//! Techniques on gpu/ and graph/, and the one place they are composed into frames:
//!
//! ```text
//! scene_gpu/   the scene's upload (buffers, BLAS/TLAS, textures) and its set 0, written once
//! runtime/     the frame runtime every session owns one of: frames in flight, rings,
//!              long-lived images, host read-backs
//! techniques/  what adds passes to a frame: the path tracer, AO, SVGF, the display pass
//! compose.rs   the chains: which techniques a frame runs, in what order, ending in the display
//! camera.rs    the camera as the shaders see it
//! ```
//!
//! Sessions (crate::session) and the viewer drive frames through `compose`; nothing here owns a
//! window, a file or a command line.

pub mod camera;
pub mod compose;
pub mod gpu_types;
pub mod runtime;
pub mod scene_gpu;
pub mod techniques;

pub use scene_gpu::{tlas_order_spread, InstanceOrder, SceneFeatures, SceneGpu, UploadOptions};
pub use techniques::pathtrace::options::{Adaptive, Backend, LightSampler, SamplerKind, Vndf};
