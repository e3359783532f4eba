//! PNG: 8-bit sRGB RGBA, either tonemapped here from linear values or already encoded by the
//! GPU's display pass, written through the atomic write.

use std::path::Path;

use super::atomic::write_atomically;
use super::{check_size, tonemap_to_rgba8, OutputError};

/// Writes a tonemapped (Khronos PBR Neutral) sRGB 8-bit RGBA PNG from linear RGBA, rows top to bottom.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[f32]) -> Result<(), OutputError> {
    check_size(path, width, height, rgba)?;
    write_png_rgba8(path, width, height, &tonemap_to_rgba8(rgba))
}

/// Writes 8-bit RGBA that is already tonemapped and encoded (the GPU display pass's output).
pub fn write_png_rgba8(
    path: &Path,
    width: u32,
    height: u32,
    bytes: &[u8],
) -> Result<(), OutputError> {
    use image::ImageEncoder;
    check_size(path, width, height, bytes)?;
    write_atomically(path, |out| {
        image::codecs::png::PngEncoder::new(out)
            .write_image(bytes, width, height, image::ExtendedColorType::Rgba8)
            .map_err(|e| match e {
                image::ImageError::IoError(source) => OutputError::Io {
                    path: path.to_owned(),
                    action: "writing",
                    source,
                },
                e => OutputError::Encode {
                    path: path.to_owned(),
                    source: e.into(),
                },
            })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::tests::TempDir;

    #[test]
    fn png_has_expected_pixels() {
        let dir = TempDir::new("png");
        let path = dir.0.join("image.png");
        let (w, h) = (3u32, 2u32);
        #[rustfmt::skip]
        let rgba = [
            0.0, 0.0, 0.0, 1.0,     0.18, 0.18, 0.18, 0.5,     1.0, 0.0, 0.0, 1.0,
            f32::NAN, 1.0, 1.0, 1.0, f32::INFINITY, 0.0, 0.0, 1.0, 1e6, 1e6, 1e6, 0.0,
        ];
        write_png(&path, w, h, &rgba).unwrap();
        assert_eq!(dir.entries(), ["image.png"]);
        let img = image::open(&path).unwrap().to_rgba8();
        assert_eq!(img.dimensions(), (w, h));
        // 0.18 tonemaps to 0.14 (see tonemap_reference_values); encode it here without the code under test.
        let srgb = 1.055 * 0.14f64.powf(1.0 / 2.4) - 0.055;
        let mid = (srgb * 255.0).round() as u8;
        assert_eq!(mid, 105);
        assert_eq!(img.get_pixel(0, 0).0, [0, 0, 0, 255]);
        assert_eq!(
            img.get_pixel(1, 0).0,
            [mid, mid, mid, 255],
            "alpha is always opaque"
        );
        assert_eq!(img.get_pixel(0, 1).0, [0, 0, 0, 255], "NaN pixel is black");
        assert_eq!(img.get_pixel(1, 1).0, [0, 0, 0, 255], "Inf pixel is black");
        assert_eq!(img.get_pixel(2, 1).0, [255, 255, 255, 255]);
        let red = img.get_pixel(2, 0).0;
        assert!(red[0] > 200 && red[1] < 60 && red[1] == red[2], "{red:?}");
    }
}
