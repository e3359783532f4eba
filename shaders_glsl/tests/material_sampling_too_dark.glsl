// Planted too-dark layerings for the furnaces of tests/clearcoat_bsdf.rs, tests/sheen_bsdf.rs and
// tests/anisotropic_bsdf.rs, whose lower bounds (f64 quadrature of the layered albedo) must reject
// them. The including .comp defines planted_darken(m, wo, l), which changes the lobes bsdf_lobes()
// computed; bsdf_sample is then renamed to a version that applies it, so that
// material_sampling_body.glsl runs unchanged and lib/bsdf.glsl carries no define for it.

#include "bindings.glsl"
#include "bsdf.glsl"

void planted_darken(BsdfMaterial m, vec3 wo, inout BsdfLobes l);

bool planted_bsdf_sample(BsdfMaterial m, vec3 wo, vec3 u, uint vndf_variant, out BsdfSample s) {
    BsdfLobes l = bsdf_lobes(m, wo);
    planted_darken(m, wo, l);
    return bsdf_sample_lobes(l, wo, u, vndf_variant, s);
}

// bsdf.glsl's include guard keeps the body's own #include from defining it again.
#define bsdf_sample planted_bsdf_sample
#include "material_sampling_body.glsl"
