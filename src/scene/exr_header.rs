//! An OpenEXR file's claimed size, checked from its header before any pixel is read, for every
//! reader of EXRs (environment maps, `vkrt merge`, `--resume`): a forged header must not make
//! the exr crate allocate what it claims.

use std::path::Path;

use super::texture::{check_claimed_size, DEFLATE_MAX_RATIO};

/// OpenEXR's magic number (the first four bytes of every EXR file).
const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// The signature, then the header: every layer flat, at most
/// [`super::texture::MAX_IMAGE_DIMENSION`] a side, and the file long enough for its offset table
/// (8 bytes a chunk) and its pixels at the best ratio its compression allows.
pub fn check_exr_file(path: &Path) -> Result<(), String> {
    let file_bytes = std::fs::metadata(path)
        .map_err(|e| format!("cannot read: {e}"))?
        .len();
    let mut magic = [0u8; 4];
    let read =
        std::fs::File::open(path).and_then(|mut f| std::io::Read::read_exact(&mut f, &mut magic));
    if read.is_err() || magic != EXR_MAGIC {
        return Err("not an OpenEXR file (no EXR signature)".into());
    }
    check_exr_header(path, file_bytes)
}

fn check_exr_header(path: &Path, file_bytes: u64) -> Result<(), String> {
    let file = std::fs::File::open(path).map_err(|e| format!("cannot open: {e}"))?;
    let meta = exr::meta::MetaData::read_from_buffered(std::io::BufReader::new(file), false)
        .map_err(|e| format!("cannot read the OpenEXR header: {e}"))?;
    for (i, header) in meta.headers.iter().enumerate() {
        if header.deep {
            return Err(format!("layer {i} holds deep data; vkrt reads flat images"));
        }
        let size = header.layer_size;
        let what = if meta.headers.len() > 1 {
            format!("OpenEXR header of layer {i}")
        } else {
            "OpenEXR header".to_string()
        };
        let bytes_per_pixel = header
            .channels
            .list
            .iter()
            .map(|c| c.sample_type.bytes_per_sample() as u64)
            .sum::<u64>()
            .max(1);
        let chunks = header.chunk_count as u64;
        let compression = header.compression;
        check_claimed_size(&what, size.0 as u64, size.1 as u64, file_bytes, |w, h| {
            let raw = w * h * bytes_per_pixel;
            let packed = match compression {
                exr::compression::Compression::Uncompressed => raw,
                // Deflate (ZIP, PXR24), and for the rest a bound just as generous.
                _ => raw.div_ceil(4 * DEFLATE_MAX_RATIO),
            };
            8 * chunks + packed
        })?;
    }
    Ok(())
}
