//! KHR_materials_iridescence's thin-film reflectance in f64, written from Belcour and Barla 2017
//! ("A Practical Extension to Microfacet Theory for the Modeling of Varying Iridescence") as the
//! extension specifies it: Schlick reflectances for both interfaces, phase shifts of 0 or pi, the
//! Airy series' incoherent term and its first two interference orders, each integrated against
//! the CIE colour-matching functions through the paper's Gaussian fits (closed-form Fourier
//! transforms), in linear Rec. 709.

use std::f64::consts::PI;

fn schlick(f0: f64, c: f64) -> f64 {
    f0 + (1.0 - f0) * (1.0 - c).clamp(0.0, 1.0).powi(5)
}

/// The interference term of optical path difference `opd` (nm) with phase `shift` per channel,
/// integrated against the colour-matching functions: sum over each CMF's Gaussians (weight a,
/// mean mu, variance s2 in the frequency domain) of a sqrt(2 pi s2) cos(mu phase + shift)
/// exp(-s2 phase^2), normalised by the fits' integral 1.0685e-7, then XYZ to Rec. 709.
pub fn sensitivity(opd: f64, shift: [f64; 3]) -> [f64; 3] {
    let phase = 2.0 * PI * opd * 1e-9;
    let gaussian = |a: f64, mu: f64, s2: f64, shift: f64| {
        a * (2.0 * PI * s2).sqrt() * (mu * phase + shift).cos() * (-s2 * phase * phase).exp()
    };
    let x = gaussian(5.4856e-13, 1.6810e6, 4.3278e9, shift[0])
        + gaussian(9.7470e-14, 2.2399e6, 4.5282e9, shift[0]);
    let y = gaussian(4.4201e-13, 1.7953e6, 9.3046e9, shift[1]);
    let z = gaussian(5.2481e-13, 2.2084e6, 6.6121e9, shift[2]);
    let (x, y, z) = (x / 1.0685e-7, y / 1.0685e-7, z / 1.0685e-7);
    [
        3.2404542 * x - 1.5371385 * y - 0.4985314 * z,
        -0.9692660 * x + 1.8760108 * y + 0.0415560 * z,
        0.0556434 * x - 0.2040259 * y + 1.0572252 * z,
    ]
}

/// The film's reflectance for light at cos_1 from a medium of IOR `outside`, over a base whose
/// normal-incidence reflectance from air is `base_f0`, for a film of IOR `film` and `thickness`
/// nm.
pub fn fresnel(outside: f64, film: f64, cos_1: f64, thickness: f64, base_f0: [f64; 3]) -> [f64; 3] {
    // The film fades into the outside medium as it thins to nothing (smoothstep over 0.03 nm).
    let s = (thickness / 0.03).clamp(0.0, 1.0);
    let eta_2 = outside + (film - outside) * s * s * (3.0 - 2.0 * s);
    let cos2_2 = 1.0 - (outside / eta_2).powi(2) * (1.0 - cos_1 * cos_1);
    if cos2_2 < 0.0 {
        return [1.0; 3];
    }
    let cos_2 = cos2_2.sqrt();
    let r12 = schlick(((eta_2 - outside) / (eta_2 + outside)).powi(2), cos_1);
    let t121 = 1.0 - r12;
    let phi12 = if eta_2 < outside { PI } else { 0.0 };
    let phi21 = PI - phi12;
    let opd = 2.0 * eta_2 * thickness * cos_2;
    let mut out = [0.0; 3];
    let mut terms = [[0.0; 3]; 2];
    let mut c_m = [0.0; 3];
    let mut amp = [0.0; 3];
    let mut phi = [0.0; 3];
    for c in 0..3 {
        let f0 = base_f0[c].clamp(0.0, 0.9999);
        let eta_3 = (1.0 + f0.sqrt()) / (1.0 - f0.sqrt());
        let r23 = schlick(((eta_3 - eta_2) / (eta_3 + eta_2)).powi(2), cos_2);
        phi[c] = phi21 + if eta_3 < eta_2 { PI } else { 0.0 };
        let r123 = (r12 * r23).clamp(1e-5, 0.9999);
        amp[c] = r123.sqrt();
        let rs = t121 * t121 * r23 / (1.0 - r123);
        out[c] = r12 + rs;
        c_m[c] = rs - t121;
    }
    for (m, term) in terms.iter_mut().enumerate() {
        let m = (m + 1) as f64;
        let s = sensitivity(m * opd, phi.map(|p| m * p));
        for c in 0..3 {
            term[c] = c_m[c] * amp[c].powf(m) * 2.0 * s[c];
        }
    }
    for c in 0..3 {
        out[c] = (out[c] + terms[0][c] + terms[1][c]).max(0.0);
    }
    out
}
