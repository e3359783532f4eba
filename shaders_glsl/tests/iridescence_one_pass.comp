#version 460
// A planted bug for tests/iridescence.rs: the optical path difference of one pass through the
// film instead of down and back up. The comparison with the f64 model must reject it.
#extension GL_GOOGLE_include_directive : require

#define VKRT_PLANTED_IRIDESCENCE_ONE_PASS
#include "iridescence_body.glsl"
