//! KHR_materials_iridescence's thin-film Fresnel (lib/iridescence.glsl), run on the device over a
//! grid of angles, thicknesses (0 to 1170 nm, and 20000 nm), film IORs (1.0 to 2.4, over and under
//! the outside's), dielectric and metal bases and two outside media, against:
//! - an f64 transcription of the extension's formula (tests/support/iridescence_f64.rs), to f32
//!   accuracy; a planted shader whose optical path is one pass through the film must fail it;
//! - closed forms where the film's physics is simple: near normal incidence no film (thickness 0,
//!   or a film of the outside's IOR) reflects as the bare base, Schlick's F0 at cos_1 (towards
//!   grazing the formula's Schlick reflectance of an index-matched interface is not 0, so it
//!   does not reduce to the base there); a film far thicker than
//!   the light's coherence length reflects the incoherent sum of its two interfaces,
//!   R12 + T121^2 R23 / (1 - R12 R23), the same in every channel.

use crate::common;
use crate::iridescence_f64;
use common::gpu;
use std::sync::Arc;
use vkrt::gpu::Context;
use vkrt::shaders::{Shader, TESTS_IRIDESCENCE_COMP, TESTS_IRIDESCENCE_ONE_PASS_COMP};

const COSINES: usize = 16;
const THICKNESSES: usize = 41;
const FILM_IORS: [f64; 4] = [1.0, 1.3, 1.8, 2.4];
const BASE_F0S: [[f64; 3]; 4] = [[0.04; 3], [0.02, 0.05, 0.1], [0.95, 0.64, 0.54], [0.9; 3]];
const OUTSIDE_IORS: [f64; 2] = [1.0, 1.5];
const CASES: usize = COSINES * THICKNESSES * 4 * 4 * 2;

/// One case of shaders_glsl/tests/iridescence.comp's grid: (outside, film, cos_1, thickness, F0).
#[derive(Clone, Copy, Debug)]
struct Case {
    outside: f64,
    film: f64,
    cos_1: f64,
    thickness: f64,
    f0: [f64; 3],
}

fn iridescence_case(i: usize) -> Case {
    let a = i % COSINES;
    let t = (i / COSINES) % THICKNESSES;
    let f = (i / (COSINES * THICKNESSES)) % 4;
    let b = (i / (COSINES * THICKNESSES * 4)) % 4;
    let o = i / (COSINES * THICKNESSES * 16);
    Case {
        outside: OUTSIDE_IORS[o],
        film: FILM_IORS[f],
        cos_1: ((a as f32 + 0.5) / COSINES as f32) as f64,
        thickness: if t + 1 < THICKNESSES {
            30.0 * t as f64
        } else {
            20000.0
        },
        f0: BASE_F0S[b].map(|c| c as f32 as f64),
    }
}

fn run(ctx: &Arc<Context>, shader: &Shader) -> Vec<[f32; 4]> {
    common::compute::draw_vec4s(ctx, shader, &[CASES as u32], CASES as u32)
}

/// Where the base's IOR equals the film's (a base of F0 0.04 under a vanished film in a medium of
/// IOR 1.5), the formula's phase shift at the base flips between 0 and pi with the last bit of
/// either IOR: f32 and f64 may fall either side.
fn degenerate(c: &Case) -> bool {
    let s = (c.thickness / 0.03).clamp(0.0, 1.0);
    let eta_2 = c.outside + (c.film - c.outside) * s * s * (3.0 - 2.0 * s);
    c.f0.iter().any(|&f0| {
        let eta_3 = (1.0 + f0.sqrt()) / (1.0 - f0.sqrt());
        (eta_3 - eta_2).abs() < 1e-5 * eta_2
    })
}

/// The largest difference between the device's reflectance and the f64 model's, and its case.
fn worst_against_f64(got: &[[f32; 4]]) -> (f64, Case) {
    let mut worst = (0.0, iridescence_case(0));
    for (i, g) in got.iter().enumerate() {
        let c = iridescence_case(i);
        if degenerate(&c) {
            continue;
        }
        let want = iridescence_f64::fresnel(c.outside, c.film, c.cos_1, c.thickness, c.f0);
        for ch in 0..3 {
            let e = (g[ch] as f64 - want[ch]).abs();
            if e > worst.0 {
                worst = (e, c);
            }
        }
    }
    worst
}

/// f32 evaluation of the same formula: the sensitivity's cosines of phases up to ~30 radians
/// and the Gaussians' exponentials lose a few 1e-6; 1e-4 leaves a margin of ten.
const F32_TOLERANCE: f64 = 1e-4;

#[test]
fn the_film_reflects_as_the_extension_specifies() {
    let Some(gpu) = gpu("the_film_reflects_as_the_extension_specifies") else {
        return;
    };
    let got = run(&gpu.ctx, &TESTS_IRIDESCENCE_COMP);
    let (worst, case) = worst_against_f64(&got);
    println!("worst difference from the f64 model: {worst:.2e} at {case:?}");
    assert!(worst < F32_TOLERANCE, "{worst:.2e} at {case:?}");
    // The film changes the colour: somewhere its channels differ by more than a bare base's.
    let spread = got
        .iter()
        .map(|g| g[0].max(g[1]).max(g[2]) - g[0].min(g[1]).min(g[2]))
        .fold(0.0f32, f32::max);
    assert!(spread > 0.3, "no case is coloured: spread {spread}");
    let above_one = got
        .iter()
        .filter(|g| g[..3].iter().any(|&c| c > 1.0))
        .count();
    println!("{above_one} of {CASES} cases reflect above 1 in some channel (the BSDF caps them)");
}

#[test]
fn a_film_of_one_pass_is_rejected() {
    let Some(gpu) = gpu("a_film_of_one_pass_is_rejected") else {
        return;
    };
    let (worst, case) = worst_against_f64(&run(&gpu.ctx, &TESTS_IRIDESCENCE_ONE_PASS_COMP));
    println!("one pass: worst difference {worst:.2e} at {case:?}");
    assert!(
        worst >= 100.0 * F32_TOLERANCE,
        "a one-pass film passed: {worst:.2e}"
    );
}

fn schlick(f0: f64, c: f64) -> f64 {
    f0 + (1.0 - f0) * (1.0 - c).powi(5)
}

#[test]
fn no_film_and_a_thick_film_have_closed_forms() {
    let Some(gpu) = gpu("no_film_and_a_thick_film_have_closed_forms") else {
        return;
    };
    let got = run(&gpu.ctx, &TESTS_IRIDESCENCE_COMP);
    let (mut bare, mut thick) = ((0, 0.0f64), (0, 0.0f64));
    for (i, g) in got.iter().enumerate() {
        let c = iridescence_case(i);
        let no_film = c.thickness == 0.0 || c.film == c.outside;
        if no_film && c.outside == 1.0 && c.cos_1 > 0.9 {
            // The base seen through nothing. The formula keeps a residue of its interference
            // terms (R12 R23 is clamped to 1e-5 before its square root): 2 x 0.0032 x the
            // sensitivity at zero path, whose largest Rec. 709 channel is about 1.7: 0.011.
            for (&got, &f0) in g.iter().zip(&c.f0) {
                let want = schlick(f0.clamp(0.0, 0.9999), c.cos_1);
                bare = (bare.0 + 1, bare.1.max((got as f64 - want).abs()));
            }
        }
        if c.thickness > 10_000.0 && c.film != c.outside {
            let cos2_2 = 1.0 - (c.outside / c.film).powi(2) * (1.0 - c.cos_1 * c.cos_1);
            if cos2_2 < 0.0 {
                continue;
            }
            let r12 = schlick(
                ((c.film - c.outside) / (c.film + c.outside)).powi(2),
                c.cos_1,
            );
            for (&got, &f0) in g.iter().zip(&c.f0) {
                let f0 = f0.clamp(0.0, 0.9999);
                let eta_3 = (1.0 + f0.sqrt()) / (1.0 - f0.sqrt());
                let r23 = schlick(((eta_3 - c.film) / (eta_3 + c.film)).powi(2), cos2_2.sqrt());
                let want = r12 + (1.0 - r12).powi(2) * r23 / (1.0 - (r12 * r23).min(0.9999));
                thick = (thick.0 + 1, thick.1.max((got as f64 - want).abs()));
            }
        }
    }
    println!(
        "no film: {} values, worst {:.2e}; thick film: {} values, worst {:.2e}",
        bare.0, bare.1, thick.0, thick.1
    );
    assert!(bare.0 > 100 && bare.1 < 0.015, "{bare:?}");
    assert!(thick.0 > 500 && thick.1 < 1e-4, "{thick:?}");
}

// White furnaces (the red channel) of iridescent materials through the whole BSDF: a white
// dielectric and a white metal under films of several thicknesses and IORs, at several
// roughnesses and view angles. The film only changes the specular lobe's Fresnel, so sampling
// stays exact and the question is energy: the film can reflect more than Schlick (constructive
// interference), which the diffuse's layering must allow for. The layering uses the film's
// reflectance at the view angle, exact for a smooth surface, an estimate for rough ones; this
// measures how far above 1 the worst case gets and bounds it. Measured on lavapipe: 1.006 (a
// white dielectric under a 400 nm film of IOR 1.8, roughness 0.7, 45 degrees); without the
// film's term in the layering the same case reflects more (the planted check below).
/// The worst furnace (mean - 4 se, the red channel) over the cases, and which it was.
fn worst_furnace(shader: &Shader) -> (f64, String) {
    use crate::material_sampling::{furnace_estimate, Params, MODE_FURNACE};
    let Some(gpu) = gpu("iridescent furnace") else {
        return (0.0, String::new());
    };
    let program = common::compute::Program::new(&gpu.ctx, shader);
    let mut worst = (0.0f64, String::new());
    let mut seed = 1;
    for metallic in [0.0f32, 1.0] {
        for (film, thickness) in [(1.3f32, 250.0f32), (1.8, 400.0), (2.4, 550.0)] {
            for roughness in [0.05f32, 0.3, 0.7] {
                for degrees in [0.0f32, 45.0, 75.0, 88.0] {
                    let t = degrees.to_radians();
                    seed += 1;
                    let e = furnace_estimate(
                        &program,
                        &Params {
                            wo_roughness: [t.sin(), 0.0, t.cos(), roughness],
                            base_metallic: [1.0, 1.0, 1.0, metallic],
                            ior_eta_transmission_specular: [1.5, 1.5, 0.0, 1.0],
                            coat: [0.0; 4],
                            sheen: [0.0; 4],
                            anisotropy: [0.0, 1.0, film, thickness],
                            diffuse_transmission: [1.0, 1.0, 1.0, 0.0],
                            mode: MODE_FURNACE,
                            variant: seed % 2,
                            thin: 1,
                            seed,
                        },
                    );
                    let high = e.mean - 4.0 * e.se;
                    if high > worst.0 {
                        worst = (
                            high,
                            format!(
                                "metallic {metallic}, film {film} x {thickness} nm, roughness \
                                 {roughness}, {degrees} degrees: {:.4} +- {:.4}",
                                e.mean, e.se
                            ),
                        );
                    }
                }
            }
        }
    }
    println!("worst furnace (mean - 4 se): {:.4} ({})", worst.0, worst.1);
    worst
}

/// How far above 1 an iridescent furnace may reflect (see the test).
const FURNACE_BOUND: f64 = 1.02;

#[test]
fn iridescent_furnaces_stay_near_or_below_one() {
    if gpu("iridescent_furnaces_stay_near_or_below_one").is_none() {
        return;
    }
    let worst = worst_furnace(&vkrt::shaders::TESTS_MATERIAL_SAMPLING_COMP);
    assert!(
        worst.0 <= FURNACE_BOUND,
        "an iridescent furnace reflects {:.4}: {}",
        worst.0,
        worst.1
    );
}

#[test]
fn a_diffuse_layered_by_schlick_alone_is_rejected() {
    if gpu("a_diffuse_layered_by_schlick_alone_is_rejected").is_none() {
        return;
    }
    let worst = worst_furnace(&vkrt::shaders::TESTS_MATERIAL_SAMPLING_IRIDESCENCE_NO_LAYERING_COMP);
    assert!(
        worst.0 > FURNACE_BOUND,
        "the Schlick-only layering passed: {:.4}",
        worst.0
    );
}
