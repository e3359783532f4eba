#version 460
// post/accumulate_aov.comp with adaptive sampling (VKRT_ADAPTIVE): the AOVs folded as there, the
// variance's running mean taken from the two halves, the beauty left to post/adaptive.comp.
#extension GL_GOOGLE_include_directive : require
#define VKRT_ADAPTIVE

#include "accumulate_aov.glsl"
