//! EXT_meshopt_compression and KHR_meshopt_compression: buffer views whose bytes are the
//! meshoptimizer codec's, decoded once at load into buffers of their own, so that every
//! accessor reads them as it reads any view.
//!
//! A compressed view names its compressed bytes (a range of some buffer) in its extension, and
//! keeps `buffer`, `byteOffset` and `byteLength` for the uncompressed bytes, usually in a
//! fallback buffer that has no data (`"fallback": true`, no uri). After [`decompress`] each
//! such view points at a new buffer holding its decoded bytes; a view that still reads a
//! data-less fallback buffer is an error naming both.

use gltf::json;
use gltf::json::Value;

use super::error::{object_name, Fault, GltfErrorKind, Result};

/// The two names of the extension: EXT is meshoptimizer's; KHR (2025) is the same bitstream,
/// with the v1 vertex codec and the COLOR filter added. The decoder reads both versions, and
/// COLOR is accepted under either name (leniently: EXT defines four filters).
pub(crate) const NAMES: [&str; 2] = ["EXT_meshopt_compression", "KHR_meshopt_compression"];

/// The extension object of a buffer or buffer view, under either name.
fn extension(others: Option<&serde_json::Map<String, Value>>) -> Option<&Value> {
    let others = others?;
    NAMES.iter().find_map(|n| others.get(*n))
}

/// Whether a buffer is a meshopt fallback with no data of its own (no uri), standing for the
/// decoded bytes of the views that name it. A fallback with a uri holds those bytes
/// uncompressed, for readers without the extension, and is read like any buffer.
pub(crate) fn is_dataless_fallback(buffer: &json::Buffer) -> bool {
    if buffer.uri.is_some() {
        return false;
    }
    let ext = extension(buffer.extensions.as_ref().map(|e| &e.others));
    ext.and_then(|e| e.get("fallback"))
        .and_then(Value::as_bool)
        .unwrap_or(false)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Attributes,
    Triangles,
    Indices,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Filter {
    None,
    Octahedral,
    Quaternion,
    Exponential,
    Color,
}

/// One compressed view's extension, checked.
struct Compressed {
    buffer: usize,
    offset: u64,
    length: u64,
    stride: usize,
    count: usize,
    mode: Mode,
    filter: Filter,
}

fn field_u64(ext: &Value, name: &str, default: Option<u64>) -> std::result::Result<u64, String> {
    match ext.get(name) {
        None => default.ok_or_else(|| format!("has no {name}")),
        Some(v) => v
            .as_u64()
            .ok_or_else(|| format!("{name} {v} is not a non-negative integer")),
    }
}

fn parse(ext: &Value) -> std::result::Result<Compressed, String> {
    let mode = match ext.get("mode").and_then(Value::as_str) {
        Some("ATTRIBUTES") => Mode::Attributes,
        Some("TRIANGLES") => Mode::Triangles,
        Some("INDICES") => Mode::Indices,
        Some(other) => {
            return Err(format!(
                "mode '{other}' is not ATTRIBUTES, TRIANGLES or INDICES"
            ))
        }
        None => return Err("has no mode".into()),
    };
    let filter = match ext.get("filter").and_then(Value::as_str) {
        None | Some("NONE") => Filter::None,
        Some("OCTAHEDRAL") => Filter::Octahedral,
        Some("QUATERNION") => Filter::Quaternion,
        Some("EXPONENTIAL") => Filter::Exponential,
        Some("COLOR") => Filter::Color,
        Some(other) => return Err(format!("filter '{other}' is not a meshopt filter")),
    };
    let stride = field_u64(ext, "byteStride", None)?;
    let count = field_u64(ext, "count", None)?;
    let stride_ok = match mode {
        Mode::Attributes => stride > 0 && stride % 4 == 0 && stride <= 256,
        Mode::Triangles | Mode::Indices => stride == 2 || stride == 4,
    };
    if !stride_ok {
        return Err(format!(
            "byteStride {stride} is not allowed in mode {mode:?} (attributes: a multiple of 4 up to 256; indices: 2 or 4)"
        ));
    }
    if mode == Mode::Triangles && count % 3 != 0 {
        return Err(format!(
            "count {count} of a TRIANGLES view is not a multiple of 3"
        ));
    }
    let filter_ok = match filter {
        Filter::None => true,
        _ if mode != Mode::Attributes => false,
        Filter::Octahedral | Filter::Color => stride == 4 || stride == 8,
        Filter::Quaternion => stride == 8,
        Filter::Exponential => true,
    };
    if !filter_ok {
        return Err(format!(
            "filter {filter:?} does not apply to byteStride {stride} in mode {mode:?}"
        ));
    }
    Ok(Compressed {
        buffer: field_u64(ext, "buffer", None)? as usize,
        offset: field_u64(ext, "byteOffset", Some(0))?,
        length: field_u64(ext, "byteLength", None)?,
        stride: stride as usize,
        count: usize::try_from(count).map_err(|_| format!("count {count} is too large"))?,
        mode,
        filter,
    })
}

/// Whether `len` compressed bytes can hold what `c` claims, by the decoders' own first checks
/// (meshoptimizer 1.3: indexcodec.cpp's minimum sizes; a vertex block of at most 8 KiB costs
/// at least a control byte per 4 bytes of stride, so attributes compress at most 1024:1), so a
/// stream too short for its count fails before `count * stride` bytes are allocated.
fn plausible(c: &Compressed, len: usize) -> bool {
    let size = c.count as u128 * c.stride as u128;
    match c.mode {
        Mode::Triangles => len >= 1 + c.count / 3 + 16,
        Mode::Indices => len >= 1 + c.count + 4,
        Mode::Attributes => size <= 1024 * len as u128,
    }
}

/// The meshoptimizer decoders, writing exactly `count * stride` bytes.
fn decode(c: &Compressed, src: &[u8]) -> std::result::Result<Vec<u8>, String> {
    use meshopt::ffi;
    if !plausible(c, src.len()) {
        return Err(format!(
            "{} compressed bytes cannot hold {} elements of {} bytes in mode {:?}: the stream is truncated or its count is wrong",
            src.len(),
            c.count,
            c.stride,
            c.mode
        ));
    }
    let size = c.count * c.stride;
    // The decoders are safe on untrusted input (they stop at `src`'s end and write at most
    // `count * stride` bytes): a wrong stream gives an error code or wrong values, never a
    // write past `out`.
    let mut out = vec![0u8; size];
    let dst = out.as_mut_ptr().cast();
    let code = unsafe {
        match c.mode {
            Mode::Attributes => {
                ffi::meshopt_decodeVertexBuffer(dst, c.count, c.stride, src.as_ptr(), src.len())
            }
            Mode::Triangles => {
                ffi::meshopt_decodeIndexBuffer(dst, c.count, c.stride, src.as_ptr(), src.len())
            }
            Mode::Indices => {
                ffi::meshopt_decodeIndexSequence(dst, c.count, c.stride, src.as_ptr(), src.len())
            }
        }
    };
    if code != 0 {
        return Err(format!(
            "the {:?} stream does not decode (meshoptimizer error {code})",
            c.mode
        ));
    }
    // The filters rewrite each of the `count` elements of `stride` bytes in place.
    unsafe {
        match c.filter {
            Filter::None => {}
            Filter::Octahedral => ffi::meshopt_decodeFilterOct(dst, c.count, c.stride),
            Filter::Quaternion => ffi::meshopt_decodeFilterQuat(dst, c.count, c.stride),
            Filter::Exponential => ffi::meshopt_decodeFilterExp(dst, c.count, c.stride),
            Filter::Color => ffi::meshopt_decodeFilterColor(dst, c.count, c.stride),
        }
    }
    Ok(out)
}

/// Decodes every compressed view into a buffer of its own (appended to `buffers`) and points
/// the view at it. `budget` caps the decoded bytes of the whole file, since a view's count is
/// the file's claim and the compressed stream can be far smaller than what it decodes to.
/// Returns the bytes decoded.
pub(crate) fn decompress(
    root: &mut json::Root,
    buffers: &mut Vec<Vec<u8>>,
    budget: u64,
) -> Result<u64> {
    let mut total = 0u64;
    for v in 0..root.buffer_views.len() {
        let view = &root.buffer_views[v];
        let object = object_name("buffer view", v, view.name.as_deref());
        let Some(ext) = extension(view.extensions.as_ref().map(|e| &e.others)) else {
            continue;
        };
        let fail = |m: String| Fault::new(GltfErrorKind::Accessor, object.clone(), m);
        let c = parse(ext).map_err(|m| fail(format!("meshopt compression: {m}")))?;
        let size = (c.count as u64).saturating_mul(c.stride as u64);
        if size != view.byte_length.0 {
            return Err(fail(format!(
                "meshopt compression: count {} x byteStride {} is {size} bytes, but the view's byteLength is {}",
                c.count, c.stride, view.byte_length.0
            )));
        }
        if view.byte_stride.is_some_and(|s| s.0 != c.stride) {
            return Err(fail(format!(
                "meshopt compression: byteStride {} differs from the view's {}",
                c.stride,
                view.byte_stride.map_or(0, |s| s.0)
            )));
        }
        total = total.saturating_add(size);
        if total > budget {
            return Err(fail(format!(
                "meshopt compression: the file's compressed views decode to {total} bytes, more than half this machine's memory ({budget})"
            )));
        }
        let src = buffers.get(c.buffer).ok_or_else(|| {
            fail(format!(
                "meshopt compression: buffer {} does not exist",
                c.buffer
            ))
        })?;
        let end = c.offset.saturating_add(c.length);
        let src = usize::try_from(c.offset)
            .ok()
            .zip(usize::try_from(end).ok())
            .and_then(|(s, e)| src.get(s..e))
            .ok_or_else(|| {
                fail(format!(
                    "meshopt compression reads past the end of buffer {}: bytes {}..{end}, the buffer has {}",
                    c.buffer,
                    c.offset,
                    src.len()
                ))
            })?;
        let decoded = decode(&c, src).map_err(|m| fail(format!("meshopt compression: {m}")))?;
        let b = super::buffers::push_decoded(root, buffers, decoded);
        let view = &mut root.buffer_views[v];
        view.buffer = json::Index::new(b);
        view.byte_offset = Some(json::validation::USize64(0));
    }
    for (v, view) in root.buffer_views.iter().enumerate() {
        let b = view.buffer.value();
        // Left empty by load_buffers (a GLB's buffer 0 flagged as a fallback has its chunk).
        let empty = buffers.get(b).is_some_and(Vec::is_empty);
        if empty && root.buffers.get(b).is_some_and(is_dataless_fallback) {
            return Err(Fault::new(
                GltfErrorKind::Accessor,
                object_name("buffer view", v, view.name.as_deref()),
                format!(
                    "reads buffer {b}, a meshopt fallback buffer with no data, but is not compressed itself"
                ),
            ));
        }
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A root with one buffer (`stream`) and one view compressed by `ext`, decompressed.
    fn decompressed(stream: &[u8], ext: serde_json::Value, size: usize) -> Result<Vec<u8>> {
        let doc = serde_json::json!({
            "asset": {"version": "2.0"},
            "buffers": [{"byteLength": stream.len()}, {"byteLength": size, "extensions": {"EXT_meshopt_compression": {"fallback": true}}}],
            "bufferViews": [{"buffer": 1, "byteLength": size, "extensions": {"EXT_meshopt_compression": ext}}],
        });
        let mut root: json::Root = serde_json::from_value(doc).expect("root");
        let mut buffers = vec![stream.to_vec(), Vec::new()];
        decompress(&mut root, &mut buffers, 1 << 30)?;
        let b = root.buffer_views[0].buffer.value();
        Ok(buffers[b].clone())
    }

    #[test]
    fn index_sequences_round_trip() {
        let indices: Vec<u32> = vec![0, 1, 2, 2, 1, 3, 7, 7, 7, 100, 5, 4];
        let stream = meshopt::encode_index_sequence(&indices, 101).expect("encode");
        let ext = serde_json::json!({"buffer": 0, "byteLength": stream.len(), "byteStride": 4, "count": indices.len(), "mode": "INDICES"});
        let out = decompressed(&stream, ext, indices.len() * 4)
            .unwrap_or_else(|e| panic!("{}", e.message));
        assert_eq!(bytemuck::cast_slice::<u8, u32>(&out), &indices[..]);
    }

    #[test]
    fn the_color_filter_round_trips_within_its_step() {
        // 8-bit YCoCg: RGB within a few 255ths, alpha (7 bits) within 2/127.
        let colors: Vec<[f32; 4]> = (0..64)
            .map(|i| {
                let t = i as f32 / 63.0;
                [t, 1.0 - t, (t * 7.0).fract(), 0.5 + 0.5 * t]
            })
            .collect();
        let mut filtered = vec![[0u8; 4]; colors.len()];
        unsafe {
            meshopt::ffi::meshopt_encodeFilterColor(
                filtered.as_mut_ptr().cast(),
                colors.len(),
                4,
                8,
                colors.as_ptr().cast(),
            );
        }
        let stream = meshopt::encode_vertex_buffer(&filtered).expect("encode");
        let ext = serde_json::json!({"buffer": 0, "byteLength": stream.len(), "byteStride": 4, "count": colors.len(), "mode": "ATTRIBUTES", "filter": "COLOR"});
        let out = decompressed(&stream, ext, colors.len() * 4)
            .unwrap_or_else(|e| panic!("{}", e.message));
        for (c, d) in colors.iter().zip(out.chunks_exact(4)) {
            for k in 0..4 {
                let got = f32::from(d[k]) / 255.0;
                assert!(
                    (got - c[k]).abs() <= 3.0 / 127.0,
                    "{c:?} came back as {d:?}"
                );
            }
        }
        // Without the filter the bytes are YCoCg, not the colours.
        let ext = serde_json::json!({"buffer": 0, "byteLength": stream.len(), "byteStride": 4, "count": colors.len(), "mode": "ATTRIBUTES"});
        let raw = decompressed(&stream, ext, colors.len() * 4)
            .unwrap_or_else(|e| panic!("{}", e.message));
        assert_ne!(raw, out);
    }

    #[test]
    fn a_count_the_stream_cannot_hold_fails_before_allocating_it() {
        let stream = meshopt::encode_index_sequence(&[0u32, 1, 2], 3).expect("encode");
        // 128M indices (512 MiB, within the budget) claimed for a few bytes: refused by size,
        // not by a decode into 512 MiB.
        let count = 1usize << 27;
        let ext = serde_json::json!({"buffer": 0, "byteLength": stream.len(), "byteStride": 4, "count": count, "mode": "INDICES"});
        let e = decompressed(&stream, ext, count * 4).expect_err("decoded");
        assert!(e.message.contains("cannot hold"), "{}", e.message);
    }
}
