//! The importer's error: every message names the file and, where there is one, the glTF object
//! at fault, as "<file>: <object>: <what>".

use std::fmt;

/// What went wrong, for callers that react to a kind of failure rather than print it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GltfErrorKind {
    /// The file itself cannot be read.
    Io,
    /// Not JSON, not GLB, or not the glTF schema (including dangling indices).
    Parse,
    /// A buffer is missing, unreadable or shorter than its byteLength.
    Buffer,
    /// An accessor or buffer view reads past the end of its data, or has the wrong type.
    Accessor,
    /// An image cannot be found or decoded.
    Image,
    /// A vertex index is not below the vertex count.
    Index,
    /// A position is NaN or infinite.
    Position,
    /// `asset.version` is not 2.x, or `asset.minVersion` is above 2.0.
    Version,
    /// extensionsRequired names an extension vkrt does not implement.
    Extension,
    /// `LoadOptions::camera` names a camera the file does not have.
    Camera,
    /// `LoadOptions::variant` names a variant the file does not have.
    Variant,
    /// Anything else the file gets wrong (node cycles, the finished scene failing validation).
    Invalid,
}

#[derive(Debug, thiserror::Error)]
pub struct GltfError {
    /// The glTF file as the caller named it.
    pub file: String,
    /// The glTF object at fault ("mesh 3 primitive 0", "image 2 ('albedo')"); empty when the
    /// whole file is at fault.
    pub object: String,
    pub message: String,
    pub kind: GltfErrorKind,
}

impl fmt::Display for GltfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.object.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: {}: {}", self.file, self.object, self.message)
        }
    }
}

/// An error without the file name yet: the parts of the importer that read one object do not
/// know the file; `load` adds it.
#[derive(Debug)]
pub(crate) struct Fault {
    pub object: String,
    pub message: String,
    pub kind: GltfErrorKind,
}

impl Fault {
    pub fn new(kind: GltfErrorKind, object: impl Into<String>, message: impl Into<String>) -> Self {
        Fault {
            object: object.into(),
            message: message.into(),
            kind,
        }
    }

    pub fn in_file(self, file: &str) -> GltfError {
        GltfError {
            file: file.into(),
            object: self.object,
            message: self.message,
            kind: self.kind,
        }
    }
}

pub(crate) type Result<T> = std::result::Result<T, Fault>;

/// "kind N ('name')", or "kind N" for an unnamed object: how every message names an object.
pub(crate) fn object_name(kind: &str, index: usize, name: Option<&str>) -> String {
    match name {
        Some(n) if !n.is_empty() => format!("{kind} {index} ('{n}')"),
        _ => format!("{kind} {index}"),
    }
}
