#version 460
// Runs the renderer's glass (lib/bsdf.glsl's transmission through lib/bsdf_dielectric.glsl) for
// tests/glass_bsdf.rs; the body is glass_sampling_body.glsl.
#extension GL_GOOGLE_include_directive : require

#include "glass_sampling_body.glsl"
