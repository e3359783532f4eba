#ifndef VKRT_POST_PARAMS_GLSL
#define VKRT_POST_PARAMS_GLSL

#include "bindings.glsl"

// The view's constants, shared by post/accumulate.comp and post/accumulate_aov.comp: one per-frame
// uniform (the dynamic ring uploads it once however many passes bind it).
layout(set = SET_VIEW, binding = 0, std140) uniform PostParams {
    uint width;
    uint height;
    float exposure; // unused by the accumulation (the display pass takes its own)
    uint post_pad;
} post;

#endif
