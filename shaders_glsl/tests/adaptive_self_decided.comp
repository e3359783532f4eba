#version 460
// Planted (tests/adaptive.rs): post/adaptive.comp with the usual biased rule, a pixel stopped by
// the error of its own estimate, which keeps every sample.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_SELF_DECIDED

#include "adaptive_fold.glsl"
