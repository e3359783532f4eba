#version 460
// A planted bug for tests/environment_sampling.rs: the sampler of an unfiltered map, uniform
// within the texel it picks (with a consistent pdf). Its density is not the filtered map's, and
// it never lands beside a black texel where the filter lights the map: the chi-square must
// reject it.
#extension GL_GOOGLE_include_directive : require

#define VKRT_PLANTED_ENV_BOX
#include "env_sampling_body.glsl"
