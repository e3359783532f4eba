//! vkrt's glass against Mitsuba 3 on the same glTF (tests/data/glass/: a smooth and a rough glass
//! sphere and an orange absorbing slab under an area light; README.md there says how Mitsuba
//! rendered it, scripts/mitsuba/glass_reference.py). Mitsuba's reference is two independent
//! halves of 16384 spp (dielectric, roughdielectric GGX at alpha = roughness^2, a homogeneous
//! absorbing interior medium, volpath).
//!
//! The comparison (tests/support/mitsuba_compare.rs) is `vkrt compare`'s: 8 x 8 blocks and the
//! whole image per channel, vkrt's noise from its variance layer and Mitsuba's from its halves.
//! Stated as 2 x 16384 spp of vkrt's per-sample variance instead, Mitsuba's noise is too small
//! here: two blocks of the red channel reject at |z| 4.2 and 4.3, where its volpath's glass is
//! noisier per sample than vkrt's.
//!
//! Mitsuba's rough dielectric shadows with the separable G1(wo) G1(wi); vkrt's with the
//! height-correlated G2 (pbrt-v4's choice, and vkrt's reflection's). They differ by a few per
//! cent at grazing angles, so the comparison runs the pipeline backend with
//! VKRT_TEST_SEPARABLE_G (shaders_glsl/tests/trace_separable_g.rgen), which changes the
//! masking alone (the scene has no other microfacet lobe); tests/glass_bsdf.rs tests the shipped G2 against its own model. The same
//! comparison must reject a planted integrator without Beer-Lambert absorption.

use crate::common;
use crate::mitsuba_compare;

use vkrt::shaders::{TESTS_TRACE_GLASS_NO_ABSORPTION_RGEN, TESTS_TRACE_SEPARABLE_G_RGEN};

/// Mitsuba's max_depth 65 counts vertices; vkrt's counts bounces.
const DEPTH: u32 = 64;

#[test]
fn glass_agrees_with_mitsuba_and_missing_absorption_does_not() {
    let Some(gpu) = common::gpu("glass_agrees_with_mitsuba_and_missing_absorption_does_not") else {
        return;
    };
    mitsuba_compare::assert_agrees_and_planted_does_not(
        &gpu,
        "glass",
        "glass.gltf",
        DEPTH,
        &TESTS_TRACE_SEPARABLE_G_RGEN,
        (&TESTS_TRACE_GLASS_NO_ABSORPTION_RGEN, "no absorption"),
        mitsuba_compare::MitsubaNoise::Halves,
    );
}
