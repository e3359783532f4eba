#version 460
// A planted bug for tests/light_bvh.rs: an importance that ignores the orientation cone (every
// light as if it shone everywhere). The chi-square against the f64 model must reject it.
#extension GL_GOOGLE_include_directive : require

#define VKRT_PLANTED_IMPORTANCE_NO_CONE
#include "light_bvh_body.glsl"
