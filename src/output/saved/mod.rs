//! The saved-render format: an EXR whose attributes hold the render's record (record.rs: what
//! identifies it and which samples it holds) and whose layer `state` holds the estimator's state
//! (state.rs), so a render can be resumed or merged; part.rs reads such a file back.

pub mod part;
pub mod record;
pub mod state;
