#version 460
// Progressive path tracing with ray queries: each invocation traces `samples_per_dispatch` paths
// through its pixel and writes their sum and count (lib/pathtrace_pixel.glsl); post/accumulate.comp
// folds them into the running mean (a separate render-graph pass, so the sample image is a
// transient). pathtrace/record.comp is this shader with the ray log on.
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in; // lib/launch.glsl assumes 8x8

#include "launch.glsl"
#include "query_trace.glsl"
#include "pathtrace_pixel.glsl"

void main() {
    trace_pixel(launch_pixel());
}
