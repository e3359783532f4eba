//! Buffers and URIs: external files relative to the glTF file (percent-decoded), data URIs, and
//! the GLB binary chunk.

use std::path::Path;

use base64::engine::general_purpose::{GeneralPurpose, GeneralPurposeConfig};
use base64::engine::DecodePaddingMode;
use base64::Engine as _;
use gltf::json;

use super::error::{object_name, Fault, GltfErrorKind, Result};

/// Standard base64 that accepts data with or without its `=` padding (writers differ).
const BASE64: GeneralPurpose = GeneralPurpose::new(
    &base64::alphabet::STANDARD,
    GeneralPurposeConfig::new().with_decode_padding_mode(DecodePaddingMode::Indifferent),
);

/// Percent-decodes a URI reference (RFC 3986): "%20" becomes a space; a '%' not followed by two
/// hex digits is kept as it is.
pub(crate) fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// For messages: a data URI is shown by its media type only, never its payload.
pub(crate) fn describe_uri(uri: &str) -> String {
    if let Some(rest) = uri.strip_prefix("data:") {
        let header = rest.split(',').next().unwrap_or("");
        format!(
            "data URI ({})",
            if header.is_empty() { "no type" } else { header }
        )
    } else {
        format!("'{uri}'")
    }
}

/// Reads what a URI refers to: a data URI's payload, or a file relative to `base` (the folder of
/// the glTF file). The error is a message without the object, for the caller to place.
pub(crate) fn read_uri(uri: &str, base: &Path) -> std::result::Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let Some((header, payload)) = rest.split_once(',') else {
            return Err("data URI has no ',' before its data".into());
        };
        return if header.ends_with(";base64") {
            BASE64
                .decode(payload.trim())
                .map_err(|e| format!("data URI is not valid base64: {e}"))
        } else {
            Ok(percent_decode(payload).into_bytes())
        };
    }
    if let Some((scheme, _)) = uri.split_once(':') {
        // A one-letter "scheme" is a Windows drive; anything longer is a real URL.
        if scheme.len() > 1
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        {
            return Err(format!(
                "URI {} has a scheme ('{scheme}:'); only relative paths and data URIs are supported",
                describe_uri(uri)
            ));
        }
    }
    let path = base.join(percent_decode(uri));
    std::fs::read(&path).map_err(|e| {
        format!(
            "cannot read {} ({}): {e}",
            describe_uri(uri),
            path.display()
        )
    })
}

/// Every buffer's bytes, each exactly its byteLength long.
pub(crate) fn load_buffers(
    root: &json::Root,
    base: &Path,
    mut blob: Option<Vec<u8>>,
) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::with_capacity(root.buffers.len());
    for (i, buffer) in root.buffers.iter().enumerate() {
        let object = object_name("buffer", i, buffer.name.as_deref());
        let fail = |message: String| Fault::new(GltfErrorKind::Buffer, object.clone(), message);
        let length = usize::try_from(buffer.byte_length.0)
            .map_err(|_| fail(format!("byteLength {} is too large", buffer.byte_length.0)))?;
        let (mut data, source) = match &buffer.uri {
            Some(uri) => (read_uri(uri, base).map_err(fail)?, describe_uri(uri)),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("my%20file%2Ebin"), "my file.bin");
        assert_eq!(percent_decode("100%"), "100%");
        assert_eq!(percent_decode("a%2"), "a%2");
        assert_eq!(percent_decode("a%zzb"), "a%zzb");
        assert_eq!(percent_decode("%C3%A9t%C3%A9.png"), "été.png");
    }

    #[test]
    fn data_uris() {
        let base = Path::new(".");
        assert_eq!(
            read_uri("data:application/octet-stream;base64,AAEC", base).unwrap(),
            [0, 1, 2]
        );
        assert_eq!(read_uri("data:;base64,AAE", base).unwrap(), [0, 1]);
        assert_eq!(read_uri("data:,a%20b", base).unwrap(), b"a b");
        assert!(read_uri("data:;base64,@@@", base)
            .unwrap_err()
            .contains("not valid base64"));
        assert!(read_uri("https://example.com/x.bin", base)
            .unwrap_err()
            .contains("scheme"));
    }
}
