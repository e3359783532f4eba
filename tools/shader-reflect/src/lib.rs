//! SPIR-V in, binding layouts out.
//!
//! build.rs calls [`reflect_module`] on every compiled shader, [`merge`] on the stages of each
//! pipeline, [`check_conventions`] on the result, [`to_rust`] to embed it as static data and
//! [`rust_blocks`] for host-side structs of its uniform and push-constant blocks. The
//! `shader-reflect` binary wraps the same steps for people ([`to_json`], [`to_text`]).

// Errors end a build script; their size on the return path does not matter, and flat named
// fields are what callers and tests match on.
#![allow(clippy::result_large_err)]

mod codegen;
mod conventions;
mod error;
mod exec_model;
mod format;
mod json;
mod layout;
mod merge;
mod module;
mod rust_blocks;
mod spec;
mod text;
mod types;
mod uses;
mod words;
mod workgroup;

pub use codegen::to_rust;
pub use conventions::{check_conventions, MAX_PUSH_CONSTANTS_SIZE};
pub use error::ReflectError;
pub use json::{to_json, JSON_SCHEMA_VERSION};
pub use layout::*;
pub use merge::merge;
pub use module::{reflect_bytes, reflect_module, reflect_pipeline};
pub use rust_blocks::rust_blocks;
pub use text::{spec_value_text, to_text};
pub use words::words_from_bytes;
