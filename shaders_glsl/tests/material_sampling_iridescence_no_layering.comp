#version 460
// A planted bug for tests/iridescence.rs: the diffuse under an iridescent film layered by the
// Schlick bound alone, so where the film reflects more than Schlick the material reflects more
// than it receives. The furnace bound must reject it.
#extension GL_GOOGLE_include_directive : require

#define VKRT_PLANTED_IRIDESCENCE_NO_LAYERING
#include "material_sampling_body.glsl"
