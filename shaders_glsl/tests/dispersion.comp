#version 460
// lib/dispersion.glsl's IOR for tests/dispersion.rs (dispersion_body.glsl).
#extension GL_GOOGLE_include_directive : require

#include "dispersion_body.glsl"
