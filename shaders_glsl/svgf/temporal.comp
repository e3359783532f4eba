#version 460
// The SVGF temporal stage (lib/svgf_temporal.glsl says what it does).
#extension GL_GOOGLE_include_directive : require

#include "svgf_temporal.glsl"
