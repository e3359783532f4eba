//! Error of a rendered image against a reference: relative MSE, the measure renderer
//! comparisons use (Mitsuba's and pbrt's test suites, Burley 2020): the mean over pixels and
//! colour channels of (x - r)^2 / (r^2 + EPSILON), with the small EPSILON keeping black pixels
//! from dominating. Its global form (the MSE over the squared mean) and FLIP are here too, and
//! the ratio of mean luminances: what `vkrt compare` reports beside its verdict.
//!
//! A reference rendered at finite samples has noise of its own, which adds its variance to the
//! measured error. Rendered as two independent halves, the reference is their mean, and its
//! noise is estimated from their difference: E[(a - b)^2] = 2 var(half) = 4 var(mean), so
//! `relmse_against` subtracts the mean of (a - b)^2 / 4 over the same weights.

/// Keeps near-black pixels from dominating the relative error.
pub const EPSILON: f64 = 1e-2;

/// A reference image made of two independent halves (linear RGBA rows; alpha ignored).
pub struct Reference {
    mean: Vec<[f64; 3]>,
    /// Per pixel and channel, the estimated variance of `mean`: (a - b)^2 / 4.
    variance: Vec<[f64; 3]>,
}

impl Reference {
    /// From two renders of the same scene with independent random numbers and equal sample
    /// counts. Panics if the sizes differ (a caller's bug, not input).
    pub fn from_halves(a: &[f32], b: &[f32]) -> Reference {
        assert_eq!(a.len(), b.len(), "reference halves of different sizes");
        let (mean, variance) = a
            .chunks_exact(4)
            .zip(b.chunks_exact(4))
            .map(|(a, b)| {
                let m = [0, 1, 2].map(|c| 0.5 * (a[c] as f64 + b[c] as f64));
                let v = [0, 1, 2].map(|c| (a[c] as f64 - b[c] as f64).powi(2) / 4.0);
                (m, v)
            })
            .unzip();
        Reference { mean, variance }
    }

    pub fn pixels(&self) -> usize {
        self.mean.len()
    }

    /// The mean of the halves as linear RGBA (alpha 1).
    pub fn mean_rgba(&self) -> Vec<f32> {
        self.mean
            .iter()
            .flat_map(|m| [m[0] as f32, m[1] as f32, m[2] as f32, 1.0])
            .collect()
    }

    /// relMSE of `image` (linear RGBA) against the reference's mean, less the reference's own
    /// estimated noise. Panics if the sizes differ.
    pub fn relmse_against(&self, image: &[f32]) -> f64 {
        assert_eq!(
            image.len(),
            4 * self.mean.len(),
            "image and reference differ in size"
        );
        let image: Vec<[f64; 3]> = (image.chunks_exact(4))
            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect();
        relmse(&image, &self.mean, Some(&self.variance))
    }

    /// The reference's own estimated relMSE (what `relmse_against` takes away).
    pub fn own_relmse(&self) -> f64 {
        let mut sum = 0.0;
        for (r, v) in self.mean.iter().zip(&self.variance) {
            for c in 0..3 {
                sum += v[c] / (r[c] * r[c] + EPSILON);
            }
        }
        sum / (3 * self.mean.len()).max(1) as f64
    }
}

/// Per-pixel relMSE of `image` against `reference` (RGB per pixel, the same length), less the
/// reference's own noise where its variance (of each pixel's mean) is given.
pub fn relmse(image: &[[f64; 3]], reference: &[[f64; 3]], variance: Option<&[[f64; 3]]>) -> f64 {
    let mut sum = 0.0;
    for (i, (px, r)) in image.iter().zip(reference).enumerate() {
        for c in 0..3 {
            let v = variance.map_or(0.0, |v| v[i][c]);
            let v = if v.is_finite() { v } else { 0.0 };
            sum += ((px[c] - r[c]).powi(2) - v) / (r[c] * r[c] + EPSILON);
        }
    }
    sum / (3 * reference.len()).max(1) as f64
}

/// The global relative MSE: the MSE over the square of the reference's mean (what DESIGN.md
/// calls dominated by a few pixels; reported beside the per-pixel form, not instead of it).
pub fn relmse_global(image: &[[f64; 3]], reference: &[[f64; 3]]) -> f64 {
    let n = (3 * reference.len()).max(1) as f64;
    let (mut se, mut mean) = (0.0, 0.0);
    for (px, r) in image.iter().zip(reference) {
        for c in 0..3 {
            se += (px[c] - r[c]).powi(2);
            mean += r[c];
        }
    }
    (se / n) / (mean / n).powi(2).max(1e-300)
}

/// Rec. 709 luminance.
pub fn luminance(rgb: [f64; 3]) -> f64 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}

/// The image's mean luminance over the reference's.
pub fn luminance_ratio(image: &[[f64; 3]], reference: &[[f64; 3]]) -> f64 {
    let sum = |x: &[[f64; 3]]| x.iter().map(|&p| luminance(p)).sum::<f64>();
    sum(image) / sum(reference).max(1e-300)
}

/// Efficiency of a render: 1 / (time x relMSE), higher is better; the ratio of two renderers'
/// (or samplers') efficiencies is the ratio of the times they need for equal error.
pub fn efficiency(seconds: f64, relmse: f64) -> f64 {
    1.0 / (seconds * relmse).max(1e-300)
}

/// Mean LDR-FLIP (Andersson et al. 2020; NVIDIA's implementation) between the reference and
/// `image` (linear RGBA, `width` x `height`) as they are displayed: tonemapped (Khronos PBR
/// Neutral) to 8-bit sRGB, seen at FLIP's default 67 pixels per degree. 0 is identical, 1 the
/// largest perceived difference.
pub fn flip(reference: &[f32], image: &[f32], width: u32, height: u32) -> f64 {
    nv_flip::FlipPool::from_image(&flip_map(reference, image, width, height)).mean() as f64
}

/// FLIP per pixel, as `flip` computes it.
pub fn flip_map(
    reference: &[f32],
    image: &[f32],
    width: u32,
    height: u32,
) -> nv_flip::FlipImageFloat {
    let rgb8 = |rgba: &[f32]| -> nv_flip::FlipImageRgb8 {
        let bytes: Vec<u8> = crate::output::tonemap_to_rgba8(rgba)
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        nv_flip::FlipImageRgb8::with_data(width, height, &bytes)
    };
    nv_flip::flip(
        rgb8(reference),
        rgb8(image),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rgba(values: &[[f32; 3]]) -> Vec<f32> {
        values
            .iter()
            .flat_map(|v| [v[0], v[1], v[2], 1.0])
            .collect()
    }

    #[test]
    fn a_noiseless_reference_gives_the_plain_relative_error() {
        let r = rgba(&[[1.0, 0.0, 2.0], [0.5, 0.5, 0.5]]);
        let reference = Reference::from_halves(&r, &r);
        assert_eq!(reference.own_relmse(), 0.0);
        assert_eq!(reference.relmse_against(&r), 0.0);
        let x = rgba(&[[1.1, 0.1, 2.0], [0.5, 0.5, 0.0]]);
        let want = (0.01 / 1.01 + 0.01 / 0.01 + 0.0 + 0.0 + 0.0 + 0.25 / 0.26) / 6.0;
        assert!(
            (reference.relmse_against(&x) - want).abs() < 1e-6,
            "{}",
            reference.relmse_against(&x)
        );
    }

    /// Gaussian noise of known variance: the corrected error is the image's own variance, not
    /// the image's plus the reference's.
    #[test]
    fn the_references_noise_is_taken_away() {
        let mut state = 0x1234_5678_9abc_def1u64;
        let mut normal = move || {
            let mut u = || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
            };
            let (a, b) = (u(), u());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        };
        let n = 400_000;
        let truth = 1.0f64;
        // The reference's mean has a quarter of the image's variance (a reference of 4x the
        // samples). The correction is to first order in that variance: the weights depend on
        // the noisy mean too, which biases the corrected error by about 6 var(mean)^2 / var(image)
        // (0.3% here; 8% with a reference as noisy as the image).
        let (sd_half, sd_image) = (0.05 / 2f64.sqrt(), 0.05);
        let half = |normal: &mut dyn FnMut() -> f64| -> Vec<f32> {
            (0..n)
                .flat_map(|_| {
                    let v = (truth + sd_half * normal()) as f32;
                    [v, v, v, 1.0]
                })
                .collect()
        };
        let a = half(&mut normal);
        let b = half(&mut normal);
        let image: Vec<f32> = (0..n)
            .flat_map(|_| {
                let v = (truth + sd_image * normal()) as f32;
                [v, v, v, 1.0]
            })
            .collect();
        let reference = Reference::from_halves(&a, &b);
        let w = 1.0 / (truth * truth + EPSILON);
        let want = sd_image * sd_image * w;
        let own = sd_half * sd_half / 2.0 * w;
        let got = reference.relmse_against(&image);
        assert!((got - want).abs() < 0.05 * want, "{got} vs {want}");
        assert!((reference.own_relmse() - own).abs() < 0.05 * own);
        // Without the correction the error would be want + own: a quarter too high here.
        assert!(got + reference.own_relmse() > 1.2 * want);
    }

    #[test]
    fn efficiency_is_inverse_time_times_error() {
        assert_eq!(efficiency(2.0, 0.25), 2.0);
        assert!(efficiency(0.0, 0.0).is_finite());
    }

    /// FLIP is 0 for identical images and grows with the difference: the wrapper hands the
    /// reference implementation the images it means (sizes, channel order, tonemapping).
    #[test]
    fn flip_is_zero_for_the_same_image_and_grows_with_noise() {
        let (w, h) = (32u32, 24u32);
        let mut state = 0x9e37_79b9u32;
        let mut u = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as f32 / u32::MAX as f32
        };
        let base: Vec<f32> = (0..w * h)
            .flat_map(|i| {
                let x = (i % w) as f32 / w as f32;
                [x, 0.5 * x, 0.25, 1.0]
            })
            .collect();
        let noise: Vec<f32> = (0..base.len()).map(|_| u() - 0.5).collect();
        let noisy = |amount: f32| -> Vec<f32> {
            base.iter()
                .zip(&noise)
                .enumerate()
                .map(|(i, (b, n))| {
                    if i % 4 == 3 {
                        1.0
                    } else {
                        (b + amount * n).max(0.0)
                    }
                })
                .collect()
        };
        assert_eq!(flip(&base, &base, w, h), 0.0);
        let errors: Vec<f64> = [0.05, 0.2, 0.8]
            .iter()
            .map(|&a| flip(&base, &noisy(a), w, h))
            .collect();
        assert!(
            errors[0] > 0.0 && errors[0] < errors[1] && errors[1] < errors[2],
            "{errors:?}"
        );
        assert!(errors[2] < 1.0, "{errors:?}");
    }
}
