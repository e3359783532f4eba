//! Techniques: each is its persistent state (pipelines, camera, settings) plus one function that
//! adds one frame's passes to a runtime frame and returns the ids of what it made. None owns
//! frames, rings or read-backs; render/compose.rs chains them and the sessions drive them.

pub mod ao;
pub mod display;
pub mod noise_view;
pub mod pathtrace;
pub mod svgf;
