#version 460
// Runs the renderer's layered material (glass, clearcoat) for tests/glass_bsdf.rs and
// tests/clearcoat_bsdf.rs; the body is material_sampling_body.glsl.
#extension GL_GOOGLE_include_directive : require

#include "material_sampling_body.glsl"
