#version 460
// pathtrace/trace.comp with the AOVs and adaptive sampling on: the same paths and samples for the pixels that still take
// them, and the half-B sums and squared luminances post/adaptive.comp decides with.
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require
#define VKRT_AOV
#define VKRT_ADAPTIVE

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in; // lib/launch.glsl assumes 8x8

#include "launch.glsl"
#include "query_trace.glsl"
#include "pathtrace_pixel.glsl"

void main() {
    trace_pixel(launch_pixel());
}
