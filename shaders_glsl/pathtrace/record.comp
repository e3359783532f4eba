#version 460
// pathtrace/trace.comp with the ray log on (lib/ray_log.glsl): the same paths, and every ray they
// trace written down for pathtrace/raw_rays.comp to trace again (`vkrt bench --raw-rays`).
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require
#define VKRT_RECORD_RAYS

#include "query_trace.glsl"
#include "pathtrace_pixel.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in; // lib/launch.glsl assumes 8x8

#include "launch.glsl"
void main() {
    trace_pixel(launch_pixel());
}
