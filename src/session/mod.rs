//! Sessions: the headless front ends. Each owns a frame runtime for one scene and drives
//! frames composed by render/compose.rs:
//!
//! ```text
//! progressive.rs  the progressive path tracer: batches sized by time, frames in flight, time
//!                 limits, interrupts, checkpoints, resumes and sample ranges; reads back only
//!                 its counters until a checkpoint, the end or a request
//! settings.rs     what a progressive render is asked to do (RenderSettings)
//! ao.rs           AO frames, reading the last one back
//! svgf.rs         path tracing through SVGF, one sample a pixel a frame
//! raw_rays.rs     the traversal ceiling of `vkrt bench --raw-rays`
//! job.rs          a render as a job: its identity, the resume check, saving with layers and
//!                 the denoise; shared by the CLI, the viewer's screenshots and the tests
//! ```

pub mod ao;
pub mod job;
pub mod progress;
pub mod progressive;
pub mod raw_rays;
pub mod settings;
pub mod svgf;

pub use ao::{AoImage, AoSession};
pub use progress::{Checkpoint, Progress, RenderEnd, RenderLimits, RenderStats};
pub use progressive::Progressive;
pub use raw_rays::{RawRayBench, RawRayReport};
pub use settings::RenderSettings;
pub use svgf::SvgfSession;
