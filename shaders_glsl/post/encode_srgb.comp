#version 460
// Linear RGB to display-ready 8-bit sRGB with no tone mapping, for images whose values already
// lie in [0, 1] (AO and the G-buffer views): the exact transfer function, as
// output::srgb_rgba8 does on the CPU (tests compare the two within 1/255). Alpha is opaque.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "bindings.glsl"
#include "srgb.glsl"

layout(set = SET_PASS, binding = 0, rgba32f) uniform readonly image2D linear_image;
layout(set = SET_PASS, binding = 1, rgba8) uniform writeonly image2D encoded;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, imageSize(encoded)))) {
        return;
    }
    vec3 c = imageLoad(linear_image, pixel).rgb;
    imageStore(encoded, pixel, vec4(linear_to_srgb(c.r), linear_to_srgb(c.g), linear_to_srgb(c.b), 1.0));
}
