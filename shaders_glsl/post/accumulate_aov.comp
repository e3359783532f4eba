#version 460
// post/accumulate.comp with the AOVs (pathtrace/trace_aov.*): the beauty is folded exactly as
// there, and beside it the AOV sums into their running means (albedo and normal over accepted
// samples, depth and position over camera-ray hits), and the dispatch's sum of squared deviations
// into the running one by Chan et al.'s pairwise update, which needs the mean before this fold.
#extension GL_GOOGLE_include_directive : require

#include "accumulate_aov.glsl"
