#version 460
// pathtrace/trace.comp with the AOVs on (lib/path_aov.glsl): the same paths and samples, and per
// pixel the albedo, normal, depth, position and moments `vkrt render --aov` writes.
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require
#define VKRT_AOV

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in; // lib/launch.glsl assumes 8x8

#include "launch.glsl"
#include "query_trace.glsl"
#include "pathtrace_pixel.glsl"

void main() {
    trace_pixel(launch_pixel());
}
