//! KHR_texture_basisu: KTX2 images holding Basis Universal data, transcoded at load to RGBA8
//! (the form every other texture takes, so sampling, mipmaps and colour spaces stay one path).
//!
//! Two payloads exist: ETC1S, supercompressed with BasisLZ (codebooks in the file's global data,
//! one slice of Huffman-coded blocks a level, a second slice for alpha), and UASTC, raw or
//! Zstandard-compressed. The `basis-universal` crate exposes Binomial's transcoder only for
//! `.basis` files (its KTX2 reader is not wrapped), and the two containers carry the same
//! codebooks, tables and slices, so level 0 is repacked here into a one-image `.basis` file and
//! transcoded by that. The layouts are those of basisu's `basisu_file_headers.h` (version 0x13)
//! and the KTX2 specification's section on BasisLZ global data.

use std::sync::Once;

use basis_universal::{TranscodeParameters, Transcoder, TranscoderTextureFormat};
use ktx2::{ColorModel, SupercompressionScheme};

/// The first 12 bytes of every KTX2 file.
pub(crate) const MAGIC: [u8; 12] = [
    0xAB, b'K', b'T', b'X', b' ', b'2', b'0', 0xBB, b'\r', b'\n', 0x1A, b'\n',
];

pub(crate) fn is_ktx2(bytes: &[u8]) -> bool {
    bytes.starts_with(&MAGIC)
}

/// basisu's transcoder tables, built once: its own guard is not thread-safe, and images
/// decode on several threads.
fn init() {
    static INIT: Once = Once::new();
    INIT.call_once(basis_universal::transcoder_init);
}

/// What a KTX2 file holds, as far as transcoding needs to know, with its level 0.
struct Parsed<'a> {
    width: u32,
    height: u32,
    payload: Payload<'a>,
}

enum Payload<'a> {
    Etc1s {
        endpoints: (u16, &'a [u8]),
        selectors: (u16, &'a [u8]),
        tables: &'a [u8],
        rgb: &'a [u8],
        alpha: Option<&'a [u8]>,
    },
    Uastc {
        /// Level 0's blocks, zstd-compressed or not.
        data: &'a [u8],
        zstd: bool,
        alpha: bool,
    },
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

fn range(b: &[u8], start: u64, len: u64) -> Option<&[u8]> {
    let end = start.checked_add(len)?;
    b.get(usize::try_from(start).ok()?..usize::try_from(end).ok()?)
}

/// DFD channel ids of UASTC (Khronos Data Format 1.3, section 5.6.10) that carry alpha.
const UASTC_RGBA: u8 = 3;
const UASTC_RRRG: u8 = 5;

fn parse(bytes: &[u8]) -> Result<Parsed<'_>, String> {
    let reader = ktx2::Reader::new(bytes).map_err(|e| format!("not a valid KTX2 file: {e:?}"))?;
    let header = reader.header();
    if header.pixel_depth > 1 || header.layer_count > 1 || header.face_count != 1 {
        return Err(format!(
            "KTX2 holds a {} texture; glTF textures are single 2D images",
            if header.face_count != 1 {
                "cube map"
            } else if header.pixel_depth > 1 {
                "3D"
            } else {
                "array"
            }
        ));
    }
    if header.pixel_height == 0 {
        return Err("KTX2 holds a 1D texture; glTF textures are 2D".into());
    }
    let (width, height) = (header.pixel_width, header.pixel_height);
    // Level 0's entry of the level index (right after the 80-byte header: byte offset and
    // length, u64 each), and the global data, as slices of `bytes` rather than of `reader`;
    // `Reader::new` checked that they lie inside the file.
    let level0 = (|| range(bytes, u64_at(bytes, 80)?, u64_at(bytes, 88)?))()
        .ok_or("KTX2 file has no mip levels")?;
    let index = header.index;
    let global = range(bytes, index.sgd_byte_offset, index.sgd_byte_length)
        .ok_or("KTX2 supercompression global data lies outside the file")?;
    let model = reader.basic_dfd().and_then(|d| d.color_model);
    let scheme = header.supercompression_scheme;
    let payload = match (model, scheme, header.format) {
        (Some(ColorModel::ETC1S), Some(SupercompressionScheme::BasisLZ), None) => {
            etc1s(global, level0)?
        }
        (Some(ColorModel::UASTC), None | Some(SupercompressionScheme::Zstandard), None) => {
            let channel = reader
                .basic_dfd()
                .and_then(|d| d.sample_information.first())
                .map_or(0, |s| s.channel_type);
            Payload::Uastc {
                data: level0,
                zstd: scheme.is_some(),
                alpha: channel == UASTC_RGBA || channel == UASTC_RRRG,
            }
        }
        (_, _, Some(format)) => {
            return Err(format!(
                "KTX2 holds {format:?} texels; KHR_texture_basisu images are Basis Universal (ETC1S or UASTC, vkFormat UNDEFINED)"
            ))
        }
        (model, scheme, None) => {
            return Err(format!(
                "KTX2 holds colour model {model:?} with supercompression {scheme:?}; Basis Universal is ETC1S with BasisLZ, or UASTC raw or with Zstandard"
            ))
        }
    };
    Ok(Parsed {
        width,
        height,
        payload,
    })
}

/// ETC1S's codebooks and level 0's slices, from the BasisLZ global data: a 20-byte header, an
/// image descriptor (20 bytes) for each level x layer x face (level 0's first), then the
/// endpoint, selector and Huffman table data.
fn etc1s<'a>(global: &'a [u8], level0: &'a [u8]) -> Result<Payload<'a>, String> {
    let bad = |what: &str| format!("KTX2 BasisLZ global data is malformed ({what})");
    let endpoint_count = u16_at(global, 0).ok_or_else(|| bad("short header"))?;
    let selector_count = u16_at(global, 2).ok_or_else(|| bad("short header"))?;
    let lengths: Vec<u64> = (0..4)
        .map(|k| u32_at(global, 4 + 4 * k).map(u64::from))
        .collect::<Option<_>>()
        .ok_or_else(|| bad("short header"))?;
    let (endpoints_len, selectors_len, tables_len, extended_len) =
        (lengths[0], lengths[1], lengths[2], lengths[3]);
    // The descriptors fill what the header and the four data blocks leave.
    let data_len = endpoints_len + selectors_len + tables_len + extended_len;
    let descs_len = (global.len() as u64)
        .checked_sub(20 + data_len)
        .filter(|l| *l >= 20 && l % 20 == 0)
        .ok_or_else(|| bad("its lengths do not add up to its size"))?;
    let desc = |k: usize| u32_at(global, 20 + k * 4).map(u64::from);
    let flags = desc(0).ok_or_else(|| bad("no image descriptor"))?;
    if flags & 2 != 0 {
        return Err("KTX2 ETC1S level 0 is a video P-frame; glTF textures are still images".into());
    }
    let slice = |off: u64, len: u64, what: &str| {
        range(level0, off, len)
            .ok_or_else(|| format!("KTX2 ETC1S {what} slice lies outside level 0"))
    };
    let (rgb_off, rgb_len) = (desc(1).unwrap_or(0), desc(2).unwrap_or(0));
    let (alpha_off, alpha_len) = (desc(3).unwrap_or(0), desc(4).unwrap_or(0));
    let data = 20 + descs_len;
    Ok(Payload::Etc1s {
        endpoints: (
            endpoint_count,
            range(global, data, endpoints_len).ok_or_else(|| bad("endpoints"))?,
        ),
        selectors: (
            selector_count,
            range(global, data + endpoints_len, selectors_len).ok_or_else(|| bad("selectors"))?,
        ),
        tables: range(global, data + endpoints_len + selectors_len, tables_len)
            .ok_or_else(|| bad("tables"))?,
        rgb: slice(rgb_off, rgb_len, "colour")?,
        alpha: if alpha_len > 0 {
            Some(slice(alpha_off, alpha_len, "alpha")?)
        } else {
            None
        },
    })
}

/// basisu's CRC-16 (`basist::crc16`), which a `.basis` header carries for itself and its data.
fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = !0;
    for &b in bytes {
        let q = u16::from(b) ^ (crc >> 8);
        let k = (q >> 4) ^ q;
        crc = (crc << 8) ^ k ^ (k << 5) ^ (k << 12);
    }
    !crc
}

/// Little-endian fields of `n` bytes, as basisu's `packed_uint<n>`.
fn put(out: &mut Vec<u8>, value: u64, n: usize) {
    out.extend_from_slice(&value.to_le_bytes()[..n]);
}

const HEADER_SIZE: usize = 77;
const SLICE_DESC_SIZE: usize = 23;
const BASIS_VERSION: u64 = 0x13;
const FLAG_ETC1S: u64 = 1;
const FLAG_HAS_ALPHA_SLICES: u64 = 4;
const SLICE_HAS_ALPHA: u64 = 1;

/// A one-image, one-level `.basis` file holding `p`'s level 0.
fn basis_file(p: &Parsed, uastc_blocks: Option<&[u8]>) -> Result<Vec<u8>, String> {
    let (bx, by) = (p.width.div_ceil(4), p.height.div_ceil(4));
    if p.width > 0xFFFF || p.height > 0xFFFF {
        return Err(format!(
            "KTX2 image of {}x{} is too large",
            p.width, p.height
        ));
    }
    // (slice bytes, is alpha), and the codebooks (endpoint count, selector count, data blocks).
    let (slices, cb, tex_format, alpha): (Vec<(&[u8], bool)>, _, u64, bool) = match &p.payload {
        Payload::Etc1s {
            endpoints,
            selectors,
            tables,
            rgb,
            alpha,
        } => {
            let mut s = vec![(*rgb, false)];
            if let Some(a) = alpha {
                s.push((*a, true));
            }
            let cb = (
                endpoints.0,
                selectors.0,
                [endpoints.1, selectors.1, *tables],
            );
            (s, cb, 0, alpha.is_some())
        }
        Payload::Uastc { alpha, .. } => {
            let blocks = uastc_blocks.ok_or("UASTC blocks missing")?;
            (vec![(blocks, false)], (0, 0, [&[][..]; 3]), 1, *alpha)
        }
    };
    // The header's codebook sizes are 24-bit fields.
    if cb.2[..2].iter().any(|b| b.len() > 0xFF_FFFF) {
        return Err("KTX2 ETC1S codebooks are larger than a .basis file can hold".into());
    }
    let descs_at = HEADER_SIZE;
    let mut at = descs_at + SLICE_DESC_SIZE * slices.len();
    let mut offsets = [0usize; 3];
    for (k, block) in cb.2.iter().enumerate() {
        offsets[k] = if block.is_empty() { 0 } else { at };
        at += block.len();
    }
    let mut out = Vec::with_capacity(at + slices.iter().map(|s| s.0.len()).sum::<usize>());
    put(&mut out, 0x4273, 2); // 'B' << 8 | 's'
    put(&mut out, BASIS_VERSION, 2);
    put(&mut out, HEADER_SIZE as u64, 2);
    put(&mut out, 0, 2); // header CRC, below
    put(&mut out, 0, 4); // data size, below
    put(&mut out, 0, 2); // data CRC, below
    put(&mut out, slices.len() as u64, 3);
    put(&mut out, 1, 3); // images
    put(&mut out, tex_format, 1);
    // basisu sets the alpha flag for UASTC too when a slice has alpha (it is one slice there).
    let flags = match tex_format {
        0 => FLAG_ETC1S,
        _ => 0,
    } | if alpha { FLAG_HAS_ALPHA_SLICES } else { 0 };
    put(&mut out, flags, 2);
    put(&mut out, 0, 1); // 2D
    put(&mut out, 0, 3); // us per frame
    put(&mut out, 0, 4); // reserved
    put(&mut out, 0, 4); // userdata0
    put(&mut out, 0, 4); // userdata1
    put(&mut out, u64::from(cb.0), 2);
    put(&mut out, offsets[0] as u64, 4);
    put(&mut out, cb.2[0].len() as u64, 3);
    put(&mut out, u64::from(cb.1), 2);
    put(&mut out, offsets[1] as u64, 4);
    put(&mut out, cb.2[1].len() as u64, 3);
    put(&mut out, offsets[2] as u64, 4);
    put(&mut out, cb.2[2].len() as u64, 4);
    put(&mut out, descs_at as u64, 4);
    put(&mut out, 0, 4); // extended
    put(&mut out, 0, 4);
    debug_assert_eq!(out.len(), HEADER_SIZE);
    let mut slice_at = at;
    for (data, is_alpha) in &slices {
        put(&mut out, 0, 3); // image 0
        put(&mut out, 0, 1); // level 0
        let has_alpha = *is_alpha || (tex_format == 1 && alpha);
        put(&mut out, if has_alpha { SLICE_HAS_ALPHA } else { 0 }, 1);
        put(&mut out, u64::from(p.width), 2);
        put(&mut out, u64::from(p.height), 2);
        put(&mut out, u64::from(bx), 2);
        put(&mut out, u64::from(by), 2);
        put(&mut out, slice_at as u64, 4);
        put(&mut out, data.len() as u64, 4);
        put(&mut out, u64::from(crc16(data)), 2);
        slice_at += data.len();
    }
    for block in cb.2 {
        out.extend_from_slice(block);
    }
    for (data, _) in &slices {
        out.extend_from_slice(data);
    }
    let data_size = out.len() - HEADER_SIZE;
    if data_size > u32::MAX as usize {
        return Err("KTX2 level 0 is too large for the transcoder".into());
    }
    out[8..12].copy_from_slice(&(data_size as u32).to_le_bytes());
    let data_crc = crc16(&out[HEADER_SIZE..]);
    out[12..14].copy_from_slice(&data_crc.to_le_bytes());
    let header_crc = crc16(&out[8..HEADER_SIZE]);
    out[6..8].copy_from_slice(&header_crc.to_le_bytes());
    Ok(out)
}

/// The width and height a KTX2 file claims, once its payload is known to be transcodable, and
/// the fewest bytes that can hold its level 0: UASTC stores 16 bytes a 4x4 block uncompressed.
/// BasisLZ and Zstandard have no useful bound (their run lengths are unbounded, so a flat image
/// compresses to almost nothing): a small file may claim up to the size limit, and only the
/// images' memory budget holds it. What it costs is what a genuine image of that size costs: a
/// Zstandard stream that ends early fails before anything of the claimed size is allocated;
/// ETC1S allocates the RGBA output before its slices decode.
pub(crate) fn probe(bytes: &[u8]) -> Result<(u32, u32, u64), String> {
    let p = parse(bytes)?;
    let min_bytes = match p.payload {
        Payload::Uastc { zstd: false, .. } => {
            u64::from(p.width.div_ceil(4)) * u64::from(p.height.div_ceil(4)) * 16
        }
        _ => 0,
    };
    Ok((p.width, p.height, min_bytes))
}

/// Level 0 as RGBA8, `width * height * 4` bytes, rows top to bottom (KTX2's glTF profile
/// stores images top-left first, as PNG does).
pub(crate) fn decode(bytes: &[u8]) -> Result<(u32, u32, Vec<u8>), String> {
    init();
    let p = parse(bytes)?;
    let expected = u64::from(p.width.div_ceil(4)) * u64::from(p.height.div_ceil(4)) * 16;
    // UASTC's blocks, borrowed from the file or decompressed; dropped once the .basis file holds
    // them, so a large image costs its blocks twice only for that moment.
    let blocks: Option<std::borrow::Cow<[u8]>> = match &p.payload {
        Payload::Uastc {
            data, zstd: true, ..
        } => Some(unzstd(data, expected)?.into()),
        Payload::Uastc { data, .. } if data.len() as u64 != expected => {
            return Err(format!(
                "KTX2 UASTC level 0 has {} bytes; {}x{} texels take {expected}",
                data.len(),
                p.width,
                p.height
            ))
        }
        Payload::Uastc { data, .. } => Some((*data).into()),
        Payload::Etc1s { .. } => None,
    };
    let file = basis_file(&p, blocks.as_deref())?;
    drop(blocks);
    let mut transcoder = Transcoder::new();
    transcoder
        .prepare_transcoding(&file)
        .map_err(|_| "KTX2 Basis Universal data is corrupt (its codebooks do not decode)")?;
    let mut rgba = transcoder
        .transcode_image_level(
            &file,
            TranscoderTextureFormat::RGBA32,
            TranscodeParameters::default(),
        )
        .map_err(|e| format!("KTX2 Basis Universal data does not transcode ({e:?})"))?;
    let size = 4 * p.width as usize * p.height as usize;
    if rgba.len() < size {
        return Err("KTX2 transcoding gave fewer texels than the image has".into());
    }
    rgba.truncate(size);
    Ok((p.width, p.height, rgba))
}

/// Zstandard-decompresses level 0, which must be exactly `expected` bytes: a file cannot make
/// the decoder allocate more than its header's image size, and nothing is reserved up front, so
/// a stream that ends early costs only what it held.
fn unzstd(data: &[u8], expected: u64) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let mut decoder = ruzstd::decoding::StreamingDecoder::new(data)
        .map_err(|e| format!("KTX2 Zstandard stream is corrupt: {e}"))?;
    let mut out = Vec::new();
    (&mut decoder)
        .take(expected + 1)
        .read_to_end(&mut out)
        .map_err(|e| format!("KTX2 Zstandard stream is corrupt: {e}"))?;
    if out.len() as u64 != expected {
        return Err(format!(
            "KTX2 UASTC level 0 decompresses to {} bytes, not the {expected} its size needs",
            out.len()
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1x1 UASTC file repacked as `.basis` passes basisu's own full validation: the header
    /// layout, both CRCs and the slice's bounds are what its transcoder expects.
    #[test]
    fn repacked_basis_file_passes_basisu_validation() {
        init();
        let blocks = [0u8; 16];
        let p = Parsed {
            width: 3,
            height: 2,
            payload: Payload::Uastc {
                data: &blocks,
                zstd: false,
                alpha: true,
            },
        };
        let file = basis_file(&p, Some(&blocks)).unwrap();
        let t = Transcoder::new();
        assert!(t.validate_header(&file));
        assert!(t.validate_file_checksums(&file, true));
        let mut broken = file.clone();
        broken[HEADER_SIZE + 5] ^= 1;
        assert!(!t.validate_file_checksums(&broken, true));
    }
}
