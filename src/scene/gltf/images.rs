//! Images: PNG and JPEG from files, data URIs or buffer views, decoded to RGBA8 in parallel.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use gltf::json;

use super::buffers::{describe_uri, read_uri};
use super::error::{object_name, Fault, GltfErrorKind, Result};
use crate::scene::Image;

/// One image's encoded bytes and where they came from (for messages).
struct Encoded {
    object: String,
    name: String,
    source: String,
    mime: Option<String>,
    bytes: Vec<u8>,
}

fn encoded(root: &json::Root, buffers: &[Vec<u8>], base: &Path, i: usize) -> Result<Encoded> {
    let img = &root.images[i];
    let object = object_name("image", i, img.name.as_deref());
    let fail = |m: String| Fault::new(GltfErrorKind::Image, object.clone(), m);
    let mime = img.mime_type.as_ref().map(|m| m.0.clone());
    let (source, bytes) = match (&img.uri, img.buffer_view) {
        (Some(uri), _) => (describe_uri(uri), read_uri(uri, base).map_err(fail)?),
        (None, Some(v)) => {
            let source = format!("buffer view {}", v.value());
            let view = root
                .buffer_views
                .get(v.value())
                .ok_or_else(|| fail(format!("{source} does not exist")))?;
            let b = view.buffer.value();
            let buffer = buffers
                .get(b)
                .ok_or_else(|| fail(format!("{source}: buffer {b} does not exist")))?;
            let start = view.byte_offset.map_or(0, |o| o.0);
            let end = start.saturating_add(view.byte_length.0);
            let bytes = buffer
                .get(start as usize..end.min(usize::MAX as u64) as usize)
                .filter(|_| end <= buffer.len() as u64)
                .ok_or_else(|| {
                    fail(format!(
                        "{source} reads past the end of buffer {b}: bytes {start}..{end}, the buffer has {}",
                        buffer.len()
                    ))
                })?;
            (source, bytes.to_vec())
        }
        (None, None) => return Err(fail("has neither a uri nor a buffer view".into())),
    };
    Ok(Encoded {
        name: img.name.clone().unwrap_or_else(|| match &img.uri {
            Some(u) if !u.starts_with("data:") => u.clone(),
            _ => format!("image {i}"),
        }),
        object,
        source,
        mime,
        bytes,
    })
}

fn decode(e: Encoded) -> Result<Image> {
    let fail = |m: String| Fault::new(GltfErrorKind::Image, e.object.clone(), m);
    let format = match e.mime.as_deref() {
        Some("image/png") => Some(image::ImageFormat::Png),
        Some("image/jpeg") => Some(image::ImageFormat::Jpeg),
        _ => None,
    };
    let guessed = image::guess_format(&e.bytes).ok();
    // The bytes win over a wrong mimeType; an unrecognisable file is tried as what it claims.
    let decoded = match guessed.or(format) {
        Some(f) => image::load_from_memory_with_format(&e.bytes, f),
        None => image::load_from_memory(&e.bytes),
    }
    .map_err(|err| fail(format!("{}: cannot decode: {err}", e.source)))?;
    let rgba = decoded.into_rgba8();
    let (width, height) = rgba.dimensions();
    if width == 0 || height == 0 {
        return Err(fail(format!("{}: the image is empty", e.source)));
    }
    Ok(Image {
        name: e.name,
        width,
        height,
        pixels: rgba.into_raw(),
    })
}

/// Every image of the file, index for index. Decoding runs on all cores; the first failing
/// image (lowest index) is the error reported.
pub(crate) fn load_images(
    root: &json::Root,
    buffers: &[Vec<u8>],
    base: &Path,
) -> Result<Vec<Image>> {
    let encoded = (0..root.images.len())
        .map(|i| encoded(root, buffers, base, i))
        .collect::<Result<Vec<_>>>()?;
    let n = encoded.len();
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(n);
    if threads <= 1 {
        return encoded.into_iter().map(decode).collect();
    }
    let work: Vec<Mutex<Option<Encoded>>> =
        encoded.into_iter().map(|e| Mutex::new(Some(e))).collect();
    let results: Vec<Mutex<Option<Result<Image>>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= n {
                    break;
                }
                let job = work[i].lock().map(|mut g| g.take()).unwrap_or(None);
                if let Some(job) = job {
                    let r = decode(job);
                    if let Ok(mut slot) = results[i].lock() {
                        *slot = Some(r);
                    }
                }
            });
        }
    });
    results
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.into_inner().ok().flatten().unwrap_or_else(|| {
                Err(Fault::new(
                    GltfErrorKind::Image,
                    format!("image {i}"),
                    "decoding failed (the decoder thread stopped)",
                ))
            })
        })
        .collect()
}
