//! Image output: linear float EXR with render metadata and layers, tonemapped sRGB PNG, and the CPU
//! tonemap and sRGB encoding that the GPU's display passes are tested against.
//!
//! Both writers go through a temporary file in the target directory and a rename (`atomic`), so a
//! failed or interrupted write never leaves a truncated image where a finished one is expected.
//! This module holds what every part shares: the error type and the RGBA size check.
//!
//! `aov.rs` finishes the path tracer's AOV sums into EXR layers; `saved/` is the saved-render
//! format (the record, the state and a part read back) that resumes and merges read.

use std::path::{Path, PathBuf};

pub mod aov;
mod atomic;
mod exr;
mod format;
mod png;
pub mod saved;
#[cfg(test)]
pub(crate) mod tests;
mod tonemap;

pub use exr::{
    read_exr, read_exr_channels, write_exr, write_exr_layers, ExrChannels, ExrImage, ExrLayer,
    ImageMeta,
};
pub use format::{paths_text, OutputFormat};
pub use png::{write_png, write_png_rgba8};
pub use tonemap::{linear_to_srgb, srgb_rgba8, tonemap, tonemap_to_rgba8};

/// The crate version, written into every EXR.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

type BoxError = Box<dyn std::error::Error + Send + Sync>;

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{}: unknown image extension (accepted: .exr, .png)", .path.display())]
    UnknownExtension { path: PathBuf },
    #[error("{}: {len} values are not a {width}x{height} RGBA image", .path.display())]
    BadSize {
        path: PathBuf,
        width: u32,
        height: u32,
        len: usize,
    },
    #[error("{}: {action} failed", .path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: encoding the image failed", .path.display())]
    Encode {
        path: PathBuf,
        #[source]
        source: BoxError,
    },
    #[error("{}: decoding the image failed", .path.display())]
    Decode {
        path: PathBuf,
        #[source]
        source: BoxError,
    },
}

fn check_size<T>(path: &Path, width: u32, height: u32, rgba: &[T]) -> Result<(), OutputError> {
    let expected = width as usize * height as usize * 4;
    if width == 0 || height == 0 || rgba.len() != expected {
        return Err(OutputError::BadSize {
            path: path.to_owned(),
            width,
            height,
            len: rgba.len(),
        });
    }
    Ok(())
}
