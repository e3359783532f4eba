//! Images: PNG and JPEG from files, data URIs or buffer views, decoded to RGBA8 in parallel. A
//! header's claimed size is checked (at most `MAX_IMAGE_DIMENSION` a side, and no more pixels
//! than the file's bytes can encode) before the decoder allocates anything for it.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use gltf::json;

use super::buffers::{describe_uri, read_uri};
use super::error::{object_name, Fault, GltfErrorKind, Result};
use crate::scene::texture::{check_claimed_size, DEFLATE_MAX_RATIO, MAX_IMAGE_DIMENSION};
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

/// The fewest bytes a PNG of `width` x `height` can be: its scanlines (a filter byte and the
/// packed samples of the IHDR's bit depth and colour type each) deflated at deflate's maximum
/// ratio.
fn png_min_bytes(bytes: &[u8], width: u64, height: u64) -> u64 {
    let depth = u64::from(bytes.get(24).copied().unwrap_or(1).max(1));
    let channels = match bytes.get(25) {
        Some(2) => 3,
        Some(4) => 2,
        Some(6) => 4,
        _ => 1,
    };
    let row = 1 + (width * channels * depth).div_ceil(8);
    (height * row).div_ceil(DEFLATE_MAX_RATIO)
}

/// The width and height of a PNG's IHDR (the first chunk, right after the signature).
fn png_ihdr_size(bytes: &[u8]) -> Option<(u64, u64)> {
    let ihdr = bytes.get(8..24)?;
    if &ihdr[4..8] != b"IHDR" {
        return None;
    }
    let w = u32::from_be_bytes([ihdr[8], ihdr[9], ihdr[10], ihdr[11]]);
    let h = u32::from_be_bytes([ihdr[12], ihdr[13], ihdr[14], ihdr[15]]);
    Some((u64::from(w), u64::from(h)))
}

/// The fewest bytes a JPEG of `width` x `height` can be: entropy coding spends at least a bit on
/// each 8x8 block of a component (its DC difference), and the most subsampled of components has
/// a sixteenth of the blocks of the full-resolution grid.
fn jpeg_min_bytes(width: u64, height: u64) -> u64 {
    (width.div_ceil(8) * height.div_ceil(8)).div_ceil(16 * 8)
}

fn format_name(f: image::ImageFormat) -> &'static str {
    match f {
        image::ImageFormat::Png => "PNG",
        image::ImageFormat::Jpeg => "JPEG",
        image::ImageFormat::Hdr => "Radiance HDR",
        image::ImageFormat::OpenExr => "OpenEXR",
        image::ImageFormat::WebP => "WebP",
        image::ImageFormat::Gif => "GIF",
        image::ImageFormat::Bmp => "BMP",
        image::ImageFormat::Tiff => "TIFF",
        image::ImageFormat::Tga => "TGA",
        image::ImageFormat::Dds => "DDS",
        image::ImageFormat::Ico => "ICO",
        image::ImageFormat::Avif => "AVIF",
        image::ImageFormat::Qoi => "QOI",
        _ => "non-PNG, non-JPEG",
    }
}

fn with_article(name: &str) -> String {
    let vowel = name.starts_with(['A', 'E', 'I', 'O', 'U']);
    format!("{} {name}", if vowel { "an" } else { "a" })
}

/// Decodes a PNG or JPEG after checking the size its header claims against
/// [`MAX_IMAGE_DIMENSION`] and against what the file's bytes can hold, so a forged header
/// costs an error, not an allocation of its claimed size.
fn decode(e: Encoded) -> Result<Image> {
    use image::ImageFormat;
    let fail = |m: String| Fault::new(GltfErrorKind::Image, e.object.clone(), m);
    let claimed = match e.mime.as_deref() {
        Some("image/png") => Some(ImageFormat::Png),
        Some("image/jpeg") => Some(ImageFormat::Jpeg),
        _ => None,
    };
    // The bytes win over a wrong mimeType; an unrecognisable file is tried as what it claims.
    let guessed = image::guess_format(&e.bytes);
    let format = match (guessed, claimed) {
        (Ok(f @ (ImageFormat::Png | ImageFormat::Jpeg)), _) => f,
        (Ok(other), _) => {
            return Err(fail(format!(
                "{}: is {} image; glTF textures are PNG or JPEG",
                e.source,
                with_article(format_name(other))
            )))
        }
        (Err(_), Some(f)) => f,
        // The image crate's words ("The image format could not be determined").
        (Err(err), None) => return Err(fail(format!("{}: cannot decode: {err}", e.source))),
    };
    let name = format_name(format);
    let min_bytes = |w, h| match format {
        ImageFormat::Png => png_min_bytes(&e.bytes, w, h),
        _ => jpeg_min_bytes(w, h),
    };
    // A PNG's size is read here first: the png crate refuses a huge IHDR against its own
    // memory limit, with a message ("Memory limit exceeded") that says neither size nor limit.
    if let Some((w, h)) = png_ihdr_size(&e.bytes).filter(|_| format == ImageFormat::Png) {
        check_claimed_size("PNG header", w, h, e.bytes.len() as u64, min_bytes)
            .map_err(|m| fail(format!("{}: {m}", e.source)))?;
    }
    let reader = || image::ImageReader::with_format(std::io::Cursor::new(&e.bytes[..]), format);
    let (width, height) = reader().into_dimensions().map_err(|err| {
        fail(format!(
            "{}: cannot decode: {err} (reading the {name} header)",
            e.source
        ))
    })?;
    check_claimed_size(
        &format!("{name} header"),
        u64::from(width),
        u64::from(height),
        e.bytes.len() as u64,
        min_bytes,
    )
    .map_err(|m| fail(format!("{}: {m}", e.source)))?;
    // The decoder's own limits, in case it allocates beyond the checked size: 8 bytes a pixel
    // (16-bit RGBA, the widest it decodes to) and some slack.
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_DIMENSION);
    limits.max_image_height = Some(MAX_IMAGE_DIMENSION);
    limits.max_alloc = Some(8 * u64::from(width) * u64::from(height) + (64 << 20));
    let mut reader = reader();
    reader.limits(limits);
    let decoded = reader.decode().map_err(|err| {
        fail(format!(
            "{}: cannot decode: {err} (in the {name} data)",
            e.source
        ))
    })?;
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
