#version 460
// A planted bug for tests/light_bvh.rs: a light's pmf without its parents' share (the last
// choice alone). The sampled pmf must no longer equal light_select_pmf, nor the pmfs sum to 1.
#extension GL_GOOGLE_include_directive : require

#define VKRT_PLANTED_LEAF_NO_PARENT
#include "light_bvh_body.glsl"
