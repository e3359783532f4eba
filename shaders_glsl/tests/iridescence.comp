#version 460
// Evaluates lib/iridescence.glsl's thin-film Fresnel on a grid of cases for tests/iridescence.rs
// (iridescence_body.glsl).
#extension GL_GOOGLE_include_directive : require

#include "iridescence_body.glsl"
