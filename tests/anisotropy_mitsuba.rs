//! vkrt's brushed metal (KHR_materials_anisotropy) against Mitsuba 3 on the same glTF
//! (tests/data/anisotropy/: a white anisotropic metal floor, strength 0.8 and rotation 0.6 rad
//! from the vertex tangent, with Lambertian boxes and wall under an area light; README.md there
//! says how Mitsuba rendered it, scripts/mitsuba/anisotropy_reference.py). Mitsuba's reference is
//! roughconductor (GGX, alpha_u and alpha_v from the extension, a perfect mirror's Fresnel) with
//! its shading frame's s along the glTF anisotropy direction, two halves of 16384 spp, `path`.
//!
//! The comparison is tests/support/mitsuba_compare.rs's (`vkrt compare`'s blocks and whole image
//! per channel, Mitsuba's image as a reference without variance), on the pipeline backend with
//! VKRT_TEST_SEPARABLE_G (Mitsuba's masking, G1 G1; tests/anisotropic_bsdf.rs tests the shipped
//! height-correlated G2 against its own model). It must reject a planted integrator that turns
//! the anisotropy direction clockwise.

use crate::common;
use crate::mitsuba_compare;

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
    mitsuba_compare::assert_agrees_and_planted_does_not(
        &gpu,
        "anisotropy",
        "anisotropy.gltf",
        DEPTH,
        &TESTS_TRACE_SEPARABLE_G_RGEN,
        (&TESTS_TRACE_ANISO_CLOCKWISE_RGEN, "clockwise rotation"),
        mitsuba_compare::MitsubaNoise::Stated,
    );
}
