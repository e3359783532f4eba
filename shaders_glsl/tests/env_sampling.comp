#version 460
// Environment-map importance sampling as the renderer does it, for tests/environment_sampling.rs.
#extension GL_GOOGLE_include_directive : require

#include "env_sampling_body.glsl"
