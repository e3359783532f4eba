//! Buffers: files under the glTF file's folder, data URIs (both read by [`super::uris`]), and the
//! GLB binary chunk. A meshopt fallback buffer without a uri is left empty: its views are
//! decoded from their compressed bytes instead.

use gltf::json;

use super::error::{object_name, Fault, GltfErrorKind, Result};
use super::uris::{describe_uri, read_uri, ModelFolder};

/// Every buffer's bytes, each exactly its byteLength long.
pub(crate) fn load_buffers(
    root: &json::Root,
    folder: ModelFolder,
    mut blob: Option<Vec<u8>>,
) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::with_capacity(root.buffers.len());
    for (i, buffer) in root.buffers.iter().enumerate() {
        let object = object_name("buffer", i, buffer.name.as_deref());
        let fail = |message: String| Fault::new(GltfErrorKind::Buffer, object.clone(), message);
        let length = usize::try_from(buffer.byte_length.0)
            .map_err(|_| fail(format!("byteLength {} is too large", buffer.byte_length.0)))?;
        let (mut data, source) = match &buffer.uri {
            Some(uri) => (read_uri(uri, folder).map_err(fail)?, describe_uri(uri)),
            // Its views are decoded into buffers of their own (meshopt.rs), never read here.
            None if !(i == 0 && blob.is_some()) && super::meshopt::is_dataless_fallback(buffer) => {
                out.push(Vec::new());
                continue;
            }
            None if i == 0 => match blob.take() {
                Some(b) => (b, "the GLB binary chunk".to_string()),
                None => {
                    return Err(fail(
                        "has no uri, and the file has no GLB binary chunk to stand for it".into(),
                    ))
                }
            },
            None => {
                return Err(fail(
                    "has no uri (only buffer 0 may use the GLB binary chunk)".into(),
                ))
            }
        };
        if data.len() < length {
            return Err(fail(format!(
                "truncated: {source} holds {} bytes, byteLength is {length}",
                data.len()
            )));
        }
        // A GLB chunk is padded to 4 bytes; views are checked against byteLength, not the padding.
        data.truncate(length);
        out.push(data);
    }
    Ok(out)
}

/// Appends decoded bytes (a decompressed view) as a buffer of the file's, with a JSON entry
/// (no uri, its byteLength) so that the root's buffers stay index for index with `buffers`;
/// views' bounds are checked against the bytes. Returns its index.
pub(crate) fn push_decoded(
    root: &mut json::Root,
    buffers: &mut Vec<Vec<u8>>,
    bytes: Vec<u8>,
) -> u32 {
    root.buffers.push(json::Buffer {
        byte_length: json::validation::USize64(bytes.len() as u64),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    buffers.push(bytes);
    buffers.len() as u32 - 1
}
