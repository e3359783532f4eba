//! KHR_materials_anisotropy (lib/bsdf.glsl's specular lobe with widths alpha_x = mix(alpha, 1,
//! strength^2) along the local x axis, alpha_y = alpha) through the GLSL itself
//! (shaders_glsl/tests/material_sampling_body.glsl), against anisotropic GGX written here in f64
//! from Heitz 2014 (D, Lambda) and Heitz 2018 / Dupuy and Benyoub 2023 (the VNDF samplers):
//! - chi-square fits of bsdf_sample() on anisotropic metals and a dielectric, views off both
//!   axes, both VNDF samplers, binned by the half vector stretched back to the isotropic
//!   configuration; 1e6 samples, 0.01 with a Sidak correction; a planted sampler that
//!   unstretches with the widths swapped is rejected;
//! - per sample, the GLSL's pdf is the model's, and bsdf_sample's pdf and weight are bsdf_pdf
//!   and bsdf_eval / bsdf_pdf (MIS);
//! - the layering's Schlick bound (ggx_albedo_bound) holds for anisotropic lobes, by f64
//!   quadrature;
//! - white furnaces over roughnesses, strengths and views, dielectric and metal, each within
//!   z se + 1e-4 of the layered albedo in f64 (the stretched lobe by quadrature over the
//!   bounded diffuse), z Sidak's at 0.01 over the cases: from above and from below; a planted
//!   diffuse attenuated twice under the stretched lobe fails;
//! - the anisotropic metal is reciprocal.

use crate::common;

use crate::ggx_f64;
use crate::lobe_bins;
use crate::material_f64;
use crate::material_sampling;
use common::compute::Program;

use crate::common::stats::{chi_square_p, sidak};
use ggx_f64::{dot, normalize, reflect, v64, V3};
use lobe_bins::{bin_integrals, reflected_counts, reflected_integral, LobeMap, PHI_BINS, V_BINS};
use material_sampling::{
    check_reflected_samples, worst_reciprocity, Estimate, FurnaceJudge, Params, MODE_FURNACE,
    MODE_LOBES, MODE_PAIRS, MODE_SAMPLE,
};
use std::f64::consts::PI;
use std::sync::Arc;
use vkrt::gpu::Context;
use vkrt::shaders::{
    Shader, TESTS_MATERIAL_SAMPLING_ANISO_DIFFUSE_TWICE_COMP,
    TESTS_MATERIAL_SAMPLING_ANISO_UNSTRETCH_SWAPPED_COMP, TESTS_MATERIAL_SAMPLING_COMP,
};

const N: u32 = 1_000_000;
const ALPHA_MIN: f64 = 1e-3;
const VNDF_CAPS: u32 = 1;
/// ggx_albedo_bound's margin in ggx.glsl, and what an anisotropic lobe adds to it.
const ALBEDO_MARGIN: f64 = 0.003;
const ANISO_MARGIN: f64 = 0.002;

/// Anisotropic GGX in f64.
#[derive(Clone, Copy, Debug)]
struct Aniso {
    ax: f64,
    ay: f64,
}

impl Aniso {
    fn of(roughness: f32, strength: f32) -> Aniso {
        let a = (roughness as f64).powi(2).max(ALPHA_MIN);
        let s = strength as f64;
        Aniso {
            ax: a + (1.0 - a) * s * s,
            ay: a,
        }
    }

    fn d(&self, m: V3) -> f64 {
        if m[2] <= 0.0 {
            return 0.0;
        }
        let k = (m[0] / self.ax).powi(2) + (m[1] / self.ay).powi(2) + m[2] * m[2];
        1.0 / (PI * self.ax * self.ay * k * k)
    }

    fn lambda(&self, v: V3) -> f64 {
        let x = ((self.ax * v[0]).powi(2) + (self.ay * v[1]).powi(2)) / (v[2] * v[2]);
        0.5 * ((1.0 + x).sqrt() - 1.0)
    }

    fn g1(&self, v: V3) -> f64 {
        if v[2] <= 0.0 {
            0.0
        } else {
            1.0 / (1.0 + self.lambda(v))
        }
    }

    fn g2(&self, wo: V3, wi: V3) -> f64 {
        if wo[2] <= 0.0 || wi[2] <= 0.0 {
            0.0
        } else {
            1.0 / (1.0 + self.lambda(wo) + self.lambda(wi))
        }
    }

    /// The reflected direction's pdf, G1(wo) D(h) / (4 wo.z).
    fn pdf(&self, wo: V3, wi: V3) -> f64 {
        if wo[2] <= 0.0 || wi[2] <= 0.0 {
            return 0.0;
        }
        let h = normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]);
        self.g1(wo) * self.d(h) / (4.0 * wo[2])
    }
}

/// Half vectors binned in the isotropic configuration: h = normalize(ax hs.x, ay hs.y, hs.z)
/// with hs in a LobeMap of width 1, whose bins then hold similar shares of the lobe. The
/// solid angle of h per unit of hs is ax ay / |S hs|^3 (a linear map of directions).
struct StretchedMap {
    a: Aniso,
    iso: LobeMap,
}

impl StretchedMap {
    fn new(a: Aniso) -> Self {
        StretchedMap {
            a,
            iso: LobeMap { alpha: 1.0 },
        }
    }

    fn dir(&self, v: f64, phi: f64) -> (V3, f64) {
        let (hs, jac) = self.iso.dir(v, phi);
        let s = [self.a.ax * hs[0], self.a.ay * hs[1], hs[2]];
        let len = dot(s, s).sqrt();
        (
            [s[0] / len, s[1] / len, s[2] / len],
            jac * self.a.ax * self.a.ay / (len * len * len),
        )
    }

    fn bin(&self, h: V3) -> usize {
        self.iso
            .bin(normalize([h[0] / self.a.ax, h[1] / self.a.ay, h[2]]))
    }
}

#[derive(Clone, Copy, Debug)]
struct Case {
    base: [f32; 3],
    metallic: f32,
    roughness: f32,
    strength: f32,
    /// View: polar angle and azimuth from the anisotropy direction, degrees.
    theta: f32,
    phi: f32,
}

impl Case {
    fn wo32(&self) -> [f32; 3] {
        let (t, p) = (self.theta.to_radians(), self.phi.to_radians());
        [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()]
    }
}

fn params(mode: u32, c: &Case, variant: u32, seed: u32) -> Params {
    let wo = c.wo32();
    Params {
        wo_roughness: [wo[0], wo[1], wo[2], c.roughness],
        base_metallic: [c.base[0], c.base[1], c.base[2], c.metallic],
        ior_eta_transmission_specular: [1.5, 1.5, 0.0, 1.0],
        coat: [0.0; 4],
        sheen: [0.0; 4],
        anisotropy: [c.strength, 0.0, 0.0, 0.0],
        diffuse_transmission: [1.0, 1.0, 1.0, 0.0],
        mode,
        variant,
        thin: 1,
        seed,
    }
}

fn relative_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-30)
}

struct Fit {
    p: f64,
    p_spec: f64,
    worst_model: f64,
    worst_mis_pdf: f64,
    worst_mis_weight: f64,
}

fn fit(ctx: &Arc<Context>, shader: &Shader, c: &Case, variant: u32, seed: u32) -> Fit {
    let program = Program::new(ctx, shader);
    let lobes = program.draw(&params(MODE_LOBES, c, variant, seed), 1);
    let p_spec = lobes[0][0] as f64;
    let records = program.draw(&params(MODE_SAMPLE, c, variant, seed), 3 * N);
    let wo = v64(c.wo32());
    let a = Aniso::of(c.roughness, c.strength);
    let pdf = |wi: V3| {
        if wi[2] <= 0.0 {
            return 0.0;
        }
        p_spec * a.pdf(wo, wi) + (1.0 - p_spec) * wi[2] / PI
    };
    let map = StretchedMap::new(a);
    let mut worst_model = 0.0f64;
    let sampled = check_reflected_samples(&records, V_BINS * PHI_BINS, |wi, _, pdf_eval| {
        worst_model = worst_model.max(relative_error(pdf_eval, pdf(wi)));
        map.bin(normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]))
    });
    let expected = reflected_counts(&|v, phi| map.dir(v, phi), wo, &pdf, N);
    Fit {
        p: chi_square_p(&sampled.hist, &expected),
        p_spec,
        worst_model,
        worst_mis_pdf: sampled.worst_mis_pdf,
        worst_mis_weight: sampled.worst_mis_weight,
    }
}

fn metal(roughness: f32, strength: f32, theta: f32, phi: f32) -> Case {
    Case {
        base: [0.9, 0.7, 0.5],
        metallic: 1.0,
        roughness,
        strength,
        theta,
        phi,
    }
}

#[test]
fn anisotropic_sampling_fits_its_pdf_and_agrees_with_eval() {
    let Some(gpu) = common::gpu("anisotropic_sampling_fits_its_pdf_and_agrees_with_eval") else {
        return;
    };
    let mut cases = Vec::new();
    for roughness in [0.3f32, 0.6] {
        for strength in [0.5f32, 1.0] {
            for theta in [0.0f32, 45.0, 80.0] {
                cases.push(metal(roughness, strength, theta, 30.0));
            }
        }
    }
    // A dielectric: the stretched specular lobe mixed with the diffuse one.
    cases.push(Case {
        base: [0.7, 0.4, 0.2],
        metallic: 0.0,
        roughness: 0.4,
        strength: 0.8,
        theta: 45.0,
        phi: 120.0,
    });
    let alpha = sidak(0.01, cases.len());
    let mut failures = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        let variant = i as u32 % 2;
        let f = fit(
            &gpu.ctx,
            &TESTS_MATERIAL_SAMPLING_COMP,
            c,
            variant,
            21 + i as u32,
        );
        println!(
            "{c:?} variant {variant}: p {:.3e}, p_spec {:.3}, model pdf {:.1e}, MIS pdf {:.1e} weight {:.1e}",
            f.p, f.p_spec, f.worst_model, f.worst_mis_pdf, f.worst_mis_weight
        );
        if f.p < alpha
            || f.worst_model > 1e-3
            || f.worst_mis_pdf > 1e-3
            || f.worst_mis_weight > 1e-3
        {
            failures.push(format!("{c:?} variant {variant}"));
        }
    }
    let planted = fit(
        &gpu.ctx,
        &TESTS_MATERIAL_SAMPLING_ANISO_UNSTRETCH_SWAPPED_COMP,
        &metal(0.3, 1.0, 45.0, 30.0),
        VNDF_CAPS,
        3,
    );
    println!("planted swapped unstretch: p {:.3e}", planted.p);
    gpu.assert_no_validation_messages();
    assert!(failures.is_empty(), "rejected: {failures:?}");
    assert!(
        planted.p < alpha,
        "the fit passed a sampler with its widths swapped (p {})",
        planted.p
    );
}

/// B(wo) = the integral of (1 - wo.h)^5 D G2 / (4 wo.z) over wi, by quadrature over the half
/// vector in the stretched map (d omega_i = 4 wo.h d omega_h).
fn schlick_albedo(a: Aniso, wo: V3) -> f64 {
    let map = StretchedMap::new(a);
    let density = |v: f64, phi: f64| {
        let (h, jac) = map.dir(v, phi);
        let c = dot(wo, h);
        let wi = reflect(wo, h);
        if c <= 0.0 || wi[2] <= 0.0 {
            return 0.0;
        }
        (1.0 - c).powi(5) * a.d(h) * a.g2(wo, wi) * c / wo[2] * jac
    };
    let inside = |v: f64, phi: f64| {
        let h = map.dir(v, phi).0;
        dot(wo, h) > 0.0 && reflect(wo, h)[2] > 0.0
    };
    bin_integrals(&density, &inside).iter().sum()
}

#[test]
fn the_schlick_albedo_bound_holds_for_anisotropic_lobes() {
    // bsdf.glsl layers the diffuse under an anisotropic specular lobe by ggx_albedo_bound plus
    // GGX_ANISO_SCHLICK_MARGIN: B(wo) <= (1 - wo.z)^5 + 0.003 + 0.002 whatever the widths. The
    // isotropic bound alone must fail somewhere, or the extra margin would be unjustified.
    let mut closest = (f64::MAX, String::new());
    let mut isotropic_excess = 0.0f64;
    for roughness in [0.0f32, 0.05, 0.2, 0.5, 1.0] {
        for strength in [0.3f32, 0.5, 0.7, 1.0] {
            let a = Aniso::of(roughness, strength);
            for cos in [1.0f64, 0.8, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1, 0.05] {
                for phi in [0.0f64, 45.0, 90.0] {
                    let (s, p) = ((1.0 - cos * cos).sqrt(), phi.to_radians());
                    let wo = [s * p.cos(), s * p.sin(), cos];
                    let b = schlick_albedo(a, wo);
                    let slack = (1.0 - cos).powi(5) + ALBEDO_MARGIN + ANISO_MARGIN - b;
                    isotropic_excess = isotropic_excess.max(ANISO_MARGIN - slack);
                    if slack < closest.0 {
                        closest = (
                            slack,
                            format!(
                                "roughness {roughness} strength {strength} cos {cos} azimuth {phi}"
                            ),
                        );
                    }
                }
            }
        }
    }
    println!(
        "closest approach of B to its bound: {:.5} at {}",
        closest.0, closest.1
    );
    assert!(
        closest.0 > 0.0,
        "B exceeds its bound by {:.5} at {}",
        -closest.0,
        closest.1
    );
}

// ---------------------------------------------------------------------------------------------
// Furnace

/// The specular lobe's albedo with Schlick's F(f0, f90): the integral over wi of
/// F(wo.h) D G2 / (4 wo.z), by quadrature over the half vector in the stretched map.
fn specular_albedo(a: Aniso, wo: V3, f0: f64, f90: f64) -> f64 {
    let map = StretchedMap::new(a);
    reflected_integral(
        &|v, phi| map.dir(v, phi),
        wo,
        &|wi, h| {
            let fresnel = f0 + (f90 - f0) * (1.0 - dot(wo, h)).powi(5);
            fresnel * a.d(h) * a.g2(wo, wi) / (4.0 * wo[2])
        },
        &|wi| wi[2] > 0.0,
    )
}

/// The stretched lobe's albedos seen from the case's view: with F = 1 and with Schlick's
/// weight (1 - wo.h)^5 alone (Schlick is linear in F0 and F90).
#[derive(Clone, Copy, Debug)]
struct LobeAlbedo {
    e1: f64,
    schlick: f64,
}

fn lobe_albedo(c: &Case) -> LobeAlbedo {
    let (wo, a) = (v64(c.wo32()), Aniso::of(c.roughness, c.strength));
    LobeAlbedo {
        e1: specular_albedo(a, wo, 1.0, 1.0),
        schlick: specular_albedo(a, wo, 0.0, 1.0),
    }
}

/// The material's directional albedo (red), from the layering bsdf.glsl documents: the
/// stretched specular lobe (glTF's dielectric F0 0.04, F90 1, or the metal's F0 = base), over a
/// Lambert base weighted by 1 - F0 - (F90 - F0) ((1 - wo.z)^5 + 0.003 + 0.002), the last term
/// only where the lobe is anisotropic, mixed by metallic.
fn expected_albedo(c: &Case, e: LobeAlbedo) -> f64 {
    let wo = v64(c.wo32());
    let a = Aniso::of(c.roughness, c.strength);
    let (base, metallic) = (c.base[0] as f64, c.metallic as f64);
    let f0_dielectric = 0.04;
    let mut bound = (1.0 - wo[2]).powi(5) + ALBEDO_MARGIN;
    if a.ax != a.ay {
        bound += ANISO_MARGIN;
    }
    let diffuse = base * (1.0 - f0_dielectric - (1.0 - f0_dielectric) * bound).max(0.0);
    let specular = |f0: f64| f0 * e.e1 + (1.0 - f0) * e.schlick;
    (1.0 - metallic) * (specular(f0_dielectric) + diffuse) + metallic * specular(base)
}

/// What separates the model from the shader other than the sampling under test, in absolute
/// albedo: the stretched map's quadrature (its visible normals integrate to 1 within 1e-5 for
/// every furnace lobe, and it is within 1e-5 of material_f64's quadrature where the lobe is
/// isotropic, `the_stretched_quadrature_is_accurate`) and the shader's f32 arithmetic (~1e-5
/// over a sample). 1e-4 covers these several times over.
const MODEL_TOLERANCE: f64 = 1e-4;
/// Family-wise significance over the furnace's cases.
const FURNACE_ALPHA: f64 = 0.01;

/// The furnace's lobes, both metallic values of each. A view along the normal has one azimuth,
/// and roughness 1 is isotropic at any strength (alpha_x = mix(1, 1, s^2)): the shader draws the
/// same numbers for the cases left out.
fn furnace_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    for roughness in [0.0f32, 0.3, 1.0] {
        let strengths: &[f32] = if roughness == 1.0 {
            &[1.0]
        } else {
            &[0.5, 1.0]
        };
        for &strength in strengths {
            for theta in [0.0f32, 60.0, 85.0, 89.0] {
                let azimuths: &[f32] = if theta == 0.0 {
                    &[0.0]
                } else {
                    &[0.0, 45.0, 90.0]
                };
                for &phi in azimuths {
                    for metallic in [0.0f32, 1.0] {
                        cases.push(Case {
                            base: [1.0; 3],
                            metallic,
                            roughness,
                            strength,
                            theta,
                            phi,
                        });
                    }
                }
            }
        }
    }
    cases
}

#[test]
fn the_stretched_quadrature_is_accurate() {
    let mut worst_vndf = 0.0f64;
    for c in furnace_cases().iter().filter(|c| c.metallic == 1.0) {
        let wo = v64(c.wo32());
        let a = Aniso::of(c.roughness, c.strength);
        let map = StretchedMap::new(a);
        let vndf = reflected_integral(
            &|v, phi| map.dir(v, phi),
            wo,
            &|_, h| a.g1(wo) * a.d(h) / (4.0 * wo[2]),
            &|_| true,
        );
        worst_vndf = worst_vndf.max((vndf - 1.0).abs());
    }
    let mut worst_iso = 0.0f64;
    for roughness in [0.0f64, 0.3, 0.7] {
        let alpha = (roughness * roughness).max(ALPHA_MIN);
        for degrees in [0.0f32, 60.0, 89.0] {
            let t = degrees.to_radians();
            let wo = [t.sin() as f64, 0.0, t.cos() as f64];
            let iso = Aniso {
                ax: alpha,
                ay: alpha,
            };
            let e = material_f64::lobe_albedo(wo[2], alpha, material_f64::Variant::Exact);
            worst_iso = worst_iso
                .max((specular_albedo(iso, wo, 1.0, 1.0) - e.e1).abs())
                .max((specular_albedo(iso, wo, 0.0, 1.0) - e.schlick).abs());
        }
    }
    println!("visible normals integrate to 1 within {worst_vndf:.1e}; isotropic lobes agree within {worst_iso:.1e}");
    assert!(worst_vndf < 1e-5 && worst_iso < 1e-5);
}

fn furnace(program: &Program, c: &Case) -> Estimate {
    material_sampling::furnace_estimate(program, &params(MODE_FURNACE, c, 0, 3))
}

#[test]
fn an_anisotropic_furnace_reflects_its_f64_albedo() {
    let Some(gpu) = common::gpu("an_anisotropic_furnace_reflects_its_f64_albedo") else {
        return;
    };
    let shipped = Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_COMP);
    let cases = furnace_cases();
    let mut judge = FurnaceJudge::new(FURNACE_ALPHA, cases.len(), MODEL_TOLERANCE);
    let mut lobe: Option<(Case, LobeAlbedo)> = None;
    for c in &cases {
        // Consecutive cases differ only in metallic: one quadrature serves both.
        let e = match lobe {
            Some((l, e))
                if (l.roughness, l.strength, l.theta, l.phi)
                    == (c.roughness, c.strength, c.theta, c.phi) =>
            {
                e
            }
            _ => lobe_albedo(c),
        };
        lobe = Some((*c, e));
        let expected = expected_albedo(c, e);
        judge.case(&format!("{c:?}"), furnace(&shipped, c), expected);
    }
    // Planted too dark: the diffuse under the stretched lobe weighted by its 1 - E_bound twice,
    // at normal incidence (where E_bound is least, 0.045) and at 60 degrees.
    let twice = Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_ANISO_DIFFUSE_TWICE_COMP);
    for (theta, phi) in [(0.0f32, 0.0f32), (60.0, 45.0)] {
        let c = Case {
            base: [1.0; 3],
            metallic: 0.0,
            roughness: 0.3,
            strength: 1.0,
            theta,
            phi,
        };
        let expected = expected_albedo(&c, lobe_albedo(&c));
        judge.planted(
            &format!("a diffuse attenuated twice, {c:?}"),
            furnace(&twice, &c),
            expected,
        );
    }
    gpu.assert_no_validation_messages();
    judge.assert_shipped_cases_passed();
}

#[test]
fn an_anisotropic_metal_is_reciprocal() {
    let Some(gpu) = common::gpu("an_anisotropic_metal_is_reciprocal") else {
        return;
    };
    let c = metal(0.4, 0.9, 0.0, 0.0);
    let pairs = 20_000u32;
    let records = common::compute::draw_vec4s(
        &gpu.ctx,
        &TESTS_MATERIAL_SAMPLING_COMP,
        &params(MODE_PAIRS, &c, 0, 9),
        4 * pairs,
    );
    let (worst, checked) = worst_reciprocity(&records);
    println!("{checked} pairs, worst relative difference {worst:.1e}");
    gpu.assert_no_validation_messages();
    assert!(checked > 1000 && worst < 1e-3, "not reciprocal: {worst}");
}
