#ifndef VKRT_POST_PARAMS_GLSL
#define VKRT_POST_PARAMS_GLSL

#include "bindings.glsl"

// The view's post-processing constants, shared by post/accumulate.comp and post/tonemap.comp:
// one per-frame uniform (the dynamic ring uploads it once however many passes bind it).
layout(set = SET_VIEW, binding = 0, std140) uniform PostParams {
    uint width;
    uint height;
    float exposure; // linear scale before tonemapping (1 = none)
    uint post_pad;
} post;

#endif
