//! An independent f64 model of vkrt's material, written from the equations rather than from
//! shaders_glsl/lib/bsdf.glsl and ggx.glsl, for the tests that check the GLSL against it
//! (tests/bsdf_sampling.rs, tests/furnace_materials.rs).
//!
//! Sources:
//! - glTF 2.0 Appendix B: f = mix(dielectric_brdf, metal_brdf, metallic); the metal lobe is
//!   Schlick with F0 = baseColor, F90 = 1; the specular lobe is F D G / (4 |n.l| |n.v|).
//! - KHR_materials_ior and KHR_materials_specular: the dielectric's
//!   F0 = min(((ior - 1) / (ior + 1))^2 specularColor, 1) specular and F90 = specular.
//! - GGX (Walter et al. 2007): D(h) = alpha^2 / (pi ((n.h)^2 (alpha^2 - 1) + 1)^2), with glTF's
//!   alpha = roughness^2 floored at vkrt's GGX_ALPHA_MIN.
//! - Smith for GGX (Heitz 2014, "Understanding the Masking-Shadowing Function"):
//!   Lambda(v) = (-1 + sqrt(1 + alpha^2 tan^2 theta_v)) / 2, G1 = 1 / (1 + Lambda(v)) and the
//!   height-correlated G2 = 1 / (1 + Lambda(wo) + Lambda(wi)).
//! - The layering vkrt documents in bsdf.glsl's header: the Lambert base is weighted by
//!   1 - E_bound(wo), E_bound = F0 + (F90 - F0) ((1 - cos_o)^5 + 0.003), per channel and
//!   clamped at 0, instead of Appendix B's fresnel_mix at the evaluated wi.
//! - The sampling pdf: the specular lobe with probability p_spec (its estimated albedo, the same
//!   bound with F0 and F90 of the metallic mix, over that plus the diffuse albedo, summed over
//!   channels), reflected visible normals G1(wo) D(h) / (4 wo.z), else the cosine pdf.
//!
//! Directional albedos come from f64 quadrature over the half vector.
#![allow(dead_code)]

use std::f64::consts::PI;

pub type V3 = [f64; 3];

/// vkrt's floor on the GGX alpha (ggx.glsl's GGX_ALPHA_MIN), part of the material's definition.
pub const ALPHA_MIN: f64 = 1e-3;
/// The margin of the documented Schlick albedo bound, (1 - cos)^5 + 0.003.
pub const ALBEDO_MARGIN: f64 = 0.003;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub base: V3,
    pub metallic: f64,
    pub specular_color: V3,
    pub specular: f64,
    pub roughness: f64,
    pub ior: f64,
}

/// The model as specified, or with one planted defect that the tests must reject.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Variant {
    #[default]
    Exact,
    /// The dielectric F0 from ior - 0.1 (1.4 instead of glTF's default 1.5).
    IorLow,
    /// Masking only: G1(wo) where the height-correlated G2(wo, wi) belongs.
    G1NotG2,
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalize(a: V3) -> V3 {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

fn per_channel(f: impl Fn(usize) -> f64) -> V3 {
    [f(0), f(1), f(2)]
}

pub fn alpha(roughness: f64) -> f64 {
    (roughness * roughness).max(ALPHA_MIN)
}

/// GGX normal distribution at cos(theta_h) = `cos_h`.
pub fn ndf(cos_h: f64, alpha: f64) -> f64 {
    if cos_h <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let c2 = cos_h * cos_h;
    let k = c2 * (a2 - 1.0) + 1.0;
    a2 / (PI * k * k)
}

/// Smith's Lambda for GGX at a direction with cos(theta) = `cos`.
pub fn smith_lambda(cos: f64, alpha: f64) -> f64 {
    let c2 = cos * cos;
    let tan2 = (1.0 - c2).max(0.0) / c2;
    (-1.0 + (1.0 + alpha * alpha * tan2).sqrt()) / 2.0
}

pub fn smith_g1(cos: f64, alpha: f64) -> f64 {
    if cos <= 0.0 {
        return 0.0;
    }
    1.0 / (1.0 + smith_lambda(cos, alpha))
}

pub fn smith_g2(cos_o: f64, cos_i: f64, alpha: f64) -> f64 {
    if cos_o <= 0.0 || cos_i <= 0.0 {
        return 0.0;
    }
    1.0 / (1.0 + smith_lambda(cos_o, alpha) + smith_lambda(cos_i, alpha))
}

/// The masking-shadowing term the variant uses.
fn shadowing(cos_o: f64, cos_i: f64, alpha: f64, variant: Variant) -> f64 {
    match variant {
        Variant::G1NotG2 => {
            if cos_i <= 0.0 {
                0.0
            } else {
                smith_g1(cos_o, alpha)
            }
        }
        _ => smith_g2(cos_o, cos_i, alpha),
    }
}

/// Schlick's Fresnel (1 - c)^5 weight.
fn schlick_weight(cos_vh: f64) -> f64 {
    (1.0 - cos_vh).clamp(0.0, 1.0).powi(5)
}

/// KHR_materials_specular with KHR_materials_ior: the dielectric lobe's F0 per channel.
pub fn dielectric_f0(m: &Material, variant: Variant) -> V3 {
    let ior = if variant == Variant::IorLow {
        m.ior - 0.1
    } else {
        m.ior
    };
    let r = ((ior - 1.0) / (ior + 1.0)).powi(2);
    per_channel(|c| (r * m.specular_color[c]).min(1.0) * m.specular)
}

/// The documented upper bound of a Schlick lobe's albedo seen from `cos_o`.
pub fn albedo_bound(f0: f64, f90: f64, cos_o: f64) -> f64 {
    f0 + (f90 - f0) * ((1.0 - cos_o).clamp(0.0, 1.0).powi(5) + ALBEDO_MARGIN)
}

/// Albedo of the Lambert base seen from `cos_o`: (1 - metallic) base (1 - E_bound(dielectric)).
pub fn diffuse_albedo(m: &Material, cos_o: f64, variant: Variant) -> V3 {
    let f0 = dielectric_f0(m, variant);
    per_channel(|c| {
        let left = (1.0 - albedo_bound(f0[c], m.specular, cos_o)).max(0.0);
        (1.0 - m.metallic) * m.base[c] * left
    })
}

/// Probability of sampling the specular lobe: its estimated albedo (the bound, for the
/// dielectric and metal lobes mixed by metallic) against the diffuse albedo, over channels.
pub fn specular_probability(m: &Material, cos_o: f64, variant: Variant) -> f64 {
    let f0 = dielectric_f0(m, variant);
    let diffuse = diffuse_albedo(m, cos_o, variant);
    let mut w_spec = 0.0;
    let mut w_diffuse = 0.0;
    for c in 0..3 {
        let dielectric = albedo_bound(f0[c], m.specular, cos_o);
        let metal = albedo_bound(m.base[c], 1.0, cos_o);
        w_spec += (1.0 - m.metallic) * dielectric + m.metallic * metal;
        w_diffuse += diffuse[c];
    }
    let (w_spec, w_diffuse) = (w_spec.max(0.0), w_diffuse.max(0.0));
    if w_spec + w_diffuse > 0.0 {
        w_spec / (w_spec + w_diffuse)
    } else {
        0.0
    }
}

/// f(wo, wi) cos(theta_i): what bsdf_eval returns. Local frame, +Z the normal, unit vectors.
pub fn eval_cos(m: &Material, wo: V3, wi: V3, variant: Variant) -> V3 {
    let (cos_o, cos_i) = (wo[2], wi[2]);
    if cos_o <= 0.0 || cos_i <= 0.0 {
        return [0.0; 3];
    }
    let a = alpha(m.roughness);
    let h = normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]);
    let w = schlick_weight(dot(wo, h));
    let microfacet = ndf(h[2], a) * shadowing(cos_o, cos_i, a, variant) / (4.0 * cos_o * cos_i);
    let f0 = dielectric_f0(m, variant);
    let diffuse = diffuse_albedo(m, cos_o, variant);
    per_channel(|c| {
        let f_dielectric = f0[c] + (m.specular - f0[c]) * w;
        let f_metal = m.base[c] + (1.0 - m.base[c]) * w;
        let specular = ((1.0 - m.metallic) * f_dielectric + m.metallic * f_metal) * microfacet;
        (specular + diffuse[c] / PI) * cos_i
    })
}

/// The solid-angle pdf of vkrt's sampler: what bsdf_pdf returns.
pub fn pdf(m: &Material, wo: V3, wi: V3, variant: Variant) -> f64 {
    let (cos_o, cos_i) = (wo[2], wi[2]);
    if cos_o <= 0.0 || cos_i <= 0.0 {
        return 0.0;
    }
    let a = alpha(m.roughness);
    let h = normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]);
    let p = specular_probability(m, cos_o, variant);
    let specular = smith_g1(cos_o, a) * ndf(h[2], a) / (4.0 * cos_o);
    p * specular + (1.0 - p) * cos_i / PI
}

// ---------------------------------------------------------------------------------------------
// Directional albedo

/// The two albedos of a GGX lobe seen from cos_o, whose Schlick lobe reflects
/// F0 e1 + (F90 - F0) schlick (Schlick is linear in F0 and F90):
/// e1 = integral of D G / (4 cos_o) over wi.z > 0 (F = 1), schlick the same times (1 - wo.h)^5.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LobeAlbedo {
    pub e1: f64,
    pub schlick: f64,
}

/// Starting panels over phi in [0, pi] (then adaptive); s (below) goes in panels of at most
/// a quarter in sqrt(s); 8-point Gauss-Legendre in each. The tests refine both and see no change.
pub const PHI_PANELS: usize = 8;

/// By quadrature over the half vector h at angles (theta_h, phi), wo in the xz-plane (so the
/// integrand is even in phi: [0, pi] twice). Two facts make it smooth:
/// - With tan^2(theta_h) = alpha^2 (e^s - 1), D(h) cos(theta_h) d omega_h = e^-s ds d phi / 2 pi
///   (s = -ln(1 - xi), xi the CDF of D cos), so a lobe of any width is resolved, and its tail
///   out to the horizon takes a few units of s rather than a sliver of xi.
/// - wi = reflect(wo, h) has cos_i = R cos(2 theta_h - beta) with R = sqrt(wo.x^2 cos^2 phi +
///   wo.z^2), tan beta = wo.x cos phi / wo.z: wi leaves the hemisphere exactly at
///   theta_b = (pi/2 + beta) / 2, so the s range ends there and no panel straddles the kink.
///
/// Then, with d omega_i = 4 (wo.h) d omega_h:
///   e1 = integral of G (wo.h) / (cos_o cos_h) e^-s ds d phi / 2 pi.
pub fn lobe_albedo(cos_o: f64, alpha: f64, variant: Variant) -> LobeAlbedo {
    lobe_albedo_refined(cos_o, alpha, variant, 1)
}

/// lobe_albedo with `refine` times as many panels in sqrt(s) and a `refine`-times tighter phi
/// tolerance (for the convergence test).
pub fn lobe_albedo_refined(cos_o: f64, alpha: f64, variant: Variant, refine: usize) -> LobeAlbedo {
    let cos_o = cos_o.clamp(1e-9, 1.0);
    let sin_o = (1.0 - cos_o * cos_o).max(0.0).sqrt();
    let wo = [sin_o, 0.0, cos_o];
    // The integral over s at one phi, times 1 / pi (d phi / 2 pi, twice for the mirrored half).
    let over_s = |phi: f64| -> (f64, f64) {
        let beta = (sin_o * phi.cos()).atan2(cos_o);
        let theta_b = 0.5 * (0.5 * PI + beta);
        let s_b = (1.0 + theta_b.tan().powi(2) / (alpha * alpha)).ln();
        // In u = sqrt(s): sin(theta_h) grows like sqrt(s) from the normal, which would cost a
        // rule in s its polynomial accuracy; in u it is analytic. ds = 2 u du.
        let u_b = s_b.sqrt();
        // Towards theta_b, G2 falls to 0 over cos_i ~ alpha, i.e. over about
        // alpha / (2 R u_b sin cos theta_b) in u: the last panel is split geometrically down to
        // that width so the feature is resolved at every alpha.
        let u_panels = ((4.0 * u_b).ceil() as usize).max(1) * refine;
        let width = u_b / u_panels as f64;
        let r = (sin_o * sin_o * phi.cos().powi(2) + cos_o * cos_o).sqrt();
        let feature =
            alpha / (2.0 * r * u_b.max(1e-12) * (theta_b.sin() * theta_b.cos()).max(1e-12));
        let mut breaks: Vec<f64> = (0..u_panels).map(|k| k as f64 * width).collect();
        let mut w = width;
        while w > feature / refine as f64 && breaks.len() < 64 * refine {
            w *= 0.25;
            breaks.push(u_b - w);
        }
        breaks.push(u_b);
        let (mut e1, mut schlick) = (0.0, 0.0);
        for pair in breaks.windows(2) {
            let (u0, u1) = (pair[0], pair[1]);
            for (xu, wu) in GL8_X.iter().zip(GL8_W) {
                let u = 0.5 * (u0 + u1) + 0.5 * (u1 - u0) * xu;
                let s = u * u;
                let t2 = alpha * alpha * s.exp_m1();
                let cos_h = 1.0 / (1.0 + t2).sqrt();
                let sin_h = (t2 / (1.0 + t2)).sqrt();
                let h = [sin_h * phi.cos(), sin_h * phi.sin(), cos_h];
                let vh = dot(wo, h);
                let cos_i = 2.0 * vh * h[2] - wo[2];
                if vh <= 0.0 || cos_i <= 0.0 {
                    continue; // only by rounding at the very end of the range
                }
                let g = shadowing(cos_o, cos_i, alpha, variant) * vh / (cos_o * cos_h);
                let w = wu * 0.5 * (u1 - u0) * 2.0 * u * (-s).exp() * g / PI;
                e1 += w;
                schlick += w * schlick_weight(vh);
            }
        }
        (e1, schlick)
    };
    // Towards grazing, beta swings from +theta_o to -theta_o within ~cos_o / sin_o radians of
    // phi = pi / 2: adaptive panels in phi follow it.
    let tol = PHI_TOLERANCE / refine as f64;
    let mut total = (0.0, 0.0);
    for pp in 0..PHI_PANELS {
        let (p0, p1) = (
            pp as f64 * PI / PHI_PANELS as f64,
            (pp + 1) as f64 * PI / PHI_PANELS as f64,
        );
        let whole = gauss8(&over_s, p0, p1);
        let r = adapt_phi(&over_s, p0, p1, whole, tol / PHI_PANELS as f64, 40);
        total.0 += r.0;
        total.1 += r.1;
    }
    LobeAlbedo {
        e1: total.0,
        schlick: total.1,
    }
}

/// Absolute accuracy of the adaptive phi integration.
const PHI_TOLERANCE: f64 = 1e-10;

fn gauss8(f: &dyn Fn(f64) -> (f64, f64), a: f64, b: f64) -> (f64, f64) {
    let mut s = (0.0, 0.0);
    for (x, w) in GL8_X.iter().zip(GL8_W) {
        let v = f(0.5 * (a + b) + 0.5 * (b - a) * x);
        s.0 += w * v.0;
        s.1 += w * v.1;
    }
    (0.5 * (b - a) * s.0, 0.5 * (b - a) * s.1)
}

/// Bisects [a, b] until the halves agree with the whole within `tol`.
fn adapt_phi(
    f: &dyn Fn(f64) -> (f64, f64),
    a: f64,
    b: f64,
    whole: (f64, f64),
    tol: f64,
    depth: u32,
) -> (f64, f64) {
    let m = 0.5 * (a + b);
    let (l, r) = (gauss8(f, a, m), gauss8(f, m, b));
    let err = (l.0 + r.0 - whole.0).abs() + (l.1 + r.1 - whole.1).abs();
    if err <= tol || depth == 0 {
        return (l.0 + r.0, l.1 + r.1);
    }
    let l = adapt_phi(f, a, m, l, 0.5 * tol, depth - 1);
    let r = adapt_phi(f, m, b, r, 0.5 * tol, depth - 1);
    (l.0 + r.0, l.1 + r.1)
}

const GL8_X: [f64; 8] = [
    -0.960_289_856_497_536,
    -0.796_666_477_413_627,
    -0.525_532_409_916_329,
    -0.183_434_642_495_650,
    0.183_434_642_495_650,
    0.525_532_409_916_329,
    0.796_666_477_413_627,
    0.960_289_856_497_536,
];
const GL8_W: [f64; 8] = [
    0.101_228_536_290_376,
    0.222_381_034_453_374,
    0.313_706_645_877_887,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887,
    0.222_381_034_453_374,
    0.101_228_536_290_376,
];

/// The material's directional albedo per channel: the integral of eval_cos over wi.
pub fn directional_albedo(m: &Material, lobe: LobeAlbedo, cos_o: f64, variant: Variant) -> V3 {
    let f0 = dielectric_f0(m, variant);
    let diffuse = diffuse_albedo(m, cos_o, variant);
    per_channel(|c| {
        let dielectric = f0[c] * lobe.e1 + (m.specular - f0[c]) * lobe.schlick;
        let metal = m.base[c] * lobe.e1 + (1.0 - m.base[c]) * lobe.schlick;
        (1.0 - m.metallic) * dielectric + m.metallic * metal + diffuse[c]
    })
}
