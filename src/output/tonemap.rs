//! The CPU tonemap and sRGB encoding: what `write_png` writes, and the reference that the GPU's
//! display pass (post/display.comp) is tested against. Kept apart from
//! the writers because it is colour science, not file formats.

/// The Khronos PBR Neutral tone mapper (KhronosGroup/ToneMapping, PBR_Neutral): keeps base colours
/// faithful up to about 0.8 and compresses highlights towards white. Input linear Rec.709, output
/// linear in [0, 1]. Negative input, outside its domain, is clamped to 0 first.
pub fn tonemap(rgb: [f32; 3]) -> [f32; 3] {
    const START_COMPRESSION: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let mut c = rgb.map(|v| v.max(0.0));

    let x = c[0].min(c[1]).min(c[2]);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    c = c.map(|v| v - offset);

    let peak = c[0].max(c[1]).max(c[2]);
    if peak < START_COMPRESSION {
        return c;
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    c = c.map(|v| v * new_peak / peak);

    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c.map(|v| v + (new_peak - v) * g)
}

/// The exact piecewise sRGB transfer function (IEC 61966-2-1), input clamped to [0, 1].
pub fn linear_to_srgb(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Linear RGBA in [0, 1] (AO, G-buffer views: no tonemap) as 8-bit sRGB, alpha opaque: the
/// reference the GPU display pass's sRGB curve (post/display.comp) is tested against.
pub fn srgb_rgba8(rgba: &[f32]) -> Vec<u8> {
    let e = |v: f32| (linear_to_srgb(v) * 255.0 + 0.5) as u8;
    rgba.chunks_exact(4)
        .flat_map(|p| [e(p[0]), e(p[1]), e(p[2]), 255])
        .collect()
}

/// Tonemapped, sRGB-encoded 8-bit values of one linear pixel; alpha is always opaque. A pixel with
/// any NaN or infinite channel is written black, so a numerical bug shows as a dark speck rather
/// than a saturated one that looks like a firefly.
fn encode_pixel(px: &[f32]) -> [u8; 4] {
    if px[..3].iter().any(|v| !v.is_finite()) {
        return [0, 0, 0, 255];
    }
    let c = tonemap([px[0], px[1], px[2]]).map(|v| (linear_to_srgb(v) * 255.0 + 0.5) as u8);
    [c[0], c[1], c[2], 255]
}

/// The 8-bit sRGB RGBA values of `write_png`, as the display pass makes them on the GPU.
pub fn tonemap_to_rgba8(rgba: &[f32]) -> Vec<u8> {
    rgba.chunks_exact(4).flat_map(encode_pixel).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tonemap_reference_values() {
        // Below the compression start the mapper only subtracts the toe offset: 0.18 - 0.04.
        let t = tonemap([0.18; 3]);
        assert!(t.iter().all(|&v| (v - 0.14).abs() < 1e-6), "{t:?}");
        // Grey 1.0: 0.96 after the offset, compressed to 1 - 0.24^2 / (0.96 + 0.24 - 0.76).
        let expected = 1.0 - 0.24f32 * 0.24 / 0.44;
        let t = tonemap([1.0; 3]);
        assert!(
            t.iter().all(|&v| (v - expected).abs() < 1e-6),
            "{t:?} vs {expected}"
        );
        assert_eq!(tonemap([0.0; 3]), [0.0; 3]);
        assert_eq!(tonemap([-1.0, 0.0, -5.0]), [0.0; 3]);
        // Bright colours stay in range and desaturate towards white.
        let t = tonemap([100.0, 10.0, 1.0]);
        assert!(t.iter().all(|&v| (0.0..=1.0).contains(&v)), "{t:?}");
        assert!(t[2] > 0.5);
        // Monotone in grey.
        let mut last = -1.0;
        for i in 0..1000 {
            let v = tonemap([i as f32 * 0.02; 3])[0];
            assert!(v >= last);
            last = v;
        }
    }

    #[test]
    fn srgb_transfer_function() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        assert_eq!(linear_to_srgb(2.0), linear_to_srgb(1.0));
        assert_eq!(linear_to_srgb(-1.0), 0.0);
        // The two pieces meet (to within the standard's rounding of the break point).
        let (lo, hi) = (linear_to_srgb(0.003_130_8), linear_to_srgb(0.003_130_81));
        assert!(
            (lo - hi).abs() < 1e-6 && (lo - 0.040_45).abs() < 1e-5,
            "{lo} {hi}"
        );
        assert!((linear_to_srgb(0.5) - 0.735_356_6).abs() < 1e-6);
    }
}
