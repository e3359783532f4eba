#version 460
// Planted defect for tests/svgf.rs: svgf/temporal.comp where the history is taken from the same
// pixel however the camera moved, so moving edges smear; the orbit test must fail with it.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_SVGF_NO_REPROJECTION

#include "svgf_temporal.glsl"
