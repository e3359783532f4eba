#version 460
// A planted bug for tests/iridescent_glass.rs: iridescent glass without its film (the exact Fresnel
// alone, as before the film reached the glass lobe). The smooth glass's reflected share must
// then miss the film's reflectance.
#extension GL_GOOGLE_include_directive : require

#define VKRT_PLANTED_GLASS_NO_FILM
#include "material_sampling_body.glsl"
