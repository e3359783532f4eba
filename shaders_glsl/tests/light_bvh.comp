#version 460
// Light selection as the renderer does it, for tests/light_bvh.rs.
#extension GL_GOOGLE_include_directive : require

#include "light_bvh_body.glsl"
