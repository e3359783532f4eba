//! SPIR-V in, binding layouts out.
mod layout;
pub use layout::*;
