#version 460
// The AO passes' G-buffer at their own resolution, one RGBA32F texel per pixel so the filters
// fetch it once a tap: the normal (xyz) and view depth (w; 0 where nothing was drawn) of the
// G-buffer pixel each AO pixel stands for. Written into this frame's half of a
// ping-pong pair, so the next frame's temporal pass can test its history against it.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "ao_view.glsl"

layout(set = SET_PASS, binding = 0) uniform sampler2D depth;
layout(set = SET_PASS, binding = 1) uniform sampler2D normals;
layout(set = SET_PASS, binding = 2, rgba32f) uniform writeonly image2D ao_geometry;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (!ao_inside(pixel)) {
        return;
    }
    ivec2 s = ao_source_pixel(pixel);
    float d = texelFetch(depth, s, 0).r;
    // Depth 0 is the far plane at infinity.
    float z = d > 0.0 ? ao_view.near_plane / d : 0.0;
    imageStore(ao_geometry, pixel, vec4(normalize(texelFetch(normals, s, 0).xyz), z));
}
