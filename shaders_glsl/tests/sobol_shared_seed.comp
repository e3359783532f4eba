#version 460
// tests/sobol.comp with a planted bug: every 4D set of a pixel shares one scramble seed, so the
// sets are the same points. tests/sobol.rs must see the correlation.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#define VKRT_PLANTED_SHARED_SET_SEED
#include "bindings.glsl"
#include "sobol_body.glsl"
