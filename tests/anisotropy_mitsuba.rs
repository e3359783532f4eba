//! vkrt's brushed metal (KHR_materials_anisotropy) against Mitsuba 3 on the same glTF
//! (tests/data/anisotropy/: a white anisotropic metal floor, strength 0.8 and rotation 0.6 rad
//! from the vertex tangent, with Lambertian boxes and wall under an area light; README.md there
//! says how Mitsuba rendered it, scripts/mitsuba/anisotropy_reference.py). Mitsuba's reference is
//! roughconductor (GGX, alpha_u and alpha_v from the extension, a perfect mirror's Fresnel) with
//! its shading frame's s along the glTF anisotropy direction, two halves of 16384 spp, `path`.
//!
//! The comparison is tests/support/mitsuba_compare.rs's (8 x 8 blocks per channel against both
//! renderers' noise, Sidak-corrected, and chi-square), on the pipeline backend with
//! VKRT_TEST_SEPARABLE_G (Mitsuba's masking, G1 G1; tests/anisotropic_bsdf.rs tests the shipped
//! height-correlated G2 against its own model). It must reject a planted integrator that turns
//! the anisotropy direction clockwise.

mod common;
#[path = "support/mitsuba_compare.rs"]
mod mitsuba_compare;

use mitsuba_compare::{compare, mitsuba_halves, report, scene, vkrt_halves};
use vkrt::shaders::{TESTS_TRACE_ANISO_CLOCKWISE_RGEN, TESTS_TRACE_SEPARABLE_G_RGEN};

/// Mitsuba's max_depth 9 counts vertices; vkrt's counts bounces.
const DEPTH: u32 = 8;

#[test]
fn brushed_metal_agrees_with_mitsuba_and_a_clockwise_rotation_does_not() {
    let Some(gpu) =
        common::gpu("brushed_metal_agrees_with_mitsuba_and_a_clockwise_rotation_does_not")
    else {
        return;
    };
    let scene = scene("anisotropy", "anisotropy.gltf");
    let mitsuba = mitsuba_halves("anisotropy");
    let vkrt = vkrt_halves(&gpu.ctx, &scene, &TESTS_TRACE_SEPARABLE_G_RGEN, DEPTH, 1024);
    let c = compare(&vkrt, &mitsuba);
    report("vkrt (separable G) vs Mitsuba", &c);
    let planted = vkrt_halves(
        &gpu.ctx,
        &scene,
        &TESTS_TRACE_ANISO_CLOCKWISE_RGEN,
        DEPTH,
        128,
    );
    let p = compare(&planted, &mitsuba);
    report("planted (clockwise rotation) vs Mitsuba", &p);
    gpu.assert_no_validation_messages();
    assert!(
        c.blocks_rejected == 0 && c.chi2_p > 1e-3,
        "vkrt and Mitsuba disagree: {} blocks beyond the limit, chi-square p {}",
        c.blocks_rejected,
        c.chi2_p
    );
    assert!(
        p.blocks_rejected > 0,
        "the comparison passed a clockwise anisotropy rotation"
    );
}
