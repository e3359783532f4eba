#version 460
// A planted bug for tests/environment_sampling.rs: the sampler applies the map's rotation with
// the wrong sign. The chi-square against the rotated map's pdf must reject it.
#extension GL_GOOGLE_include_directive : require

#define VKRT_PLANTED_ENV_ROTATION_SIGN
#include "env_sampling_body.glsl"
