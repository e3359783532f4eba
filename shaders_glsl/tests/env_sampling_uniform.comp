#version 460
// A planted bug for tests/environment_sampling.rs: a map sampler that falls back to the uniform
// sphere (with a consistent pdf). The chi-square against the map's pdf must reject it.
#extension GL_GOOGLE_include_directive : require

#define VKRT_PLANTED_UNIFORM_ENV
#include "env_sampling_body.glsl"
