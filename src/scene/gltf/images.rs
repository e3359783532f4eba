//! Images: PNG, JPEG and KTX2 (KHR_texture_basisu, see `basisu.rs`) from files, data URIs or
//! buffer views, decoded to RGBA8 in parallel. A header's claimed size is checked (at most
//! `MAX_IMAGE_DIMENSION` a side, and no more pixels than the file's bytes can encode, where the
//! format bounds that: not supercompressed KTX2, see `basisu::probe`) before the decoder
//! allocates anything for it.

use std::borrow::Cow;
use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use gltf::json;

use super::basisu;
use super::error::{object_name, Fault, GltfErrorKind, Result};
use super::uris::{describe_uri, read_uri, ModelFolder};
use crate::scene::texture::{check_claimed_size, DEFLATE_MAX_RATIO, MAX_IMAGE_DIMENSION};
use crate::scene::Image;

/// One image's encoded bytes (borrowed from its buffer, or read from its URI) and where they
/// came from (for messages).
struct Encoded<'a> {
    object: String,
    name: String,
    source: String,
    mime: Option<String>,
    bytes: Cow<'a, [u8]>,
}

/// The name an image gets in the scene: its own, else its file's, else "image N".
fn image_name(img: &json::Image, i: usize) -> String {
    img.name.clone().unwrap_or_else(|| match &img.uri {
        Some(u) if !u.starts_with("data:") => u.clone(),
        _ => format!("image {i}"),
    })
}

fn encoded<'a>(
    root: &json::Root,
    buffers: &'a [Vec<u8>],
    folder: ModelFolder,
    i: usize,
) -> Result<Encoded<'a>> {
    let img = &root.images[i];
    let object = object_name("image", i, img.name.as_deref());
    let fail = |m: String| Fault::new(GltfErrorKind::Image, object.clone(), m);
    let mime = img.mime_type.as_ref().map(|m| m.0.clone());
    let (source, bytes) = match (&img.uri, img.buffer_view) {
        (Some(uri), _) => (
            describe_uri(uri),
            Cow::Owned(read_uri(uri, folder).map_err(fail)?),
        ),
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
            (source, Cow::Borrowed(bytes))
        }
        (None, None) => return Err(fail("has neither a uri nor a buffer view".into())),
    };
    Ok(Encoded {
        name: image_name(img, i),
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

/// How an image is encoded: what the image crate reads, or KTX2 with Basis Universal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Codec {
    Raster(image::ImageFormat),
    Ktx2,
}

/// A PNG's, JPEG's or KTX2's codec and the size its header claims, checked against
/// [`MAX_IMAGE_DIMENSION`] and against what the file's bytes can hold, so a forged header
/// costs an error, not an allocation of its claimed size.
fn probe(e: &Encoded) -> Result<(Codec, u32, u32)> {
    let fail = |m: String| Fault::new(GltfErrorKind::Image, e.object.clone(), m);
    if basisu::is_ktx2(&e.bytes) || e.mime.as_deref() == Some("image/ktx2") {
        let (w, h, min_bytes) =
            basisu::probe(&e.bytes).map_err(|m| fail(format!("{}: {m}", e.source)))?;
        let (w64, h64) = (u64::from(w), u64::from(h));
        check_claimed_size("KTX2 header", w64, h64, e.bytes.len() as u64, |_, _| {
            min_bytes
        })
        .map_err(|m| fail(format!("{}: {m}", e.source)))?;
        return Ok((Codec::Ktx2, w, h));
    }
    probe_raster(e).map(|(f, w, h)| (Codec::Raster(f), w, h))
}

fn probe_raster(e: &Encoded) -> Result<(image::ImageFormat, u32, u32)> {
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
                "{}: is {} image; glTF textures are PNG, JPEG or KTX2 (KHR_texture_basisu)",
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
    Ok((format, width, height))
}

/// Decodes an image [`probe`] accepted, at most the size it checked.
fn decode(e: Encoded, codec: Codec, width: u32, height: u32) -> Result<Image> {
    let format = match codec {
        Codec::Raster(f) => f,
        Codec::Ktx2 => {
            let (width, height, pixels) = basisu::decode(&e.bytes).map_err(|m| {
                Fault::new(
                    GltfErrorKind::Image,
                    e.object.clone(),
                    format!("{}: {m}", e.source),
                )
            })?;
            return Ok(Image {
                name: e.name,
                width,
                height,
                pixels,
            });
        }
    };
    let fail = |m: String| Fault::new(GltfErrorKind::Image, e.object.clone(), m);
    let name = format_name(format);
    let reader = || image::ImageReader::with_format(std::io::Cursor::new(&e.bytes[..]), format);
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

/// Half the machine's memory (MemTotal in /proc/meminfo), else 16 GiB: the most that the
/// decoded images of one file may take together.
fn images_budget() -> u64 {
    crate::process_memory::machine_total().map_or(16 << 30, |t| t / 2)
}

fn gib(bytes: u64) -> String {
    format!("{:.1} GiB", bytes as f64 / f64::from(1u32 << 30))
}

/// Every image of the file, index for index, and for each the image that textures should use
/// (itself, or the first image with the same source or the same bytes). Only images that some
/// texture uses (`used`) are read and decoded, each distinct one once: the others are left
/// empty (0 x 0), so a file cannot multiply its memory by naming the same bytes many times.
/// The decoded total is checked against [`images_budget`] from the headers, before decoding.
/// Decoding runs on all cores; the first failing image (lowest index) is the error reported.
pub(crate) fn load_images(
    root: &json::Root,
    buffers: &[Vec<u8>],
    folder: ModelFolder,
    used: &[bool],
) -> Result<(Vec<Image>, Vec<u32>)> {
    let n = root.images.len();
    let mut images: Vec<Image> = root
        .images
        .iter()
        .enumerate()
        .map(|(i, img)| Image {
            name: image_name(img, i),
            ..Image::default()
        })
        .collect();
    let mut canonical: Vec<u32> = (0..n as u32).collect();
    // Images to decode: (index, bytes, format, width, height).
    let mut jobs: Vec<(usize, Encoded, Codec, u32, u32)> = Vec::new();
    let mut by_uri: HashMap<&str, usize> = HashMap::new();
    let mut by_content: HashMap<(usize, u64), Vec<usize>> = HashMap::new();
    let (mut total, budget) = (0u64, images_budget());
    for (i, img) in root.images.iter().enumerate() {
        if !used.get(i).copied().unwrap_or(false) {
            log::debug!(
                "{}: no texture uses it; not decoded",
                object_name("image", i, img.name.as_deref())
            );
            continue;
        }
        let external = img.uri.as_deref().filter(|u| !u.starts_with("data:"));
        if let Some(&first) = external.and_then(|u| by_uri.get(u)) {
            canonical[i] = canonical[first];
            continue;
        }
        let e = encoded(root, buffers, folder, i)?;
        let key = (e.bytes.len(), xxhash_rust::xxh3::xxh3_64(&e.bytes));
        let same = by_content.get(&key).and_then(|candidates| {
            candidates
                .iter()
                .find(|&&j| jobs.iter().any(|job| job.0 == j && job.1.bytes == e.bytes))
        });
        if let Some(&first) = same {
            canonical[i] = first as u32;
            continue;
        }
        if let Some(u) = external {
            by_uri.insert(u, i);
        }
        let (format, width, height) = probe(&e)?;
        total = total.saturating_add(4 * u64::from(width) * u64::from(height));
        if total > budget {
            return Err(Fault::new(
                GltfErrorKind::Image,
                e.object.clone(),
                format!(
                    "{}: with it the file's images decode to {} of RGBA8 ({} images), more than half this machine's memory ({})",
                    e.source,
                    gib(total),
                    jobs.len() + 1,
                    gib(budget)
                ),
            ));
        }
        by_content.entry(key).or_default().push(i);
        jobs.push((i, e, format, width, height));
    }
    let count = jobs.len();
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(count);
    let indices: Vec<usize> = jobs.iter().map(|j| j.0).collect();
    let results: Vec<Result<Image>> = if threads <= 1 {
        jobs.into_iter()
            .map(|(_, e, f, w, h)| decode(e, f, w, h))
            .collect()
    } else {
        type Job<'a> = (usize, Encoded<'a>, Codec, u32, u32);
        let work: Vec<Mutex<Option<Job>>> = jobs.into_iter().map(|j| Mutex::new(Some(j))).collect();
        let results: Vec<Mutex<Option<Result<Image>>>> =
            (0..count).map(|_| Mutex::new(None)).collect();
        let next = AtomicUsize::new(0);
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= count {
                        break;
                    }
                    let job = work[k].lock().map(|mut g| g.take()).unwrap_or(None);
                    if let Some((_, e, f, w, h)) = job {
                        let r = decode(e, f, w, h);
                        if let Ok(mut slot) = results[k].lock() {
                            *slot = Some(r);
                        }
                    }
                });
            }
        });
        results
            .into_iter()
            .zip(&indices)
            .map(|(r, &i)| {
                r.into_inner().ok().flatten().unwrap_or_else(|| {
                    Err(Fault::new(
                        GltfErrorKind::Image,
                        format!("image {i}"),
                        "decoding failed (the decoder thread stopped)",
                    ))
                })
            })
            .collect()
    };
    for (r, i) in results.into_iter().zip(indices) {
        images[i] = r?;
    }
    Ok((images, canonical))
}
