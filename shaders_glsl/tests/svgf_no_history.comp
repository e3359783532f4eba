#version 460
// Planted defect for tests/svgf.rs: svgf/temporal.comp where every history is one sample long, so a
// still camera never gets past one sample a pixel; the still-camera test must fail with it.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_SVGF_NO_HISTORY

#include "svgf_temporal.glsl"
