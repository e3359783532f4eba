#version 460
// Draws the sampler's Sobol points (lib/sobol.glsl) for tests/sobol.rs:
//   mode 0: sobol_4d(first + i, seed)                       the crate check, index by index
//   mode 1: set `set` of sample `first` of pixel i           decorrelation between pixels
//   mode 2: sets `set` and `set + 1` of sample first, pixel i     decorrelation between sets
//   mode 3: sets `set` and `set + 1` of sample first + i, pixel 0  (both as a.xy, b.xy)
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "sobol_body.glsl"
