//! SPIR-V in, binding layouts out.
//!
//! build.rs calls [`reflect_module`] on every compiled shader, [`merge`] on the stages of each
//! pipeline, [`check_conventions`] on the result, and [`to_rust`] to embed it as static data.

// Errors end a build script; their size on the return path does not matter, and flat named
// fields are what callers and tests match on.
#![allow(clippy::result_large_err)]

mod codegen;
mod conventions;
mod error;
mod exec_model;
mod layout;
mod merge;
mod module;
mod types;
mod uses;
mod words;
mod workgroup;

pub use codegen::to_rust;
pub use conventions::{check_conventions, MAX_PUSH_CONSTANTS_SIZE};
pub use error::ReflectError;
pub use layout::*;
pub use merge::merge;
pub use module::reflect_module;
